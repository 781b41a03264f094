"""How closely occ3d's RayIoU follows SparseOcc's code: every ray of N frames derived from the
real sample (one origin, the nuScenes LIDAR_TOP), cast by occ3d and by the numpy port of the
reference in tests/python/sparseocc_rayiou.py, compared ray for ray; then both metrics.

    pip install numpy ./crates/occ3d-python
    python benches/python/rayiou_agreement.py [--frames 600] [--exact]
"""
import argparse
import importlib.util
import time
from pathlib import Path

import numpy as np

import occ3d

ROOT = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("ref", ROOT / "tests" / "python" / "sparseocc_rayiou.py")
ref = importlib.util.module_from_spec(spec)
spec.loader.exec_module(ref)


def frames(count, seed=0):
    """Ground truths shifted along x and y; predictions with 10 % of voxels relabelled, every
    fifth also occupying the origin's voxel (102, 100, 7)."""
    z = np.load(ROOT / "sample-scenes" / "occ3d-nuscenes-sample" / "labels.npz")
    rng = np.random.default_rng(seed)
    for i in range(count):
        shift = (int(rng.integers(-4, 5)), int(rng.integers(-4, 5)))
        gt = np.roll(z["semantics"], shift, axis=(0, 1))
        gt[102, 100, 7] = 17
        pred = gt.copy()
        flip = rng.random(gt.shape) < 0.1
        pred[flip] = rng.integers(0, 18, size=int(flip.sum()))
        if i % 5 == 0:
            pred[102, 100, 7] = 4
        yield gt, pred


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--frames", type=int, default=600)
    parser.add_argument("--exact", action="store_true", help="compare occ3d's exact rays instead")
    args = parser.parse_args()
    rays = ref.generate_lidar_rays()
    origin = [np.array(occ3d.LIDAR_TOP)]
    ours_pairs, ref_pairs, differing, total = [], [], 0, 0
    start = time.perf_counter()
    for gt, pred in frames(args.frames):
        o = occ3d.cast_rays(gt, pred, np.array(origin), exact=args.exact)
        g = ref.process_one_sample(gt, rays, origin)
        p = ref.process_one_sample(pred, rays, origin)
        # The reference's depths are float32; the exact rays' are float64, so they agree to
        # float32 rounding where the ray is the same.
        tolerance = 1e-4 if args.exact else 0.0
        same = ((o["gt_class"] == g[0]) & (o["pred_class"] == p[0])
                & (np.abs(o["gt_depth"] - g[1]) <= tolerance)
                & (np.abs(o["pred_depth"] - p[1]) <= tolerance))
        differing += int((~same).sum())
        total += len(same)
        ours_pairs.append(((o["pred_class"], o["pred_depth"].astype(np.float32)),
                           (o["gt_class"], o["gt_depth"].astype(np.float32))))
        ref_pairs.append((p, g))
    names = occ3d._metric.OCC3D_NUSCENES_CLASSES
    results = {}
    for who, pairs in (("occ3d", ours_pairs), ("reference", ref_pairs)):
        tp, gtc, predc = ref.calc_counts(pairs)
        with np.errstate(divide="ignore", invalid="ignore"):
            iou = (tp / (gtc + predc - tp))[:, :-1]
        results[who] = iou
    convention = "exact" if args.exact else "SparseOcc"
    print(f"{args.frames} frames, one origin, occ3d's {convention} rays: {differing} of {total} rays "
          f"differ from the reference ({time.perf_counter() - start:.0f} s)")
    a, b = results["occ3d"], results["reference"]
    print(f"RayIoU: occ3d {np.nanmean(a) * 100:.4f}, reference {np.nanmean(b) * 100:.4f}")
    worst = np.nanmax(np.abs(a - b)) * 100
    print(f"largest per-class difference: {worst:.4f} points")
    for c in range(17):
        if not np.allclose(a[:, c], b[:, c], equal_nan=True):
            print(f"  {names[c]:<22} " + "  ".join(f"@{t}: {x * 100:7.3f} vs {y * 100:7.3f}"
                                                  for t, x, y in zip((1, 2, 4), a[:, c], b[:, c])))


if __name__ == "__main__":
    main()
