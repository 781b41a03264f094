"""occ3d.lidar_visibility and occ3d.camera_visibility against the command line's
`visibility`, byte for byte, on the real sample and on a bundled synthetic keyframe."""
import numpy as np
import pytest

import occ3d
from conftest import SAMPLE, SYNTH, SYNTH_LABELS, studio, synth_tokens


def rays(n, seed):
    rng = np.random.default_rng(seed)
    origins = np.repeat(rng.uniform([-20, -20, 0.5], [20, 20, 2.5], size=(20, 3)), n // 20, axis=0)
    points = origins + rng.normal(size=origins.shape) * rng.uniform(2, 60, size=(len(origins), 1))
    return points, origins


def test_lidar_mask_equals_the_command_lines_in_any_order(tmp_path):
    points, origins = rays(40_000, 1)
    np.save(tmp_path / "p.npy", points)  # float64: both sides round to float32
    np.save(tmp_path / "o.npy", origins)
    studio("visibility", SAMPLE, "--points", tmp_path / "p.npy", "--origins", tmp_path / "o.npy",
           "--out", tmp_path / "out.npz")
    cli = occ3d.load(tmp_path / "out.npz")
    label = occ3d.load(SAMPLE)
    mask, state = occ3d.lidar_visibility(label, points, origins)
    assert mask.dtype == np.uint8 and mask.shape == (200, 200, 16)
    np.testing.assert_array_equal(mask, cli.mask_lidar)
    order = np.random.default_rng(2).permutation(len(points))
    shuffled, shuffled_state = occ3d.lidar_visibility(label.semantics, points[order], origins[order])
    np.testing.assert_array_equal(shuffled, mask)
    np.testing.assert_array_equal(shuffled_state, state)
    # States: 2 where a point lies in the grid, 1 elsewhere on a ray, 0 off every ray.
    ijk = np.floor((points.astype(np.float32) - np.array([-40, -40, -1], np.float32)) / np.float32(0.4)).astype(int)
    inside = ((ijk >= 0) & (ijk < [200, 200, 16])).all(axis=1)
    assert (state[tuple(ijk[inside].T)] == 2).all()
    assert ((state > 0) == (mask > 0)).all()
    assert set(np.unique(state)) == {0, 1, 2}


def test_one_origin_for_every_point_and_float32_input_agree():
    points, origins = rays(2_000, 3)
    one = np.array([1.0, -2.0, 1.8])
    a, _ = occ3d.lidar_visibility(occ3d.load(SAMPLE), points, one)
    b, _ = occ3d.lidar_visibility(occ3d.load(SAMPLE), points.astype(np.float32), np.tile(one, (len(points), 1)).astype(np.float32))
    np.testing.assert_array_equal(a, b)


def test_camera_mask_equals_the_command_lines_with_a_keyframes_cameras(tmp_path):
    token = synth_tokens()[0]
    label_path = next(SYNTH_LABELS.glob(f"gts/*/{token}/labels.npz"))
    points, origins = rays(20_000, 5)
    np.save(tmp_path / "p.npy", points.astype(np.float32))
    np.save(tmp_path / "o.npy", origins.astype(np.float32))
    studio("visibility", label_path, "--points", tmp_path / "p.npy", "--origins", tmp_path / "o.npy",
           "--scene-root", SYNTH, "--token", token, "--out", tmp_path / "out.npz")
    cli = occ3d.load(tmp_path / "out.npz")
    label = occ3d.load(label_path)
    cameras = occ3d.keyframe_cameras(SYNTH, token)
    assert [c["name"] for c in cameras][:1] == ["CAM_FRONT"] and len(cameras) == 6
    mask_lidar, _ = occ3d.lidar_visibility(label, points, origins)
    mask_camera = occ3d.camera_visibility(label, cameras, mask_lidar=mask_lidar)
    np.testing.assert_array_equal(mask_lidar, cli.mask_lidar)
    np.testing.assert_array_equal(mask_camera, cli.mask_camera)
    observed = occ3d.camera_visibility(label, cameras)
    assert (observed >= mask_camera).all() and observed.sum() > mask_camera.sum()
    # A camera given by its 4 x 4 extrinsic sees what the same camera given as a quaternion sees.
    from_matrix = []
    for c in cameras:
        w, x, y, z = c["rotation"]
        r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                      [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                      [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
        m = np.eye(4)
        m[:3, :3], m[:3, 3] = r, c["translation"]
        from_matrix.append({k: v for k, v in c.items() if k not in ("rotation", "translation")} | {"extrinsic": m})
    again = occ3d.camera_visibility(label, from_matrix)
    assert (again != observed).mean() < 1e-4


def test_a_stride_casts_fewer_rays():
    token = synth_tokens()[0]
    label = occ3d.load(next(SYNTH_LABELS.glob(f"gts/*/{token}/labels.npz")))
    cameras = occ3d.keyframe_cameras(SYNTH, token)
    full = occ3d.camera_visibility(label, cameras)
    sparse = occ3d.camera_visibility(label, cameras, pixel_stride=4)
    assert 0 < sparse.sum() < full.sum()
    assert (sparse <= full).all()
