"""The benchmark metrics with the field's own interfaces: `Metric` is the CVPR 2023 occupancy
challenge's `Metric_mIoU` (same constructor, same `add_batch`, same printed lines and numbers),
and `RayIoU` / `rayiou` are SparseOcc's RayIoU (`main_rayiou`), computed without a GPU."""
from __future__ import annotations

import warnings
from typing import Any, Optional, Sequence

import numpy as np

from . import _arrays, _occ3d
from ._label import Grid, grid_args

OCC3D_NUSCENES_CLASSES = [
    "others", "barrier", "bicycle", "bus", "car", "construction_vehicle", "motorcycle",
    "pedestrian", "traffic_cone", "trailer", "truck", "driveable_surface", "other_flat",
    "sidewalk", "terrain", "manmade", "vegetation", "free",
]
OCC3D_WAYMO_CLASSES = [
    "general_object", "vehicle", "pedestrian", "sign", "cyclist", "traffic_light", "pole",
    "construction_cone", "bicycle", "motorcycle", "building", "vegetation", "tree_trunk",
    "road", "walkable", "free",
]

#: The nuScenes LIDAR_TOP in the ego frame: RayIoU's origin when a frame gives none.
LIDAR_TOP = (0.985793, 0.0, 1.84019)

#: RayIoU's depth thresholds, metres.
THRESHOLDS = (1, 2, 4)


def class_names_for(num_classes: int) -> list:
    if num_classes == 18:
        return list(OCC3D_NUSCENES_CLASSES)
    if num_classes == 16:
        return list(OCC3D_WAYMO_CLASSES)
    return [f"class_{i}" for i in range(num_classes - 1)] + ["free"]


def _nanmean(a: np.ndarray) -> np.float64:
    """`np.nanmean`, NaN without a warning when every value is NaN."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.nanmean(a)


def _frames(a: np.ndarray) -> int:
    """Frames in an array: a leading batch axis when it has 4 or more dimensions."""
    return a.shape[0] if a.ndim >= 4 else 1


class Metric:
    """The official challenge metric, `Metric_mIoU` of CVPR2023-3D-Occupancy-Prediction
    (`projects/mmdet3d_plugin/datasets/occ_metrics.py`), as a drop-in::

        from occ3d import Metric as Metric_mIoU

    One confusion matrix `hist[gt][pred]` is summed over the voxels of every frame added: all
    voxels, or those of `mask_camera` (`use_image_mask`) or `mask_lidar` (`use_lidar_mask`).
    Ground-truth values outside `0..num_classes-1` (255 = ignore) are left out, as the official
    class leaves them out. `count_miou()` prints the official lines (per-class IoU and the mIoU
    over every class but free, rounded to 2 decimals) and returns the mIoU.

    `add_batch` also takes batches: arrays of shape `(B, X, Y, Z)` count as B samples.
    Semantics may be of any integer dtype, masks bool or integer; numpy arrays, torch CPU
    tensors and anything `np.asarray` takes. The counting runs in Rust with the GIL released.

    Attributes: `hist` (float64, as the official class keeps it), `confusion_matrix` (uint64),
    `cnt` (samples added), `class_names`.
    """

    def __init__(self, save_dir: str = ".", num_classes: int = 18,
                 use_lidar_mask: bool = False, use_image_mask: bool = False) -> None:
        self.save_dir = save_dir
        self.num_classes = num_classes
        self.use_lidar_mask = use_lidar_mask
        self.use_image_mask = use_image_mask
        self.class_names = class_names_for(num_classes)
        self.point_cloud_range = [-40.0, -40.0, -1.0, 40.0, 40.0, 5.4]
        self.occupancy_size = [0.4, 0.4, 0.4]
        self.cnt = 0
        self._matrix = _occ3d.ConfusionMatrix(num_classes)

    def add_batch(self, semantics_pred: Any, semantics_gt: Any,
                  mask_lidar: Any = None, mask_camera: Any = None) -> None:
        """Adds one frame (`X, Y, Z`) or a batch (`B, X, Y, Z`) of predictions and truths."""
        gt = _arrays.ground_truth(semantics_gt, "semantics_gt", self.num_classes)
        pred = _arrays.semantics(semantics_pred, "semantics_pred", self.num_classes)
        _arrays.same_shape(pred, gt, "semantics_pred and semantics_gt")
        mask = None
        if self.use_image_mask:
            mask = _arrays.mask(mask_camera, "mask_camera", gt.shape)
        elif self.use_lidar_mask:
            mask = _arrays.mask(mask_lidar, "mask_lidar", gt.shape)
        self._matrix.add(gt, pred, mask)
        self.cnt += _frames(gt)

    @property
    def confusion_matrix(self) -> np.ndarray:
        """`hist[gt][pred]` as uint64."""
        return self._matrix.counts()

    @property
    def hist(self) -> np.ndarray:
        """`hist[gt][pred]` as float64, as the official class holds it."""
        return self._matrix.counts().astype(np.float64)

    def per_class_iu(self, hist: np.ndarray) -> np.ndarray:
        """IoU of each class of `hist`; NaN where a class has no union."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.diag(hist) / (hist.sum(1) + hist.sum(0) - np.diag(hist))

    @property
    def iou(self) -> np.ndarray:
        """Per-class IoU in [0, 1] (free included, last); NaN where a class has no union."""
        return self.per_class_iu(self.hist)

    def count_miou(self) -> float:
        """Prints the official lines and returns the mIoU (x 100, unrounded)."""
        mIoU = self.per_class_iu(self.hist)
        print(f"===> per class IoU of {self.cnt} samples:")
        for ind_class in range(self.num_classes - 1):
            print(f"===> {self.class_names[ind_class]} - IoU = " + str(round(mIoU[ind_class] * 100, 2)))
        miou = _nanmean(mIoU[: self.num_classes - 1]) * 100
        print(f"===> mIoU of {self.cnt} samples: " + str(round(miou, 2)))
        return float(miou)

    def reset(self) -> None:
        """Forgets every frame added."""
        self._matrix = _occ3d.ConfusionMatrix(self.num_classes)
        self.cnt = 0


