"""The CVPR 2024 occupancy-and-flow metric (RayIoU over OpenOcc v2's 16 classes, per-class AVE
and mAVE at 2 m, the Occ score), ported to numpy from its definition (the challenge's
ray_metrics.py: calc_metrics and main) on top of the SparseOcc ray walk in
sparseocc_rayiou.py. Written for the tests, independently of the studio's Rust code.

Usage: openocc_flow_metric.py GT_LABELS.npz PRED_LABELS.npz
  One frame, rays from the fixed LIDAR_TOP origin. Prints JSON: tp, gt, pred counts, ave per
  class (null where not scored or no true positive), mave, rayiou (a fraction), occ_score.
"""
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import sparseocc_rayiou as ref  # noqa: E402

FREE = 16
NUM_CLASSES = 17
FLOW_CLASSES = range(8)
PC_RANGE = ref.PC_RANGE
VOXEL_SIZE = ref.VOXEL_SIZE


def rays_of(sem, flow, lidar_rays, origin):
    """Class, float32 depth and flow where each ray stops (process_one_sample)."""
    occ = (sem != FREE).astype(np.float32)
    offset = np.array(PC_RANGE[:3], dtype=np.float32).astype(np.float64)
    scaler = np.array([VOXEL_SIZE] * 3, dtype=np.float32).astype(np.float64)
    origin = np.asarray(origin, dtype=np.float64)
    endpts = lidar_rays.astype(np.float64) + origin[None, :]
    o = ((origin - offset) / scaler).astype(np.float32)
    e = ((endpts - offset) / scaler).astype(np.float32)
    dist, voxel = ref.render_forward(occ, o, e)
    dist = dist * np.float32(VOXEL_SIZE)
    idx = (voxel[:, 0], voxel[:, 1], voxel[:, 2])
    return sem[idx], dist.astype(np.float32), flow[idx].astype(np.float32)


def main(gt_path, pred_path):
    g, p = np.load(gt_path), np.load(pred_path)
    gt_sem, pred_sem = g["semantics"].astype(np.int64), p["semantics"].astype(np.int64)
    gt_flow, pred_flow = g["flow"], p["flow"]
    rays = ref.generate_lidar_rays()
    gl, gd, gf = rays_of(gt_sem, gt_flow, rays, ref.LIDAR_TOP)
    pl, pd, pf = rays_of(pred_sem, pred_flow, rays, ref.LIDAR_TOP)
    keep = gl != FREE
    gl, gd, gf, pl, pd, pf = gl[keep], gd[keep], gf[keep], pl[keep], pd[keep], pf[keep]
    tp = np.zeros((3, NUM_CLASSES), dtype=np.int64)
    ave = np.zeros((3, NUM_CLASSES))
    ave_count = np.zeros((3, NUM_CLASSES))
    err = np.abs(pd - gd)
    for j, t in enumerate([1, 2, 4]):
        for c in range(NUM_CLASSES):
            tp_mask = (gl == c) & (pl == c) & (err < t)
            tp[j][c] = tp_mask.sum()
            if c in FLOW_CLASSES and tp_mask.sum() > 0:
                ave[j][c] += np.linalg.norm(gf[tp_mask] - pf[tp_mask], axis=1).sum()
                ave_count[j][c] += tp_mask.sum()
    gt_cnt = np.array([(gl == c).sum() for c in range(NUM_CLASSES)])
    pred_cnt = np.array([(pl == c).sum() for c in range(NUM_CLASSES)])
    with np.errstate(divide="ignore", invalid="ignore"):
        iou = np.array([(tp[j] / (gt_cnt + pred_cnt - tp[j]))[:-1] for j in range(3)])
        per_class_ave = ave[1][:-1] / ave_count[1][:-1]
    per_class_ave[[c for c in range(NUM_CLASSES - 1) if c not in FLOW_CLASSES]] = np.nan
    rayiou = float(np.nanmean(iou))
    mave = float(np.nanmean(per_class_ave))
    print(json.dumps({
        "tp": tp.tolist(), "gt": gt_cnt.tolist(), "pred": pred_cnt.tolist(),
        "ave": [None if np.isnan(v) else float(v) for v in per_class_ave],
        "mave": mave, "rayiou": rayiou,
        "occ_score": rayiou * 0.9 + max(1 - mave, 0.0) * 0.1,
    }))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
