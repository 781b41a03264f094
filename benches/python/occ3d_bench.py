"""Benchmarks of the occ3d Python package, each against its baseline in the same process:

- `Metric.add_batch` over 600 frames against the official challenge arithmetic in numpy
  (`Metric_mIoU.add_batch`: boolean masking, then bincount), per mask mode, on frames hot in
  the cache (3 distinct frames, as a validation loop hands over each frame it just made) and on
  cold ones (60 distinct, 115 MB, read from memory each time);
- RayIoU per frame (`occ3d.rayiou`), with 1 and with 8 origins;
- the overhead of one small call (`Metric.add_batch` on a 4 x 4 x 4 grid).

Frames are derived from the real sample (shifted, 20 % of the predicted voxels relabelled at
random). Prints medians over rounds, the two sides taken in alternating order.

    pip install numpy ./crates/occ3d-python     # a release build
    python benches/python/occ3d_bench.py [--rounds 5]
"""
import argparse
import warnings
import statistics
import time
from pathlib import Path

import numpy as np

import occ3d

SAMPLE = Path(__file__).resolve().parents[2] / "sample-scenes" / "occ3d-nuscenes-sample" / "labels.npz"


def frames(count, seed=0):
    z = np.load(SAMPLE)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        shift = (int(rng.integers(-3, 4)), int(rng.integers(-3, 4)))
        gt = np.roll(z["semantics"], shift, axis=(0, 1))
        pred = gt.copy()
        flip = rng.random(gt.shape) < 0.2
        pred[flip] = rng.integers(0, 18, size=int(flip.sum()))
        lidar = np.roll(z["mask_lidar"], shift, axis=(0, 1)).astype(bool)
        camera = np.roll(z["mask_camera"], shift, axis=(0, 1)).astype(bool)
        out.append((gt, pred, lidar, camera))
    return out


class Official:
    """The official Metric_mIoU's add_batch (occ_metrics.py), step for step: the masked arrays,
    then compute_mIoU (hist_info's bincount with its correct and labelled counts, the frame's
    per-class IoU and its rounded mIoU), then the sum."""

    def __init__(self, use_lidar_mask, use_image_mask, n=18):
        self.num_classes, self.use_lidar_mask, self.use_image_mask = n, use_lidar_mask, use_image_mask
        self.hist = np.zeros((n, n))
        self.cnt = 0

    def hist_info(self, n_cl, pred, gt):
        k = (gt >= 0) & (gt < n_cl)
        labeled = np.sum(k)
        correct = np.sum((pred[k] == gt[k]))
        return (np.bincount(n_cl * gt[k].astype(int) + pred[k].astype(int),
                            minlength=n_cl ** 2).reshape(n_cl, n_cl), correct, labeled)

    def per_class_iu(self, hist):
        return np.diag(hist) / (hist.sum(1) + hist.sum(0) - np.diag(hist))

    def compute_mIoU(self, pred, label, n_classes):
        hist = np.zeros((n_classes, n_classes))
        new_hist, correct, labeled = self.hist_info(n_classes, pred.flatten(), label.flatten())
        hist += new_hist
        mIoUs = self.per_class_iu(hist)
        return round(np.nanmean(mIoUs) * 100, 2), hist

    def add_batch(self, semantics_pred, semantics_gt, mask_lidar, mask_camera):
        self.cnt += 1
        if self.use_image_mask:
            masked_semantics_gt = semantics_gt[mask_camera]
            masked_semantics_pred = semantics_pred[mask_camera]
        elif self.use_lidar_mask:
            masked_semantics_gt = semantics_gt[mask_lidar]
            masked_semantics_pred = semantics_pred[mask_lidar]
        else:
            masked_semantics_gt = semantics_gt
            masked_semantics_pred = semantics_pred
        _, _hist = self.compute_mIoU(masked_semantics_pred, masked_semantics_gt, self.num_classes)
        self.hist += _hist


def time_metric(make, data, calls):
    m = make()
    start = time.perf_counter()
    for i in range(calls):
        gt, pred, lidar, camera = data[i % len(data)]
        m.add_batch(pred, gt, lidar, camera)
    return time.perf_counter() - start, m


def main():
    # The official module sets np.seterr(divide='ignore', invalid='ignore') on import.
    np.seterr(divide="ignore", invalid="ignore")
    warnings.simplefilter("ignore", RuntimeWarning)
    parser = argparse.ArgumentParser()
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    cold = frames(60)
    hot = cold[:3]
    print(f"occ3d {occ3d.__version__}; medians of {args.rounds} rounds")
    for label, data in (("hot", hot), ("cold", cold)):
        print(f"Metric.add_batch over 600 frames, {label} ({len(data)} distinct frames)")
        for name, mode in (("camera mask", dict(use_image_mask=True)),
                           ("lidar mask", dict(use_lidar_mask=True)),
                           ("no mask", dict())):
            ours_t, official_t = [], []
            for r in range(args.rounds):
                runs = [("ours", lambda: occ3d.Metric(**mode)),
                        ("official", lambda: Official(mode.get("use_lidar_mask", False),
                                                      mode.get("use_image_mask", False)))]
                if r % 2:
                    runs.reverse()
                hists = {}
                for who, make in runs:
                    t, m = time_metric(make, data, 600)
                    (ours_t if who == "ours" else official_t).append(t)
                    hists[who] = m.hist
                assert (hists["ours"] == hists["official"]).all(), "the matrices differ"
            o, f = statistics.median(ours_t), statistics.median(official_t)
            print(f"  {name:<12} occ3d {o * 1e3:8.1f} ms   numpy {f * 1e3:8.1f} ms   {f / o:5.1f}x")
    data = cold
    print("RayIoU per frame (SparseOcc's rays, 39 x 360 per origin)")
    gts = [d[0] for d in data[:20]]
    preds = [d[1] for d in data[:20]]
    eight = np.array([[0.98 + 3.0 * i, 0.5 * i, 1.84] for i in range(-4, 4)])
    for label, origins in (("1 origin", None), ("8 origins", [eight] * len(gts))):
        times = []
        for _ in range(args.rounds):
            start = time.perf_counter()
            metric = occ3d.RayIoU()
            metric._add([np.ascontiguousarray(g) for g in gts], [np.ascontiguousarray(p) for p in preds],
                        [occ3d._metric._origins(o) for o in (origins or [None] * len(gts))])
            times.append(time.perf_counter() - start)
        print(f"  {label:<10} {statistics.median(times) / len(gts) * 1e3:7.2f} ms per frame (frames in parallel)")
    tiny = np.full((4, 4, 4), 17, np.uint8)
    m = occ3d.Metric()
    calls = 20000
    times = []
    for _ in range(args.rounds):
        start = time.perf_counter()
        for _ in range(calls):
            m.add_batch(tiny, tiny, None, None)
        times.append(time.perf_counter() - start)
    print(f"one small call (add_batch of 4 x 4 x 4): {statistics.median(times) / calls * 1e6:.1f} us")


if __name__ == "__main__":
    main()
