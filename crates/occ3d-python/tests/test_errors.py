"""Every bad input raises ValueError, FileNotFoundError or OSError with a one-line message; a
panic raises RuntimeError and the interpreter carries on."""
import os
import subprocess
import sys

import numpy as np
import pytest

import occ3d
from conftest import SAMPLE

GOOD = np.full((200, 200, 16), 17, np.uint8)


def one_line(excinfo):
    message = str(excinfo.value)
    assert message and "\n" not in message, message
    return message


def test_missing_and_corrupt_files(tmp_path):
    with pytest.raises(FileNotFoundError) as e:
        occ3d.load(tmp_path / "none.npz")
    assert "none.npz" in one_line(e)
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"PK\x03\x04 not really a zip")
    with pytest.raises(ValueError) as e:
        occ3d.load(bad)
    assert "bad.npz" in one_line(e)
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(SAMPLE.read_bytes()[:5000])
    with pytest.raises(ValueError) as e:
        occ3d.load(truncated)
    assert "truncated.npz" in one_line(e)
    wrong = tmp_path / "wrong.npz"
    np.savez(wrong, semantics=np.zeros((5, 5), np.uint8))
    with pytest.raises(ValueError) as e:
        occ3d.load(wrong)
    one_line(e)


def test_unknown_class_ids_and_bad_masks_are_refused_on_save(tmp_path):
    sem = GOOD.copy()
    sem[0, 0, 0] = 40
    with pytest.raises(ValueError) as e:
        occ3d.save(tmp_path / "x.npz", semantics=sem, mask_lidar=GOOD, mask_camera=GOOD)
    assert "40" in one_line(e)
    with pytest.raises(ValueError):
        occ3d.save(tmp_path / "x.npz", semantics=GOOD, mask_lidar=GOOD[:10], mask_camera=GOOD)
    with pytest.raises(ValueError):
        occ3d.save(tmp_path / "x.npz", semantics=GOOD.astype(np.float32), mask_lidar=GOOD, mask_camera=GOOD)
    with pytest.raises(ValueError):
        occ3d.save(tmp_path / "x.npz", semantics=GOOD, mask_lidar=GOOD.astype(float), mask_camera=GOOD)
    with pytest.raises(ValueError):
        occ3d.save(tmp_path / "x.npz", semantics=GOOD, mask_lidar=GOOD, mask_camera=GOOD, flavour="kitti")
    with pytest.raises(ValueError):
        occ3d.save(tmp_path, semantics=GOOD, mask_lidar=GOOD, mask_camera=GOOD, scene="only-a-scene")
    assert not (tmp_path / "x.npz").exists()


def test_a_file_that_cannot_be_written_is_an_os_error(tmp_path):
    # A regular file where a folder should be: no user, root included, may write below it.
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("")
    with pytest.raises(OSError) as e:
        occ3d.save(blocker / "x.npz", semantics=GOOD, mask_lidar=GOOD, mask_camera=GOOD)
    assert "not-a-folder" in one_line(e)


def test_metric_inputs():
    m = occ3d.Metric(use_image_mask=True)
    with pytest.raises(ValueError) as e:
        m.add_batch(GOOD[:100], GOOD, GOOD, GOOD)
    assert "shape" in one_line(e)
    with pytest.raises(ValueError):
        m.add_batch(GOOD, GOOD, GOOD, None)
    pred = GOOD.astype(np.int64)
    pred[1, 1, 1] = 18
    with pytest.raises(ValueError) as e:
        m.add_batch(pred, GOOD, GOOD, GOOD)
    assert "18" in one_line(e)
    pred = GOOD.copy()
    pred[1, 1, 1] = 200
    with pytest.raises(ValueError):
        m.add_batch(pred, GOOD, GOOD, GOOD)
    with pytest.raises(ValueError):
        m.add_batch(GOOD.astype(np.float64), GOOD, GOOD, GOOD)
    with pytest.raises(ValueError):
        occ3d.Metric(num_classes=1)
    assert m.cnt == 0, "nothing was counted"


def test_rayiou_inputs():
    with pytest.raises(ValueError):
        occ3d.rayiou([GOOD], [GOOD], [np.array([[np.nan, 0, 1]])])
    with pytest.raises(ValueError):
        occ3d.rayiou([GOOD], [GOOD], [np.zeros((2, 2))])
    with pytest.raises(ValueError):
        occ3d.rayiou([GOOD, GOOD], [GOOD], None)
    with pytest.raises(ValueError):
        occ3d.RayIoU().add_batch(np.zeros((7, 7, 7), np.uint8), np.zeros((7, 7, 7), np.uint8))
    with pytest.raises(ValueError):
        occ3d.cast_rays(GOOD, GOOD, [[0, 0, 1.8]], num_classes=40)


def test_visibility_inputs():
    label = occ3d.load(SAMPLE)
    p = np.zeros((10, 3))
    with pytest.raises(ValueError) as e:
        occ3d.lidar_visibility(label, np.full((10, 3), np.nan), p)
    one_line(e)
    with pytest.raises(ValueError):
        occ3d.lidar_visibility(label, p, p[:5])
    with pytest.raises(ValueError):
        occ3d.lidar_visibility(label, np.zeros((10, 2)), p)
    with pytest.raises(ValueError):
        occ3d.lidar_visibility(np.zeros((3, 3, 3), np.uint8), p, p)
    camera = {"intrinsic": np.eye(3), "width": 10, "height": 10, "translation": [0, 0, 0], "rotation": [1, 0, 0, 0]}
    for broken in ({**camera, "intrinsic": np.zeros((3, 3))}, {k: v for k, v in camera.items() if k != "width"},
                   {**camera, "rotation": [0, 0, 0, 0]}, {**camera, "intrinsic": np.eye(2)}, "CAM_FRONT"):
        with pytest.raises(ValueError):
            occ3d.camera_visibility(label, [broken])
    with pytest.raises(ValueError):
        occ3d.camera_visibility(label, [camera], pixel_stride=0)
    with pytest.raises(FileNotFoundError):
        occ3d.keyframe_cameras("/no/such/root", "tok")


def test_generate_inputs(tmp_path):
    with pytest.raises((FileNotFoundError, ValueError)):
        occ3d.generate(tmp_path / "nothing", tmp_path / "out", progress=False)
    with pytest.raises(ValueError):
        occ3d.generate(tmp_path, tmp_path / "out", progress=3)
    with pytest.raises(FileNotFoundError):
        occ3d.check(tmp_path / "nothing")


def test_a_panic_raises_runtime_error_and_the_interpreter_carries_on():
    code = (
        "import occ3d\n"
        "try:\n"
        "    occ3d._occ3d._panic_for_tests()\n"
        "except RuntimeError as e:\n"
        "    print('caught', e)\n"
        "print('still running', occ3d.load(%r).semantics.shape)\n" % str(SAMPLE)
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            env={**os.environ, "RUST_BACKTRACE": "0"})
    assert result.returncode == 0, result.stderr
    assert "caught occ3d internal error (a bug; please report it): a deliberate panic" in result.stdout
    assert "still running (200, 200, 16)" in result.stdout