def _origins(value: Any) -> np.ndarray:
    """A frame's origins as float64 `(T, 3)`; SparseOcc's `(1, T, 3)` batches too."""
    if value is None:
        return np.array([LIDAR_TOP], dtype=np.float64)
    a = _arrays.as_array(value, "origins").astype(np.float64)
    if a.ndim == 3 and a.shape[0] == 1:
        a = a[0]
    if a.ndim == 1 and a.shape == (3,):
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != 3 or len(a) == 0:
        raise ValueError(f"origins must be T x 3, not {a.shape}")
    return np.ascontiguousarray(a)


class RayIoU:
    """RayIoU (SparseOcc, the CVPR 2024 occupancy metric), accumulated like `Metric`.

    From each origin (the frame's LiDAR positions in its ego frame; by default the nuScenes
    LIDAR_TOP) 39 x 360 rays are cast into the ground truth and the prediction; each stops at
    its first occupied voxel. Rays whose ground truth is free are dropped; a ray is a true
    positive of class c at threshold t (1, 2, 4 m) when both classes are c and the depths differ
    by less than t. By default the rays follow SparseOcc's own code exactly (float32 inputs, the
    truncated start voxel, its tie order and step bound), so the numbers equal published ones and
    the command line's `eval --rayiou`; `exact=True` casts exact float64 rays instead (not
    comparable with published figures). No GPU is used.

    `add_batch(semantics_pred, semantics_gt, origins)` takes one frame `(X, Y, Z)` with origins
    `(T, 3)`, or a batch `(B, X, Y, Z)` with a list of B origin arrays (or `(B, T, 3)`).
    `count_rayiou()` prints the table and returns SparseOcc's dict: `RayIoU`, `RayIoU@1`,
    `RayIoU@2`, `RayIoU@4`, as fractions.
    """

    def __init__(self, num_classes: int = 18, exact: bool = False,
                 class_names: Optional[Sequence[str]] = None, grid: Any = None) -> None:
        self.num_classes = num_classes
        self.exact = exact
        self.class_names = list(class_names) if class_names is not None else class_names_for(num_classes)
        if len(self.class_names) != num_classes:
            raise ValueError(f"{len(self.class_names)} class names for {num_classes} classes")
        self.grid = Grid.of(grid)
        self.cnt = 0
        self.rays_kept: list = []
        self._counts = None

    def _counts_for(self, dims: tuple):
        if self._counts is None:
            self._counts = _occ3d.RayIoUCounts(self.num_classes, list(dims), self.exact,
                                               **grid_args(self.grid))
        return self._counts

    def add_batch(self, semantics_pred: Any, semantics_gt: Any, origins: Any = None) -> None:
        """Adds one frame or a batch; see the class documentation."""
        gt = _arrays.semantics(semantics_gt, "semantics_gt", self.num_classes)
        pred = _arrays.semantics(semantics_pred, "semantics_pred", self.num_classes)
        _arrays.same_shape(pred, gt, "semantics_pred and semantics_gt")
        if gt.ndim == 3:
            gts, preds, origin_sets = [gt], [pred], [_origins(origins)]
        elif gt.ndim == 4:
            gts, preds = list(gt), list(pred)
            if origins is None:
                origin_sets = [_origins(None)] * len(gts)
            else:
                origin_sets = [_origins(o) for o in origins]
            if len(origin_sets) != len(gts):
                raise ValueError(f"{len(origin_sets)} origin sets for {len(gts)} frames")
        else:
            raise ValueError(f"semantics must be X x Y x Z or B x X x Y x Z, not {gt.shape}")
        self._add(gts, preds, origin_sets)

    def _add(self, gts: list, preds: list, origin_sets: list) -> None:
        """Adds frames given as lists of checked uint8 grids and `(T, 3)` origins."""
        counts = self._counts_for(gts[0].shape)
        self.rays_kept.extend(counts.add_frames([np.ascontiguousarray(g) for g in gts],
                                                [np.ascontiguousarray(p) for p in preds],
                                                origin_sets))
        self.cnt += len(gts)

    @property
    def iou(self) -> np.ndarray:
        """IoU per threshold and class (free excluded), shape `(3, num_classes - 1)`."""
        if self._counts is None:
            return np.full((len(THRESHOLDS), self.num_classes - 1), np.nan)
        tp = self._counts.tp().astype(np.float64)
        gt = self._counts.gt().astype(np.float64)
        pred = self._counts.pred().astype(np.float64)
        with np.errstate(divide="ignore", invalid="ignore"):
            return (tp / (gt + pred - tp))[:, :-1]

    def result(self) -> dict:
        """SparseOcc's dict: `RayIoU` and `RayIoU@1/2/4`, fractions."""
        iou = self.iou
        return {
            "RayIoU": float(_nanmean(iou)),
            "RayIoU@1": float(_nanmean(iou[0])),
            "RayIoU@2": float(_nanmean(iou[1])),
            "RayIoU@4": float(_nanmean(iou[2])),
        }

    def count_rayiou(self) -> dict:
        """Prints the per-class table (as fractions, 3 decimals) and returns `result()`."""
        iou, result = self.iou, self.result()
        width = max(len(n) for n in self.class_names[:-1] + ["MEAN"])
        print(f"{'Class Names':<{width}}  RayIoU@1  RayIoU@2  RayIoU@4")
        for i, name in enumerate(self.class_names[:-1]):
            print(f"{name:<{width}}  {iou[0][i]:8.3f}  {iou[1][i]:8.3f}  {iou[2][i]:8.3f}")
        print(f"{'MEAN':<{width}}  {result['RayIoU@1']:8.3f}  {result['RayIoU@2']:8.3f}  {result['RayIoU@4']:8.3f}")
        return result


