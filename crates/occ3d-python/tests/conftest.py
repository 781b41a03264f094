"""Shared fixtures of the occ3d package's tests: the repository's sample data, the command line
binary the package must agree with, and `../shared` when present.

`cargo test` runs these through tests/core/python_package.rs, which builds and installs the
package into target/py-venv and sets OCC3D_STUDIO_BIN to the binary it built."""
import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[3]
SAMPLE = REPO / "sample-scenes" / "occ3d-nuscenes-sample" / "labels.npz"
SYNTH = REPO / "sample-scenes" / "synth-0001"
SYNTH_LABELS = REPO / "sample-scenes" / "synth-0001-occ3d"
SHARED = REPO.parent / "shared"


def studio_bin() -> Path:
    path = os.environ.get("OCC3D_STUDIO_BIN")
    if path:
        return Path(path)
    fallback = REPO / "target" / "debug" / "occ3d-studio"
    if not fallback.exists():
        pytest.skip("no occ3d-studio binary: build it or run through cargo test")
    return fallback


def studio(*args, check=True) -> subprocess.CompletedProcess:
    """Runs the command line; fails the test with its output unless it succeeds."""
    result = subprocess.run([str(studio_bin()), *map(str, args)], capture_output=True, text=True)
    if check and result.returncode != 0:
        raise AssertionError(f"occ3d-studio {args} failed: {result.stderr}")
    return result


def shared(rel: str) -> Path:
    """`../shared/<rel>`, or a skip (a failure when OCC3D_REQUIRE_SHARED is set)."""
    p = SHARED / rel
    if p.exists():
        return p
    if os.environ.get("OCC3D_REQUIRE_SHARED"):
        raise AssertionError(f"OCC3D_REQUIRE_SHARED is set but {p} is missing")
    pytest.skip(f"{p} is not there (real data lives beside the repository)")


def synth_tokens() -> list:
    samples = json.loads((SYNTH / "v1.0-mini" / "sample.json").read_text())
    return sorted(s["token"] for s in samples)


def frames_from_the_real_sample(count: int, seed: int = 0):
    """(gt, pred, mask_lidar, mask_camera) frames derived from the real sample: shifted along
    x and y, with some voxels relabelled in the prediction."""
    z = np.load(SAMPLE)
    sem, lidar, camera = z["semantics"], z["mask_lidar"], z["mask_camera"]
    rng = np.random.default_rng(seed)
    out = []
    for i in range(count):
        shift = (int(rng.integers(-3, 4)), int(rng.integers(-3, 4)))
        gt = np.roll(sem, shift, axis=(0, 1))
        pred = gt.copy()
        flip = rng.random(gt.shape) < rng.uniform(0.02, 0.3)
        pred[flip] = rng.integers(0, 18, size=int(flip.sum()))
        out.append((gt, pred, np.roll(lidar, shift, axis=(0, 1)), np.roll(camera, shift, axis=(0, 1))))
    return out


def synthetic_frames(count: int, seed: int = 1):
    """Random but plausible frames: mostly free, masks nested."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        occupied = rng.random((200, 200, 16)) < 0.07
        gt = np.where(occupied, rng.integers(0, 17, size=(200, 200, 16)), 17).astype(np.uint8)
        pred = np.where(rng.random(gt.shape) < 0.2, rng.integers(0, 18, size=gt.shape), gt).astype(np.uint8)
        lidar = (rng.random(gt.shape) < 0.1) | occupied
        camera = lidar & (rng.random(gt.shape) < 0.7)
        out.append((gt, pred, lidar.astype(np.uint8), camera.astype(np.uint8)))
    return out


class OfficialMetric:
    """The arithmetic of the challenge's Metric_mIoU, written from its definition: one
    float64 confusion matrix by bincount over the masked voxels with 0 <= gt < n, IoU =
    diag / (row + col - diag), the printed lines rounded to 2 decimals."""

    def __init__(self, num_classes=18, use_lidar_mask=False, use_image_mask=False):
        self.n, self.lidar, self.image = num_classes, use_lidar_mask, use_image_mask
        self.hist = np.zeros((num_classes, num_classes))
        self.cnt = 0

    def add_batch(self, pred, gt, mask_lidar, mask_camera):
        self.cnt += 1
        if self.image:
            gt, pred = gt[mask_camera], pred[mask_camera]
        elif self.lidar:
            gt, pred = gt[mask_lidar], pred[mask_lidar]
        gt, pred = gt.flatten(), pred.flatten()
        k = (gt >= 0) & (gt < self.n)
        self.hist += np.bincount(self.n * gt[k].astype(int) + pred[k].astype(int),
                                 minlength=self.n ** 2).reshape(self.n, self.n)

    def lines(self, names):
        with np.errstate(divide="ignore", invalid="ignore"):
            iou = np.diag(self.hist) / (self.hist.sum(1) + self.hist.sum(0) - np.diag(self.hist))
        out = [f"===> per class IoU of {self.cnt} samples:"]
        for c in range(self.n - 1):
            out.append(f"===> {names[c]} - IoU = " + str(round(iou[c] * 100, 2)))
        with np.errstate(invalid="ignore"):
            import warnings
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                m = np.nanmean(iou[: self.n - 1])
        out.append(f"===> mIoU of {self.cnt} samples: " + str(round(m * 100, 2)))
        return out


@pytest.fixture
def sample_arrays():
    z = np.load(SAMPLE)
    return z["semantics"], z["mask_lidar"], z["mask_camera"]
