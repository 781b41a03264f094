"""occ3d.RayIoU and occ3d.rayiou: the command line's numbers, and SparseOcc's own code ray for
ray (tests/python/sparseocc_rayiou.py, a numpy port of the reference written from its code)."""
import importlib.util
import json

import numpy as np
import pytest

import occ3d
from conftest import REPO, SAMPLE, frames_from_the_real_sample, studio

spec = importlib.util.spec_from_file_location("sparseocc_rayiou", REPO / "tests" / "python" / "sparseocc_rayiou.py")
reference = importlib.util.module_from_spec(spec)
spec.loader.exec_module(reference)

RAYS = reference.generate_lidar_rays()


def test_every_ray_matches_sparseoccs_code_on_frames_from_the_real_sample():
    frames = frames_from_the_real_sample(3, seed=4)
    origins = [np.array([occ3d.LIDAR_TOP]), np.array([[3.2, -1.7, 1.9], [-12.5, 4.0, 2.3]]),
               np.array([[0.0, 0.0, 1.84]])]
    for (gt, pred, _, _), o in zip(frames, origins):
        pred[102, 100, 7] = 4
        ours = occ3d.cast_rays(gt, pred, o)
        gl, gd = reference.process_one_sample(gt, RAYS, list(o))
        pl, pd = reference.process_one_sample(pred, RAYS, list(o))
        np.testing.assert_array_equal(ours["gt_class"], gl)
        np.testing.assert_array_equal(ours["pred_class"], pl)
        np.testing.assert_array_equal(ours["gt_depth"].astype(np.float32), gd)
        np.testing.assert_array_equal(ours["pred_depth"].astype(np.float32), pd)
        close = np.abs(pd - gd)[:, None] < np.array([1, 2, 4])[None, :]
        np.testing.assert_array_equal(ours["within"], close)


def test_the_exact_rays_differ_where_the_origin_is_on_a_face():
    gt, pred, _, _ = frames_from_the_real_sample(1)[0]
    gt[102, 100, 7] = 17
    pred = gt.copy()
    pred[102, 100, 7] = 4
    sparseocc = occ3d.cast_rays(gt, pred)
    exact = occ3d.cast_rays(gt, pred, exact=True)
    assert (sparseocc["pred_class"] == 4).all(), "every reference ray starts in the car's voxel"
    assert (sparseocc["pred_depth"][sparseocc["pred_class"] == 4] < 1.0).all()
    assert (exact["pred_class"] != 4).sum() > 1000, "exact rays towards -y start in voxel 99"


def test_rayiou_equals_the_command_lines_eval(tmp_path):
    frames = frames_from_the_real_sample(4, seed=8)
    root, preds = tmp_path / "root", tmp_path / "pred"
    gts, predictions = [], []
    for i, (gt, pred, lidar, camera) in enumerate(frames):
        occ3d.save(root, semantics=gt, mask_lidar=lidar, mask_camera=camera, scene="s", token=f"t{i}")
        preds.mkdir(exist_ok=True)
        np.savez_compressed(preds / f"t{i}.npz", pred=pred)
        gts.append(gt)
        predictions.append(pred)
    studio("eval", "--gt", root, "--pred", preds, "--rayiou", "--json", tmp_path / "r.json")
    cli = json.loads((tmp_path / "r.json").read_text())["rayiou"]
    result = occ3d.rayiou(predictions, gts, [np.array([occ3d.LIDAR_TOP])[None]] * 4)
    assert result["RayIoU"] * 100 == pytest.approx(cli["ray_iou"], abs=1e-9)
    for t, v in zip((1, 2, 4), cli["per_threshold"]):
        assert result[f"RayIoU@{t}"] * 100 == pytest.approx(v, abs=1e-9)
    metric = occ3d.RayIoU()
    metric.add_batch(np.stack(predictions), np.stack(gts))
    np.testing.assert_array_equal(metric._counts.tp(), np.array(cli["counts"]["tp"]))
    np.testing.assert_array_equal(metric._counts.gt(), np.array(cli["counts"]["gt"]))
    assert metric.rays_kept == [f["rays_kept"] for f in cli["frames"]]


def test_rayiou_of_a_perfect_prediction_is_one():
    z = np.load(SAMPLE)
    result = occ3d.rayiou([z["semantics"]], [z["semantics"]])
    assert result == {"RayIoU": 1.0, "RayIoU@1": 1.0, "RayIoU@2": 1.0, "RayIoU@4": 1.0}


def test_the_issues_case_scores_about_zero():
    z = np.load(SAMPLE)
    gt = z["semantics"].copy()
    gt[102, 100, 7] = 17
    pred = gt.copy()
    pred[102, 100, 7] = 4
    assert occ3d.rayiou([pred], [gt])["RayIoU"] < 0.01
    assert occ3d.rayiou([pred], [gt], exact=True)["RayIoU"] > 0.4
