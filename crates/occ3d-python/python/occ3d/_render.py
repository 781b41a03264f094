"""Headless renders of labels through the studio's renderer, as `H x W x 3` uint8 images."""
from __future__ import annotations

from typing import Any, Optional, Sequence, Tuple, Union

import numpy as np

from . import _arrays, _occ3d
from ._label import Label, grid_args
from ._visibility import _camera_dict

LAYERS = ("semantics", "lidar", "camera", "panels")


def render(label: Label, layer: str = "semantics", view: Union[str, dict] = "persp",
           size: Tuple[int, int] = (1280, 720), yaw: float = 180.0, pitch: float = 80.0,
           distance: float = 100.0, target: Sequence[float] = (0.0, 0.0, 0.0),
           image: Any = None, opacity: float = 0.6, hide: Sequence[str] = (),
           z_range: Optional[Tuple[int, int]] = None, ego: bool = True) -> np.ndarray:
    """Renders `label` (from `occ3d.load`, or a `Label` made by hand) and returns an
    `H x W x 3` uint8 RGB image, ready for TensorBoard or W&B.

    - `layer`: `semantics` (class colours), `lidar` (LiDAR-unobserved grey), `camera` (also
      LiDAR-only voxels white), or `panels` (the three side by side, as the official figure;
      the image is then three times as wide).
    - `view`: `persp` (an orbit camera: `yaw`, `pitch` in degrees, `distance` in metres,
      around `target`), `bev` (top-down, x up the image), or a camera dict as
      `camera_visibility` takes it (the image takes its size; `image`, an `H x W x 3` uint8
      picture, goes under the voxels at `opacity`).
    - `hide`: class names not drawn; `z_range`: the inclusive z indices drawn.

    Needs a graphics adapter (a GPU driver, or Mesa's lavapipe: `apt-get install
    mesa-vulkan-drivers libvulkan1`); without one it raises ValueError saying so.
    """
    if not isinstance(label, Label):
        raise ValueError("render takes an occ3d.Label (from occ3d.load)")
    if layer not in LAYERS:
        raise ValueError(f"layer {layer!r}: expected one of {', '.join(LAYERS)}")
    layers = ["semantics", "lidar", "camera"] if layer == "panels" else [layer]
    camera = None
    if isinstance(view, dict):
        camera, view = _camera_dict(view, 0), "camera"
    width, height = (int(v) for v in size)
    picture = None if image is None else np.ascontiguousarray(_arrays.as_array(image, "image"), dtype=np.uint8)
    sem = np.ascontiguousarray(label.semantics, dtype=np.uint8)
    lidar = _arrays.mask(label.mask_lidar, "mask_lidar", sem.shape)
    cam = _arrays.mask(label.mask_camera, "mask_camera", sem.shape)
    return _occ3d.render(sem, lidar, cam, label.flavour, layers, view, width, height,
                         yaw=float(yaw), pitch=float(pitch), distance=float(distance),
                         target=[float(t) for t in target], camera=camera, image=picture,
                         opacity=float(opacity), hide=list(hide),
                         z_range=None if z_range is None else tuple(int(z) for z in z_range),
                         ego=bool(ego), **grid_args(label.grid))
