//! `occ3d._occ3d`, the native half of the `occ3d` Python package: thin bindings over the
//! studio's libraries, numpy in and out, the GIL released while they compute. The Python half
//! (`python/occ3d/`) converts array-likes, validates arguments and gives the field's own
//! interfaces (the challenge's `Metric_mIoU`, SparseOcc's `main_rayiou`).

mod arrays;
mod errors;
mod labels;
mod metrics;
mod pipeline;
mod render;
mod visibility;

use pyo3::prelude::*;

#[pymodule]
fn _occ3d(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(labels::load_file, m)?)?;
    m.add_function(wrap_pyfunction!(labels::save_file, m)?)?;
    m.add_class::<metrics::PyConfusion>()?;
    m.add_class::<metrics::PyRayIou>()?;
    m.add_function(wrap_pyfunction!(visibility::lidar_visibility, m)?)?;
    m.add_function(wrap_pyfunction!(visibility::camera_visibility, m)?)?;
    m.add_function(wrap_pyfunction!(visibility::keyframe_cameras, m)?)?;
    m.add_function(wrap_pyfunction!(render::render, m)?)?;
    m.add_function(wrap_pyfunction!(pipeline::generate, m)?)?;
    m.add_function(wrap_pyfunction!(pipeline::check, m)?)?;
    m.add_function(wrap_pyfunction!(errors::_panic_for_tests, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
