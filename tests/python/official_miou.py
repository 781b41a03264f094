"""The official challenge metric written straightforwardly in numpy (the baseline of the eval
benchmark and an independent check of our evaluator).

Usage: official_miou.py GT_ROOT PRED_DIR KEY. GT_ROOT holds gts/<scene>/<token>/labels.npz,
PRED_DIR <token>.npz with the prediction under KEY. Prints seconds taken and mIoU (repr)."""
import glob
import os
import sys
import time

import numpy as np

root, pred, key = sys.argv[1], sys.argv[2], sys.argv[3]
files = sorted(glob.glob(os.path.join(root, "gts", "*", "*", "labels.npz")))
t = time.perf_counter()
hist = np.zeros((18, 18), dtype=np.int64)
for f in files:
    gt = np.load(f)
    token = os.path.basename(os.path.dirname(f))
    p = np.load(os.path.join(pred, token + ".npz"))[key]
    m = gt["mask_camera"].astype(bool)
    a, b = gt["semantics"][m], p[m]
    k = (a >= 0) & (a < 18)
    hist += np.bincount(18 * a[k].astype(int) + b[k], minlength=18 ** 2).reshape(18, 18)
iou = np.diag(hist) / (hist.sum(1) + hist.sum(0) - np.diag(hist))
print(time.perf_counter() - t, repr(float(np.nanmean(iou[:17]) * 100)))
