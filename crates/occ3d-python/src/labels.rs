//! Label files: `load` any file the command line reads (Occ3D-nuScenes `labels.npz`, the older
//! three-file form, Occ3D-Waymo npz) into arrays and grid facts; `save` writes one atomically.

use std::path::PathBuf;

use numpy::{IntoPyArray, PyArrayMethods, PyReadonlyArrayDyn};
use occ3d_core::io::{load_label, save_label};
use occ3d_core::{Dense3, Flavour, GridSpec, OccLabel};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{dims_of, slice, to_numpy};
use crate::errors::{compute, invalid};

/// The flavour named `name` (`nuscenes` or `waymo`).
pub fn flavour(name: &str) -> PyResult<Flavour> {
    match name {
        "nuscenes" => Ok(Flavour::Nuscenes),
        "waymo" => Ok(Flavour::Waymo),
        other => Err(invalid(format!(
            "flavour must be 'nuscenes' or 'waymo', not {other:?}"
        ))),
    }
}

fn flavour_name(f: Flavour) -> &'static str {
    match f {
        Flavour::Nuscenes => "nuscenes",
        Flavour::Waymo => "waymo",
    }
}

/// The grid of arrays shaped `dims`: `range` and `voxel_size` when given, else the release grid
/// of that shape.
pub fn grid(
    dims: [usize; 3],
    range: Option<[f64; 6]>,
    voxel_size: Option<[f64; 3]>,
) -> PyResult<GridSpec> {
    let grid = match (range, voxel_size) {
        (Some(r), Some(v)) => GridSpec::from_range(r, v).map_err(invalid)?,
        (None, None) => GridSpec::release_for(dims).ok_or_else(|| {
            invalid(format!(
                "arrays of shape {dims:?} match no release grid (200x200x16 or 1600x1600x64): \
                 give grid_range and voxel_size"
            ))
        })?,
        _ => return Err(invalid("give both grid_range and voxel_size, or neither")),
    };
    if grid.dims != dims {
        return Err(invalid(format!(
            "the grid is {:?} voxels but the arrays are {dims:?}",
            grid.dims
        )));
    }
    Ok(grid)
}

/// Reads a label file into a dict of its arrays and grid.
#[pyfunction]
pub fn load_file<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let label = compute(py, || load_label(&path))?;
    let out = PyDict::new(py);
    out.set_item("flavour", flavour_name(label.flavour))?;
    out.set_item("grid_range", label.grid.range())?;
    out.set_item("voxel_size", label.grid.voxel_size)?;
    let names: Vec<&str> = label.taxonomy().classes.iter().map(|c| c.name).collect();
    out.set_item("class_names", names)?;
    out.set_item("ego2global", label.ego2global)?;
    out.set_item("semantics", to_numpy(py, label.semantics)?)?;
    out.set_item("mask_lidar", to_numpy(py, label.mask_lidar)?)?;
    out.set_item("mask_camera", to_numpy(py, label.mask_camera)?)?;
    match label.infov {
        Some(infov) => out.set_item("infov", to_numpy(py, infov)?)?,
        None => out.set_item("infov", py.None())?,
    }
    match label.go_instances {
        Some(go) => out.set_item("go_instances", to_numpy(py, go)?)?,
        None => out.set_item("go_instances", py.None())?,
    }
    match label.flow {
        Some(flow) => {
            let [x, y, z] = label.grid.dims;
            let values: Vec<f32> = flow.into_iter().flatten().collect();
            out.set_item("flow", values.into_pyarray(py).reshape([x, y, z, 2])?)?
        }
        None => out.set_item("flow", py.None())?,
    }
    Ok(out)
}

/// Writes a label atomically (temporary file, fsync, rename), with the keys of its flavour.
#[pyfunction]
#[pyo3(signature = (path, semantics, mask_lidar, mask_camera, flavour_name, grid_range=None, voxel_size=None, go_instances=None, infov=None, ego2global=None, flow=None))]
#[allow(clippy::too_many_arguments)]
pub fn save_file(
    py: Python<'_>,
    path: PathBuf,
    semantics: PyReadonlyArrayDyn<'_, u8>,
    mask_lidar: PyReadonlyArrayDyn<'_, u8>,
    mask_camera: PyReadonlyArrayDyn<'_, u8>,
    flavour_name: &str,
    grid_range: Option<[f64; 6]>,
    voxel_size: Option<[f64; 3]>,
    go_instances: Option<PyReadonlyArrayDyn<'_, u16>>,
    infov: Option<PyReadonlyArrayDyn<'_, u8>>,
    ego2global: Option<[[f64; 4]; 4]>,
    flow: Option<PyReadonlyArrayDyn<'_, f32>>,
) -> PyResult<()> {
    let dims = dims_of(&semantics, "semantics")?;
    let grid = grid(dims, grid_range, voxel_size)?;
    let dense = |a: &PyReadonlyArrayDyn<'_, u8>, name: &str| -> PyResult<Dense3<u8>> {
        Ok(Dense3::from_vec(dims, slice(a, name, &dims)?.to_vec()).expect("shape checked"))
    };
    let flavour = flavour(flavour_name)?;
    let label = OccLabel {
        grid,
        flavour,
        taxonomy: flavour.taxonomy(),
        semantics: dense(&semantics, "semantics")?,
        mask_lidar: dense(&mask_lidar, "mask_lidar")?,
        mask_camera: dense(&mask_camera, "mask_camera")?,
        infov: infov.as_ref().map(|a| dense(a, "infov")).transpose()?,
        ego2global,
        go_instances: go_instances
            .as_ref()
            .map(|a| {
                let v = slice(a, "go_instances", &dims)?.to_vec();
                Ok::<_, PyErr>(Dense3::from_vec(dims, v).expect("shape checked"))
            })
            .transpose()?,
        flow: flow
            .as_ref()
            .map(|a| {
                let v = slice(a, "flow", &[dims[0], dims[1], dims[2], 2])?;
                Ok::<_, PyErr>(v.chunks_exact(2).map(|p| [p[0], p[1]]).collect())
            })
            .transpose()?,
    };
    compute(py, || save_label(&path, &label))
}
