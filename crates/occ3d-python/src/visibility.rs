//! Visibility from numpy: the LiDAR mask and voxel states of any rays (Algorithm 2), the
//! voxels cameras observe over a label's occupancy (Algorithm 3), and a keyframe's cameras as
//! the pipeline and the `visibility` command see them. Both passes are the command line's own.

use std::path::PathBuf;

use glam::{DMat3, DQuat, DVec3};
use numpy::PyReadonlyArrayDyn;
use occ3d_core::datasets::source::{find_keyframe, open_scenes};
use occ3d_core::geometry::{Distortion, Lens, PinholeCamera, Pose};
use occ3d_core::visibility::recompute::{CameraInputs, lidar_of_rays, observed_by_cameras};
use occ3d_core::visibility::{CameraVisibilityOptions, CpuCameraCaster, camera_mask};
use occ3d_core::{Dense3, Error};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::arrays::{dims_of, points, slice, to_numpy};
use crate::errors::{compute, invalid};
use crate::labels::{flavour, grid};

/// The LiDAR mask and per-voxel state (0 unobserved, 1 free, 2 holding a point) of the rays
/// `origins[i] -> points[i]` (float32 `N x 3`, the label's ego frame) on the grid of
/// `semantics`.
#[pyfunction]
#[pyo3(signature = (semantics, ray_points, ray_origins, flavour_name, grid_range=None, voxel_size=None))]
pub fn lidar_visibility<'py>(
    py: Python<'py>,
    semantics: PyReadonlyArrayDyn<'_, u8>,
    ray_points: PyReadonlyArrayDyn<'_, f32>,
    ray_origins: PyReadonlyArrayDyn<'_, f32>,
    flavour_name: &str,
    grid_range: Option<[f64; 6]>,
    voxel_size: Option<[f64; 3]>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let dims = dims_of(&semantics, "semantics")?;
    let grid = grid(dims, grid_range, voxel_size)?;
    let taxonomy = flavour(flavour_name)?.taxonomy();
    let p = points(&ray_points, "points")?;
    let o = points(&ray_origins, "origins")?;
    let lidar = compute(py, || lidar_of_rays(&grid, taxonomy, &p, &o))?;
    let mask = lidar.mask();
    Ok((
        to_numpy(py, mask)?.into_any(),
        to_numpy(py, lidar.state)?.into_any(),
    ))
}

fn item<'py, T: for<'a> FromPyObject<'a, 'py>>(
    d: &Bound<'py, PyDict>,
    key: &str,
    i: usize,
) -> PyResult<Option<T>> {
    match d.get_item(key)? {
        Some(v) if !v.is_none() => v
            .extract::<T>()
            .map(Some)
            .map_err(|e| invalid(format!("camera {i}: '{key}': {}", Into::<PyErr>::into(e)))),
        _ => Ok(None),
    }
}

fn required<'py, T: for<'a> FromPyObject<'a, 'py>>(
    d: &Bound<'py, PyDict>,
    key: &str,
    i: usize,
) -> PyResult<T> {
    item(d, key, i)?.ok_or_else(|| invalid(format!("camera {i} has no '{key}'")))
}

/// A quaternion `[w, x, y, z]` within 1e-9 of unit length as it is (so that the rotations
/// `keyframe_cameras` gives come back bit for bit), any other normalised.
fn rotation([w, x, y, z]: [f64; 4]) -> DQuat {
    let q = DQuat::from_xyzw(x, y, z, w);
    if (q.length_squared() - 1.0).abs() < 1e-9 {
        q
    } else {
        q.normalize()
    }
}

/// A camera from its dict: `intrinsic` (3 x 3), `width`, `height`, the camera -> ego pose as
/// `translation` and `rotation` (`[w, x, y, z]`) or as a 4 x 4 `extrinsic`, and optionally
/// `distortion` (OpenCV k1, k2, p1, p2, k3) and `name`.
pub fn camera_of(d: &Bound<'_, PyDict>, i: usize) -> PyResult<PinholeCamera> {
    let cam_to_ego = match item::<[[f64; 4]; 4]>(d, "extrinsic", i)? {
        Some(m) => Pose {
            rotation: DQuat::from_mat3(&DMat3::from_cols_array_2d(&[
                [m[0][0], m[1][0], m[2][0]],
                [m[0][1], m[1][1], m[2][1]],
                [m[0][2], m[1][2], m[2][2]],
            ]))
            .normalize(),
            translation: DVec3::new(m[0][3], m[1][3], m[2][3]),
        },
        None => Pose {
            rotation: rotation(required(d, "rotation", i)?),
            translation: DVec3::from(required::<[f64; 3]>(d, "translation", i)?),
        },
    };
    let lens = item::<[f64; 5]>(d, "distortion", i)?
        .and_then(|[k1, k2, p1, p2, k3]| Lens::new(Distortion { k1, k2, p1, p2, k3 }));
    let camera = PinholeCamera {
        name: item(d, "name", i)?.unwrap_or_else(|| format!("camera {i}")),
        width: required(d, "width", i)?,
        height: required(d, "height", i)?,
        intrinsics: required(d, "intrinsic", i)?,
        cam_to_ego,
        lens,
    };
    camera.validate().map_err(invalid)?;
    Ok(camera)
}

