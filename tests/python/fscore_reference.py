"""The CVPR 2023 occupancy challenge's F-score (Metric_FScore of its utils/metric_util.py, as its
evaluation script calls it: both thresholds 0.4 m, void ids 17 and 255, the camera mask applied
to both grids), ported from its definition with scikit-learn's KDTree, as the reference the
studio's `eval --fscore` must reproduce. Written for the tests, independently of the Rust code.

Usage: fscore_reference.py MASK GT_LABELS.npz PRED.npz [GT PRED ...]
  MASK is camera or none. Prints JSON: accuracy, completeness and f_score, means over frames.
"""
import json
import sys

import numpy as np
from sklearn.neighbors import KDTree

VOXEL = 0.4
RANGE = [-40, -40, -1, 40, 40, 5.4]
VOID = [17, 255]
THRESHOLD = 0.4
EPS = 1e-8


def centres(sem):
    keep = ~np.isin(sem, VOID)
    idx = np.where(keep)
    return np.stack([idx[k] * VOXEL + VOXEL / 2 + RANGE[k] for k in range(3)], 1)


def frame(mask_kind, gt_path, pred_path):
    g = np.load(gt_path)
    gt = g["semantics"].astype(np.int64)
    pred = np.load(pred_path)["semantics"].astype(np.int64)
    if mask_kind == "camera":
        cam = g["mask_camera"].astype(bool)
        gt[~cam] = 255
        pred[~cam] = 255
    gt_pts, pred_pts = centres(gt), centres(pred)
    if len(pred_pts) == 0:
        return 0.0, 0.0, 0.0
    complete, _ = KDTree(pred_pts, leaf_size=10).query(gt_pts)
    accurate, _ = KDTree(gt_pts, leaf_size=10).query(pred_pts)
    completeness = (complete.flatten() < THRESHOLD).mean()
    accuracy = (accurate.flatten() < THRESHOLD).mean()
    return accuracy, completeness, 2.0 / (1 / (accuracy + EPS) + 1 / (completeness + EPS))


def main(args):
    mask_kind, pairs = args[0], args[1:]
    scores = [frame(mask_kind, pairs[i], pairs[i + 1]) for i in range(0, len(pairs), 2)]
    acc, cmpl, f = (float(np.mean([s[k] for s in scores])) for k in range(3))
    print(json.dumps({"accuracy": acc, "completeness": cmpl, "f_score": f}))


if __name__ == "__main__":
    main(sys.argv[1:])