def rayiou(sem_pred_list: Sequence[Any], sem_gt_list: Sequence[Any],
           lidar_origin_list: Optional[Sequence[Any]] = None,
           occ_class_names: Optional[Sequence[str]] = None, exact: bool = False,
           grid: Any = None) -> dict:
    """SparseOcc's `main_rayiou` in one call, without a GPU: per-frame predictions, ground
    truths and LiDAR origins (each `(T, 3)`, or SparseOcc's `(1, T, 3)`; the nuScenes LIDAR_TOP
    when left out). Prints the table and returns `{'RayIoU', 'RayIoU@1', 'RayIoU@2',
    'RayIoU@4'}` as fractions, the numbers of the command line's `eval --rayiou`."""
    names = list(occ_class_names) if occ_class_names is not None else None
    n = len(names) if names is not None else 18
    metric = RayIoU(num_classes=n, exact=exact, class_names=names, grid=grid)
    if lidar_origin_list is None:
        lidar_origin_list = [None] * len(sem_gt_list)
    if not (len(sem_pred_list) == len(sem_gt_list) == len(lidar_origin_list)):
        raise ValueError("give one prediction, ground truth and origin set per frame")
    # Frames go to the native side a few at a time, so that they are cast in parallel without
    # holding the whole dataset's arrays converted at once.
    chunk = 16
    for start in range(0, len(sem_gt_list), chunk):
        end = start + chunk
        gts = [_arrays.semantics(g, "semantics_gt", n) for g in sem_gt_list[start:end]]
        preds = [_arrays.semantics(p, "semantics_pred", n).reshape(g.shape)
                 for p, g in zip(sem_pred_list[start:end], gts)]
        for g in gts:
            if g.ndim != 3 or g.shape != gts[0].shape:
                raise ValueError(f"frames must share one X x Y x Z shape, not {g.shape}")
        metric._add(gts, preds, [_origins(o) for o in lidar_origin_list[start:end]])
    return metric.count_rayiou()


def cast_rays(semantics_gt: Any, semantics_pred: Any, origins: Any = None,
              num_classes: int = 18, exact: bool = False, grid: Any = None) -> dict:
    """Every RayIoU ray of one frame, kept or not, origin by origin and each origin's 39 x 360
    directions in SparseOcc's order: the class and depth where it stops in the ground truth and
    in the prediction, and whether the depths agree within 1, 2 and 4 m (`within`, `N x 3`).
    What `RayIoU` counts, for looking at single rays."""
    gt = _arrays.semantics(semantics_gt, "semantics_gt", num_classes)
    pred = _arrays.semantics(semantics_pred, "semantics_pred", num_classes)
    _arrays.same_shape(pred, gt, "semantics_pred and semantics_gt")
    if gt.ndim != 3:
        raise ValueError(f"semantics must be X x Y x Z, not {gt.shape}")
    counts = _occ3d.RayIoUCounts(num_classes, list(gt.shape), exact, **grid_args(Grid.of(grid)))
    return counts.cast(gt, pred, _origins(origins))
