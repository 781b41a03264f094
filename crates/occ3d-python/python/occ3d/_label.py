"""Label files: `load` reads any file the command line reads, `save` writes one atomically."""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any, Optional, Sequence

import numpy as np

from . import _arrays, _occ3d


@dataclass(frozen=True)
class Grid:
    """A voxel grid: `range` [xmin, ymin, zmin, xmax, ymax, zmax] and `voxel_size` in metres."""

    range: tuple
    voxel_size: tuple

    @property
    def dims(self) -> tuple:
        """Voxels per axis."""
        return tuple(int(round((self.range[k + 3] - self.range[k]) / self.voxel_size[k]))
                     for k in range(3))

    @staticmethod
    def of(value: Any) -> Optional["Grid"]:
        """A Grid, a dict with `range` and `voxel_size`, or None."""
        if value is None or isinstance(value, Grid):
            return value
        if isinstance(value, dict) and {"range", "voxel_size"} <= set(value):
            return Grid(tuple(float(v) for v in value["range"]),
                        tuple(float(v) for v in value["voxel_size"]))
        raise ValueError(f"grid must be occ3d.Grid or a dict with 'range' and 'voxel_size', not {value!r}")


OCC3D_NUSCENES = Grid((-40.0, -40.0, -1.0, 40.0, 40.0, 5.4), (0.4, 0.4, 0.4))
OCC3D_WAYMO_FINE = Grid((-80.0, -80.0, -5.0, 80.0, 80.0, 7.8), (0.1, 0.1, 0.2))

FLAVOURS = {"nuscenes": 18, "waymo": 16}


def grid_args(grid: Optional[Grid]) -> dict:
    """The native functions' grid keywords."""
    if grid is None:
        return {}
    return {"grid_range": list(grid.range), "voxel_size": list(grid.voxel_size)}


def num_classes(flavour: str) -> int:
    if flavour not in FLAVOURS:
        raise ValueError(f"flavour must be 'nuscenes' or 'waymo', not {flavour!r}")
    return FLAVOURS[flavour]


@dataclass
class Label:
    """An occupancy label: class ids and masks on a grid, in the ego frame, `[x, y, z]` order.

    `semantics` holds class ids (free is the last class: 17 for nuScenes, 15 for Waymo),
    `mask_lidar` and `mask_camera` are uint8 0/1, `go_instances` (uint16, 0 = none) the
    general-object instances when the file has them; Waymo labels also carry `infov` and
    `ego2global`. `flow` (float32, X x Y x Z x 2: `[vx, vy]` in m/s in the ego frame, as OpenOcc
    v2 lays it out) is there when the file has it (`generate --flow`).
    """

    semantics: np.ndarray
    mask_lidar: np.ndarray
    mask_camera: np.ndarray
    grid: Grid
    flavour: str = "nuscenes"
    class_names: list = field(default_factory=list)
    go_instances: Optional[np.ndarray] = None
    infov: Optional[np.ndarray] = None
    ego2global: Optional[np.ndarray] = None
    flow: Optional[np.ndarray] = None

    @property
    def free_id(self) -> int:
        """The id of free space."""
        return num_classes(self.flavour) - 1


def load(path: "os.PathLike[str] | str") -> Label:
    """Reads a label file: an Occ3D-nuScenes `labels.npz` (or a folder holding one, or the
    older three-file form) or an Occ3D-Waymo npz. A missing file raises FileNotFoundError, a
    bad one ValueError naming the file and the problem."""
    d = _occ3d.load_file(os.fspath(path))
    r, v = d["grid_range"], d["voxel_size"]
    ego = d["ego2global"]
    return Label(
        semantics=d["semantics"],
        mask_lidar=d["mask_lidar"],
        mask_camera=d["mask_camera"],
        grid=Grid(tuple(r), tuple(v)),
        flavour=d["flavour"],
        class_names=list(d["class_names"]),
        go_instances=d["go_instances"],
        infov=d["infov"],
        ego2global=None if ego is None else np.asarray(ego, dtype=np.float64),
        flow=d["flow"],
    )


def save(
    path: "os.PathLike[str] | str",
    label: Optional[Label] = None,
    *,
    semantics: Any = None,
    mask_lidar: Any = None,
    mask_camera: Any = None,
    go_instances: Any = None,
    flow: Any = None,
    flavour: str = "nuscenes",
    grid: Any = None,
    scene: Optional[str] = None,
    token: Optional[str] = None,
) -> str:
    """Writes a label atomically (a temporary file, fsync, rename: a reader never sees half a
    file) with the keys of its flavour. Give a `Label`, or its arrays by keyword. With `scene`
    and `token`, `path` is a release root and the file goes to
    `<path>/gts/<scene>/<token>/labels.npz`, the Occ3D release layout. Returns the file's path.
    """
    if label is not None:
        semantics = label.semantics
        mask_lidar, mask_camera = label.mask_lidar, label.mask_camera
        go_instances, flavour, grid = label.go_instances, label.flavour, label.grid
        infov, ego2global, flow = label.infov, label.ego2global, label.flow
    else:
        infov, ego2global = None, None
    n = num_classes(flavour)
    sem = _arrays.semantics(semantics, "semantics", n)
    if sem.ndim != 3:
        raise ValueError(f"semantics must be X x Y x Z, not {sem.shape}")
    lidar = _arrays.mask(mask_lidar, "mask_lidar", sem.shape)
    camera = _arrays.mask(mask_camera, "mask_camera", sem.shape)
    go = None
    if go_instances is not None:
        go = _arrays.as_array(go_instances, "go_instances")
        if not np.issubdtype(go.dtype, np.integer) or (go.size and (go.min() < 0 or go.max() > 65535)):
            raise ValueError("go_instances must be integers in 0..65535")
        go = np.ascontiguousarray(go, dtype=np.uint16)
    fov = None if infov is None else _arrays.mask(infov, "infov", sem.shape)
    if flow is not None:
        flow = _arrays.as_array(flow, "flow")
        if flow.shape != sem.shape + (2,) or not np.issubdtype(flow.dtype, np.floating):
            raise ValueError(f"flow must be floats of shape {sem.shape + (2,)}, not {flow.dtype} {flow.shape}")
        flow = np.ascontiguousarray(flow, dtype=np.float32)
    target = os.fspath(path)
    if (scene is None) != (token is None):
        raise ValueError("give both scene and token (the release layout), or neither")
    if scene is not None:
        target = os.path.join(target, "gts", scene, token, "labels.npz")
        os.makedirs(os.path.dirname(target), exist_ok=True)
    ego = None if ego2global is None else np.asarray(ego2global, dtype=np.float64).tolist()
    _occ3d.save_file(target, sem, lidar, camera, flavour, go_instances=go, infov=fov,
                     ego2global=ego, flow=flow, **grid_args(Grid.of(grid)))
    return target
