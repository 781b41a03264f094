"""occ3d.load and occ3d.save: every file the command line reads, round trips, the release
layout, atomic writes."""
import os

import numpy as np
import pytest

import occ3d
from conftest import SAMPLE, SYNTH, SYNTH_LABELS, shared, studio


def test_the_real_sample_loads_with_its_counts():
    label = occ3d.load(SAMPLE)
    assert label.flavour == "nuscenes" and label.free_id == 17
    assert label.semantics.shape == (200, 200, 16) and label.semantics.dtype == np.uint8
    assert int((label.semantics == 17).sum()) == 600_908
    assert int(label.mask_lidar.sum()) == 56_601 and int(label.mask_camera.sum()) == 43_355
    assert label.grid == occ3d.OCC3D_NUSCENES and label.grid.dims == (200, 200, 16)
    assert label.class_names[4] == "car"
    z = np.load(SAMPLE)
    np.testing.assert_array_equal(label.semantics, z["semantics"])


def test_generated_labels_carry_their_general_objects():
    path = next(SYNTH_LABELS.glob("gts/*/*/labels.npz"))
    label = occ3d.load(path)
    assert label.go_instances is not None and label.go_instances.dtype == np.uint16
    np.testing.assert_array_equal(label.go_instances, np.load(path)["go_instances"])


def test_a_round_trip_keeps_every_array_and_the_release_layout(tmp_path):
    label = occ3d.load(next(SYNTH_LABELS.glob("gts/*/*/labels.npz")))
    written = occ3d.save(tmp_path, label, scene="scene-1", token="abc")
    assert written == os.path.join(tmp_path, "gts", "scene-1", "abc", "labels.npz")
    back = occ3d.load(written)
    for key in ("semantics", "mask_lidar", "mask_camera", "go_instances"):
        np.testing.assert_array_equal(getattr(back, key), getattr(label, key))
    assert os.listdir(os.path.dirname(written)) == ["labels.npz"], "no temporary file left"
    # The command line reads what the package wrote.
    assert "free" in studio("info", written).stdout


def test_the_older_three_file_form_loads(tmp_path):
    z = np.load(SAMPLE)
    for key in ("semantics", "mask_lidar", "mask_camera"):
        np.savez_compressed(tmp_path / f"{key}.npz", arr_0=z[key])
    label = occ3d.load(tmp_path)
    np.testing.assert_array_equal(label.mask_camera, z["mask_camera"])


def test_a_waymo_frame_loads_with_its_own_classes(tmp_path):
    studio("synth", "--format", "waymo", "--out", tmp_path / "w", "--seed", "3", "--seconds", "0.2")
    path = next((tmp_path / "w" / "truth").glob("*/*/labels.npz"))
    label = occ3d.load(path)
    assert label.flavour == "waymo" and label.free_id == 15
    assert label.infov is not None and label.ego2global.shape == (4, 4)
    assert label.class_names[1] == "vehicle"
    out = occ3d.save(tmp_path / "again.npz", label)
    back = occ3d.load(out)
    np.testing.assert_array_equal(back.semantics, label.semantics)
    np.testing.assert_array_equal(back.infov, label.infov)


def test_a_hand_made_label_on_another_grid_saves_its_grid(tmp_path):
    grid = occ3d.Grid((0.0, 0.0, 0.0, 8.0, 4.0, 2.0), (0.5, 0.5, 0.5))
    sem = np.full(grid.dims, 17, dtype=np.int64)
    sem[3, 2, 1] = 4
    path = occ3d.save(tmp_path / "small.npz", semantics=sem, mask_lidar=np.ones(grid.dims, bool),
                      mask_camera=np.zeros(grid.dims, np.int32), grid=grid)
    back = occ3d.load(path)
    assert back.grid == grid and back.semantics[3, 2, 1] == 4


def test_the_real_extract_root_is_not_a_label(tmp_path):
    root = shared("reference/nuscenes-real/scene-0523")
    with pytest.raises((ValueError, FileNotFoundError)):
        occ3d.load(root)


def test_flow_labels_load_and_survive_a_round_trip(tmp_path):
    out = tmp_path / "flow"
    studio("generate", SYNTH, "--out", out, "--flow")
    path = next(out.glob("gts/*/*/labels.npz"))
    label = occ3d.load(path)
    want = np.load(path)["flow"]
    assert label.flow.dtype == np.float32 and label.flow.shape == (200, 200, 16, 2)
    np.testing.assert_array_equal(label.flow, want)
    assert np.abs(want).max() > 1.0, "something moves in the bundled scene"
    back = occ3d.load(occ3d.save(tmp_path / "again.npz", label))
    np.testing.assert_array_equal(back.flow, want)
    # A label without flow has none; bad flow is refused naming it.
    assert occ3d.load(SAMPLE).flow is None
    with pytest.raises(ValueError, match="flow"):
        occ3d.save(tmp_path / "bad.npz", semantics=label.semantics, mask_lidar=label.mask_lidar,
                   mask_camera=label.mask_camera, flow=np.zeros((200, 200, 16, 3), np.float32))
    nan = want.copy()
    nan[0, 0, 0, 0] = np.nan
    with pytest.raises(ValueError, match="flow is not finite"):
        occ3d.save(tmp_path / "nan.npz", semantics=label.semantics, mask_lidar=label.mask_lidar,
                   mask_camera=label.mask_camera, flow=nan)
    assert not (tmp_path / "nan.npz").exists()
