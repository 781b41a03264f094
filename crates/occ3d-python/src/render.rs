//! Headless renders from Python: a label's layers drawn by the studio's renderer on whatever
//! adapter wgpu finds, returned as an `H x W x 3` uint8 image (ready for TensorBoard or W&B).
//! One device serves every call of the process.

use std::sync::OnceLock;

use glam::DVec3;
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArrayDyn};
use occ3d_core::{Dense3, Error, OccLabel};
use occ3d_render::layers::OFFICIAL_UNOBSERVED_FLOOR;
use occ3d_render::{Frame, Gpu, Layer, LayerOptions, View, render_still};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{dims_of, slice};
use crate::errors::{compute, invalid};
use crate::labels::{flavour, grid};

/// The process's device, made on first use; the error of making it, once, if that failed.
fn gpu() -> Result<&'static Gpu, Error> {
    static GPU: OnceLock<Result<Gpu, String>> = OnceLock::new();
    GPU.get_or_init(|| Gpu::headless().map_err(|e| e.to_string()))
        .as_ref()
        .map_err(|e| Error::Invalid(e.clone()))
}

fn layer(name: &str) -> PyResult<Layer> {
    match name {
        "semantics" => Ok(Layer::Semantics),
        "lidar" | "mask_lidar" => Ok(Layer::LidarMask),
        "camera" | "mask_camera" => Ok(Layer::CameraMask),
        other => Err(invalid(format!(
            "layer {other:?}: expected 'semantics', 'lidar', 'camera' or 'panels'"
        ))),
    }
}

/// Renders a label: `layers` side by side (names as `layer` takes them), from `view`
/// (`persp`, with `yaw`, `pitch`, `distance` and `target`; `bev`; or `camera`, with `camera`
/// a dict as `camera_visibility` takes it and an optional RGB `image` under the voxels).
#[pyfunction]
#[pyo3(signature = (semantics, mask_lidar, mask_camera, flavour_name, layers, view, width, height, yaw=180.0, pitch=80.0, distance=100.0, target=[0.0, 0.0, 0.0], camera=None, image=None, opacity=0.6, hide=Vec::new(), z_range=None, ego=true, grid_range=None, voxel_size=None))]
#[allow(clippy::too_many_arguments)]
pub fn render<'py>(
    py: Python<'py>,
    semantics: PyReadonlyArrayDyn<'_, u8>,
    mask_lidar: PyReadonlyArrayDyn<'_, u8>,
    mask_camera: PyReadonlyArrayDyn<'_, u8>,
    flavour_name: &str,
    layers: Vec<String>,
    view: &str,
    width: u32,
    height: u32,
    yaw: f64,
    pitch: f64,
    distance: f64,
    target: [f64; 3],
    camera: Option<Bound<'py, PyDict>>,
    image: Option<PyReadonlyArrayDyn<'_, u8>>,
    opacity: f32,
    hide: Vec<String>,
    z_range: Option<(usize, usize)>,
    ego: bool,
    grid_range: Option<[f64; 6]>,
    voxel_size: Option<[f64; 3]>,
) -> PyResult<Bound<'py, PyAny>> {
    let dims = dims_of(&semantics, "semantics")?;
    let dense = |a: &PyReadonlyArrayDyn<'_, u8>, name: &str| -> PyResult<Dense3<u8>> {
        Ok(Dense3::from_vec(dims, slice(a, name, &dims)?.to_vec()).expect("shape checked"))
    };
    let label = OccLabel {
        semantics: dense(&semantics, "semantics")?,
        mask_lidar: dense(&mask_lidar, "mask_lidar")?,
        mask_camera: dense(&mask_camera, "mask_camera")?,
        ..OccLabel::empty(grid(dims, grid_range, voxel_size)?, flavour(flavour_name)?)
    };
    label.validate().map_err(invalid)?;
    let (width, height, view) = match view {
        "persp" => (
            width,
            height,
            View::Orbit {
                target: DVec3::from(target),
                yaw_deg: yaw,
                pitch_deg: pitch,
                distance,
                fov_y_deg: 50.0,
            },
        ),
        "bev" => (
            width,
            height,
            View::Bev {
                center: DVec3::from(target),
                height_m: (label.grid.max()[0] - label.grid.min[0]) * 1.02,
            },
        ),
        "camera" => {
            let d = camera.ok_or_else(|| invalid("view 'camera' needs camera="))?;
            let cam = crate::visibility::camera_of(&d, 0)?;
            (cam.width, cam.height, View::Camera(cam))
        }
        other => {
            return Err(invalid(format!(
                "view {other:?}: expected 'persp', 'bev' or 'camera'"
            )));
        }
    };
    if width == 0 || height == 0 || width > 8192 || height > 8192 {
        return Err(invalid(format!(
            "size {width}x{height}: each side must be 1 to 8192 pixels"
        )));
    }
    let overlay = match &image {
        Some(img) => {
            let rgb = slice(img, "image", &[height as usize, width as usize, 3])?;
            Some(
                rgb.chunks_exact(3)
                    .flat_map(|p| [p[0], p[1], p[2], 255])
                    .collect::<Vec<u8>>(),
            )
        }
        None => None,
    };
    let mut options = LayerOptions {
        unobserved_free_layers: Some(OFFICIAL_UNOBSERVED_FLOOR),
        z_range,
        ..Default::default()
    };
    for name in &hide {
        let id = label.taxonomy().id_of(name).ok_or_else(|| {
            invalid(format!(
                "hide {name:?}: no such class in {}",
                label.taxonomy().name
            ))
        })?;
        options.hidden_classes.push(id);
    }
    let layers = layers
        .iter()
        .map(|l| layer(l))
        .collect::<PyResult<Vec<_>>>()?;
    let is_camera = matches!(view, View::Camera(_));
    let picture = compute(py, || {
        let frame = Frame {
            view: &view,
            width,
            height,
            background: [255; 4],
            ego: ego && !is_camera,
            overlay: overlay.as_deref().map(|o| (o, opacity)),
            ids: false,
        };
        render_still(gpu()?, &label, &options, &layers, &frame)
    })?;
    let rgb: Vec<u8> = picture
        .rgba
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    Ok(PyArray1::from_vec(py, rgb)
        .reshape([picture.height as usize, picture.width as usize, 3])?
        .into_any())
}
