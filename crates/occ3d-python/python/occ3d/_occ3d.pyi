"""Type stubs of the native module `occ3d._occ3d`; the public API is `occ3d`'s."""
from typing import Any, Callable, Optional, Sequence, Tuple

import numpy as np
import numpy.typing as npt

__version__: str

def load_file(path: str) -> dict[str, Any]: ...
def save_file(
    path: str,
    semantics: npt.NDArray[np.uint8],
    mask_lidar: npt.NDArray[np.uint8],
    mask_camera: npt.NDArray[np.uint8],
    flavour_name: str,
    grid_range: Optional[Sequence[float]] = ...,
    voxel_size: Optional[Sequence[float]] = ...,
    go_instances: Optional[npt.NDArray[np.uint16]] = ...,
    infov: Optional[npt.NDArray[np.uint8]] = ...,
    ego2global: Optional[Sequence[Sequence[float]]] = ...,
    flow: Optional[npt.NDArray[np.float32]] = ...,
) -> None: ...

class ConfusionMatrix:
    def __init__(self, num_classes: int) -> None: ...
    def add(
        self,
        gt: npt.NDArray[np.uint8],
        pred: npt.NDArray[np.uint8],
        mask: Optional[npt.NDArray[np.uint8]] = ...,
    ) -> None: ...
    def counts(self) -> npt.NDArray[np.uint64]: ...

class RayIoUCounts:
    def __init__(
        self,
        num_classes: int,
        dims: Sequence[int],
        exact: bool = ...,
        grid_range: Optional[Sequence[float]] = ...,
        voxel_size: Optional[Sequence[float]] = ...,
    ) -> None: ...
    def add_frames(
        self,
        gts: Sequence[npt.NDArray[np.uint8]],
        preds: Sequence[npt.NDArray[np.uint8]],
        frame_origins: Sequence[npt.NDArray[np.float64]],
    ) -> list[int]: ...
    def tp(self) -> npt.NDArray[np.uint64]: ...
    def gt(self) -> npt.NDArray[np.uint64]: ...
    def pred(self) -> npt.NDArray[np.uint64]: ...
    def cast(
        self,
        gt: npt.NDArray[np.uint8],
        pred: npt.NDArray[np.uint8],
        frame_origins: npt.NDArray[np.float64],
    ) -> dict[str, npt.NDArray[Any]]: ...

def lidar_visibility(
    semantics: npt.NDArray[np.uint8],
    ray_points: npt.NDArray[np.float32],
    ray_origins: npt.NDArray[np.float32],
    flavour_name: str,
    grid_range: Optional[Sequence[float]] = ...,
    voxel_size: Optional[Sequence[float]] = ...,
) -> Tuple[npt.NDArray[np.uint8], npt.NDArray[np.uint8]]: ...
def camera_visibility(
    semantics: npt.NDArray[np.uint8],
    cameras: list[dict[str, Any]],
    flavour_name: str,
    mask_lidar: Optional[npt.NDArray[np.uint8]] = ...,
    pixel_stride: int = ...,
    grid_range: Optional[Sequence[float]] = ...,
    voxel_size: Optional[Sequence[float]] = ...,
) -> npt.NDArray[np.uint8]: ...
def keyframe_cameras(root: str, token: str) -> list[dict[str, Any]]: ...
def render(
    semantics: npt.NDArray[np.uint8],
    mask_lidar: npt.NDArray[np.uint8],
    mask_camera: npt.NDArray[np.uint8],
    flavour_name: str,
    layers: Sequence[str],
    view: str,
    width: int,
    height: int,
    yaw: float = ...,
    pitch: float = ...,
    distance: float = ...,
    target: Sequence[float] = ...,
    camera: Optional[dict[str, Any]] = ...,
    image: Optional[npt.NDArray[np.uint8]] = ...,
    opacity: float = ...,
    hide: Sequence[str] = ...,
    z_range: Optional[Tuple[int, int]] = ...,
    ego: bool = ...,
    grid_range: Optional[Sequence[float]] = ...,
    voxel_size: Optional[Sequence[float]] = ...,
) -> npt.NDArray[np.uint8]: ...
def generate(
    root: str,
    out: str,
    config: Optional[Tuple[str, str]] = ...,
    scenes: Sequence[str] = ...,
    threads: Optional[int] = ...,
    shard: Optional[str] = ...,
    force: bool = ...,
    version: Optional[str] = ...,
    on_event: Optional[Callable[[str], None]] = ...,
) -> str: ...
def check(roots: Sequence[str], scene_root: Optional[str] = ...) -> str: ...
def _panic_for_tests() -> None: ...
