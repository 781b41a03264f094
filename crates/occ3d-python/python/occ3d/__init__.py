"""occ3d: Occ3D semantic occupancy labels from Python, by Occ3D Studio's Rust libraries.

- `load(path)` / `save(path, label)`: label files (Occ3D-nuScenes, Occ3D-Waymo);
- `Metric`: the CVPR 2023 challenge's `Metric_mIoU`, same interface and numbers, faster;
- `RayIoU`, `rayiou(...)`: RayIoU exactly as SparseOcc computes it, without a GPU;
  `cast_rays` for single rays;
- `lidar_visibility`, `camera_visibility`, `keyframe_cameras`: the masks of Algorithms 2 and 3;
- `render(label, ...)`: an `H x W x 3` image through the headless renderer;
- `generate(dataroot, out, ...)`, `check(root)`: the label pipeline and its quality report.

Every call that computes releases the GIL. Bad input raises ValueError, a missing file
FileNotFoundError, another failed read or write OSError, each with a one-line message naming
the file and the problem.
"""
from ._label import Grid, Label, OCC3D_NUSCENES, OCC3D_WAYMO_FINE, load, save
from ._metric import LIDAR_TOP, THRESHOLDS, Metric, RayIoU, cast_rays, rayiou
from ._occ3d import __version__
from ._pipeline import check, generate
from ._render import render
from ._visibility import camera_visibility, keyframe_cameras, lidar_visibility

__all__ = [
    "Grid", "Label", "OCC3D_NUSCENES", "OCC3D_WAYMO_FINE", "load", "save",
    "LIDAR_TOP", "THRESHOLDS", "Metric", "RayIoU", "cast_rays", "rayiou",
    "check", "generate", "render",
    "camera_visibility", "keyframe_cameras", "lidar_visibility", "__version__",
]