/// The voxels `cameras` (a list of dicts) observe over the occupancy of `semantics`, one ray
/// through every `pixel_stride`-th pixel centre; with `mask_lidar`, only those it holds too
/// (the label's `mask_camera`).
#[pyfunction]
#[pyo3(signature = (semantics, cameras, flavour_name, mask_lidar=None, pixel_stride=1, grid_range=None, voxel_size=None))]
#[allow(clippy::too_many_arguments)]
pub fn camera_visibility<'py>(
    py: Python<'py>,
    semantics: PyReadonlyArrayDyn<'_, u8>,
    cameras: Bound<'py, PyList>,
    flavour_name: &str,
    mask_lidar: Option<PyReadonlyArrayDyn<'_, u8>>,
    pixel_stride: u32,
    grid_range: Option<[f64; 6]>,
    voxel_size: Option<[f64; 3]>,
) -> PyResult<Bound<'py, PyAny>> {
    let dims = dims_of(&semantics, "semantics")?;
    let grid = grid(dims, grid_range, voxel_size)?;
    let taxonomy = flavour(flavour_name)?.taxonomy();
    let cams = cameras
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let d = c
                .cast_into::<PyDict>()
                .map_err(|_| invalid(format!("camera {i} is not a dict")))?;
            camera_of(&d, i)
        })
        .collect::<PyResult<Vec<_>>>()?;
    let sem = Dense3::from_vec(dims, slice(&semantics, "semantics", &dims)?.to_vec())
        .expect("shape checked");
    let lidar = mask_lidar
        .as_ref()
        .map(|m| {
            Ok::<_, PyErr>(
                Dense3::from_vec(dims, slice(m, "mask_lidar", &dims)?.to_vec())
                    .expect("shape checked"),
            )
        })
        .transpose()?;
    let observed = compute(py, || {
        let inputs = CameraInputs {
            cameras: &cams,
            options: CameraVisibilityOptions { pixel_stride },
            cast_by: &CpuCameraCaster,
        };
        let observed = observed_by_cameras(&grid, taxonomy, &sem, inputs)?;
        match &lidar {
            Some(l) => camera_mask(&observed, l),
            None => Ok(observed),
        }
    })?;
    Ok(to_numpy(py, observed)?.into_any())
}

/// The cameras of keyframe `token` of a nuScenes-layout root or Waymo segment, in its ego
/// frame, as `camera_visibility` takes them.
#[pyfunction]
pub fn keyframe_cameras<'py>(
    py: Python<'py>,
    root: PathBuf,
    token: String,
) -> PyResult<Bound<'py, PyList>> {
    let cams = compute(py, || {
        let ds = open_scenes(&root, None)?;
        let (seq, kf) = find_keyframe(ds.as_ref(), &token)?;
        let k = &seq.keyframes[kf];
        Ok::<_, Error>(
            k.cameras
                .iter()
                .map(|c| seq.camera_in_keyframe(k, c))
                .collect::<Vec<_>>(),
        )
    })?;
    let out = PyList::empty(py);
    for c in cams {
        let d = PyDict::new(py);
        d.set_item("name", &c.name)?;
        d.set_item("width", c.width)?;
        d.set_item("height", c.height)?;
        d.set_item("intrinsic", c.intrinsics)?;
        d.set_item("translation", c.cam_to_ego.translation.to_array())?;
        d.set_item("rotation", c.cam_to_ego.rotation_wxyz())?;
        match &c.lens {
            Some(lens) => {
                let k = lens.distortion();
                d.set_item("distortion", [k.k1, k.k2, k.p1, k.p2, k.k3])?
            }
            None => d.set_item("distortion", py.None())?,
        }
        out.append(d)?;
    }
    Ok(out)
}
