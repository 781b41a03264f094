"""occ3d.Metric against the official challenge arithmetic: the same matrix, numbers and
printed lines on frames derived from the real sample and on synthetic frames, in all three mask
modes, with batches, other dtypes and orders."""
import contextlib
import io

import numpy as np
import pytest

import occ3d
from conftest import OfficialMetric, frames_from_the_real_sample, synthetic_frames

NAMES = occ3d._metric.OCC3D_NUSCENES_CLASSES
MODES = [dict(), dict(use_lidar_mask=True), dict(use_image_mask=True)]


def printed(f):
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        value = f()
    return out.getvalue().splitlines(), value


@pytest.mark.parametrize("mode", MODES, ids=["no mask", "lidar mask", "camera mask"])
@pytest.mark.parametrize("source", ["real", "synthetic"])
def test_same_matrix_numbers_and_lines_as_the_official_class(mode, source):
    frames = frames_from_the_real_sample(6) if source == "real" else synthetic_frames(4)
    ours = occ3d.Metric(num_classes=18, **mode)
    official = OfficialMetric(18, **mode)
    for gt, pred, lidar, camera in frames:
        ours.add_batch(pred, gt, lidar.astype(bool), camera.astype(bool))
        official.add_batch(pred, gt, lidar.astype(bool), camera.astype(bool))
    np.testing.assert_array_equal(ours.hist, official.hist)
    assert ours.hist.dtype == np.float64
    assert ours.confusion_matrix.dtype == np.uint64
    lines, miou = printed(ours.count_miou)
    assert lines == official.lines(NAMES)
    assert lines[-1].startswith(f"===> mIoU of {len(frames)} samples: ")
    with np.errstate(divide="ignore", invalid="ignore"):
        expected = np.nanmean((np.diag(official.hist) / (official.hist.sum(1) + official.hist.sum(0) - np.diag(official.hist)))[:17]) * 100
    assert miou == pytest.approx(expected, abs=1e-12)
    assert ours.iou.shape == (18,)


def test_batches_count_each_frame_as_a_sample():
    frames = synthetic_frames(3, seed=5)
    one_by_one = occ3d.Metric(use_image_mask=True)
    batched = occ3d.Metric(use_image_mask=True)
    for gt, pred, lidar, camera in frames:
        one_by_one.add_batch(pred, gt, lidar, camera)
    batched.add_batch(np.stack([f[1] for f in frames]), np.stack([f[0] for f in frames]),
                      np.stack([f[2] for f in frames]), np.stack([f[3] for f in frames]))
    np.testing.assert_array_equal(one_by_one.confusion_matrix, batched.confusion_matrix)
    assert batched.cnt == 3 == one_by_one.cnt


def test_any_integer_dtype_either_order_and_array_likes_give_the_same_matrix():
    gt, pred, lidar, camera = synthetic_frames(1, seed=9)[0]
    reference = occ3d.Metric(use_image_mask=True)
    reference.add_batch(pred, gt, lidar, camera)

    class TensorLike:
        """What a torch CPU tensor offers numpy: __array__."""

        def __init__(self, a):
            self.a = a

        def __array__(self, dtype=None, copy=None):
            return self.a if dtype is None else self.a.astype(dtype)

    variants = [
        (pred.astype(np.int64), gt.astype(np.int32), lidar.astype(np.int8), camera.astype(np.int64)),
        (np.asfortranarray(pred), np.asfortranarray(gt), np.asfortranarray(lidar), np.asfortranarray(camera.astype(bool))),
        (TensorLike(pred.astype(np.int64)), TensorLike(gt), TensorLike(lidar), TensorLike(camera.astype(bool))),
        (pred, gt.tolist(), lidar.tolist(), camera.astype(bool).tolist()),
    ]
    for p, g, l, c in variants:
        m = occ3d.Metric(use_image_mask=True)
        m.add_batch(p, g, l, c)
        np.testing.assert_array_equal(m.confusion_matrix, reference.confusion_matrix)


def test_ground_truth_outside_the_classes_is_left_out_as_officially():
    gt, pred, lidar, camera = synthetic_frames(1, seed=3)[0]
    g = gt.astype(np.int64)
    g[:10] = 255
    g[10:20] = -1
    ours = occ3d.Metric()
    ours.add_batch(pred, g, None, None)
    official = OfficialMetric()
    official.add_batch(pred, g, None, None)
    np.testing.assert_array_equal(ours.hist, official.hist)


def test_waymo_metric_has_sixteen_classes():
    rng = np.random.default_rng(0)
    gt = rng.integers(0, 16, size=(200, 200, 16)).astype(np.uint8)
    m = occ3d.Metric(num_classes=16)
    m.add_batch(gt, gt, None, None)
    lines, miou = printed(m.count_miou)
    assert lines[1] == "===> general_object - IoU = 100.0"
    assert len(lines) == 17 and miou == 100.0


def test_reset_forgets_the_frames():
    gt, pred, lidar, camera = synthetic_frames(1)[0]
    m = occ3d.Metric()
    m.add_batch(pred, gt, lidar, camera)
    m.reset()
    assert m.cnt == 0 and m.confusion_matrix.sum() == 0


def test_help_documents_the_metric():
    text = occ3d.Metric.__doc__
    assert "Metric_mIoU" in text and "use_image_mask" in text
    assert "count_miou" in text
