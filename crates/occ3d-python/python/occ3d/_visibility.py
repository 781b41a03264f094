"""LiDAR and camera visibility (the paper's Algorithms 2 and 3) over numpy arrays, by the same
passes as the command line's `visibility`, so the masks are bit-identical to its."""
from __future__ import annotations

import os
from typing import Any, Optional, Sequence, Tuple

import numpy as np

from . import _arrays, _occ3d
from ._label import Grid, Label, grid_args, num_classes


def _grid_and_semantics(semantics: Any, grid: Any, flavour: Optional[str]):
    if isinstance(semantics, Label):
        label = semantics
        return label.semantics, Grid.of(grid) or label.grid, flavour or label.flavour
    flavour = flavour or "nuscenes"
    sem = _arrays.semantics(semantics, "semantics", num_classes(flavour))
    if sem.ndim != 3:
        raise ValueError(f"semantics must be X x Y x Z, not {sem.shape}")
    return sem, Grid.of(grid), flavour


def lidar_visibility(semantics: Any, points: Any, origins: Any, grid: Any = None,
                     flavour: Optional[str] = None) -> Tuple[np.ndarray, np.ndarray]:
    """The LiDAR mask of the rays from `origins` to `points` (each N x 3 in the label's ego
    frame, float32 or float64; `origins` may also be one 3-vector for every point) on the grid
    of `semantics` (an array or a `Label`). Returns `(mask_lidar, state)`, uint8 `X x Y x Z`:
    the mask is 1 where a ray passed or a point lies, the state 0 unobserved, 1 free, 2 holding
    a point. A ray walks the voxels from its origin to its point (Amanatides-Woo); the order of
    the points does not matter. `grid` (a `Grid` or `{'range', 'voxel_size'}`) is needed only
    off the release grids."""
    sem, grid, flavour = _grid_and_semantics(semantics, grid, flavour)
    p = _arrays.points(points, "points")
    o = _arrays.as_array(origins, "origins")
    if o.shape == (3,):
        o = np.broadcast_to(o, p.shape)
    o = _arrays.points(o, "origins")
    if len(o) != len(p):
        raise ValueError(f"{len(p)} points but {len(o)} origins: give one origin per point, or one for all")
    sem = np.ascontiguousarray(sem, dtype=np.uint8)
    return _occ3d.lidar_visibility(sem, p, o, flavour, **grid_args(grid))


def camera_visibility(semantics: Any, cameras: Sequence[dict], mask_lidar: Any = None,
                      pixel_stride: int = 1, grid: Any = None,
                      flavour: Optional[str] = None) -> np.ndarray:
    """The voxels `cameras` observe over the occupancy of `semantics` (an array or a `Label`):
    one ray through the centre of every `pixel_stride`-th pixel, stopping at the first occupied
    voxel, which is observed. With `mask_lidar`, only the voxels it also holds (the label's
    `mask_camera`, as the command line writes it). Returns uint8 `X x Y x Z`.

    Each camera is a dict: `intrinsic` (3 x 3), `width`, `height`, its camera -> ego pose as
    `translation` (3) and `rotation` (quaternion w, x, y, z), or as a 4 x 4 `extrinsic`; and
    optionally `distortion` (OpenCV k1, k2, p1, p2, k3) and `name`. `keyframe_cameras` gives
    them for a dataset keyframe."""
    sem, grid, flavour = _grid_and_semantics(semantics, grid, flavour)
    cams = [_camera_dict(c, i) for i, c in enumerate(cameras)]
    lidar = None if mask_lidar is None else _arrays.mask(mask_lidar, "mask_lidar", sem.shape)
    if int(pixel_stride) < 1:
        raise ValueError("pixel_stride must be at least 1")
    sem = np.ascontiguousarray(sem, dtype=np.uint8)
    return _occ3d.camera_visibility(sem, cams, flavour, mask_lidar=lidar,
                                    pixel_stride=int(pixel_stride), **grid_args(grid))


def _camera_dict(camera: Any, i: int) -> dict:
    if not isinstance(camera, dict):
        raise ValueError(f"camera {i} is not a dict")
    out = dict(camera)
    for key, shape in (("intrinsic", (3, 3)), ("extrinsic", (4, 4)), ("translation", (3,)),
                       ("rotation", (4,)), ("distortion", (5,))):
        if out.get(key) is not None:
            a = np.asarray(out[key], dtype=np.float64)
            if a.shape != shape:
                raise ValueError(f"camera {i}: '{key}' has shape {a.shape}, expected {shape}")
            out[key] = a.tolist()
    for key in ("width", "height"):
        if key in out:
            out[key] = int(out[key])
    return out


def keyframe_cameras(root: "os.PathLike[str] | str", token: str) -> list:
    """The cameras of keyframe `token` (a sample token; for Waymo the frame's timestamp) of a
    nuScenes-layout dataroot or Waymo segment, in that keyframe's ego frame, as dicts
    `camera_visibility` takes."""
    return _occ3d.keyframe_cameras(os.fspath(root), str(token))
