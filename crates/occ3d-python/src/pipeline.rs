//! The label generation pipeline and its quality check from Python: `generate` is the command
//! line's run (same files, same events) on a pool of the asked threads, telling each event as a
//! JSON string to a Python callable; `check` returns the report of `check` as JSON. Results
//! cross as JSON text, which the Python layer turns into dicts.

use std::path::PathBuf;
use std::sync::Mutex;

use occ3d_core::Error;
use occ3d_core::batch::generate::{GenerateRequest, generate as run_generate};
use occ3d_core::batch::shard::Shard;
use occ3d_core::pipeline::Timings;
use occ3d_core::quality::check::check_roots;
use occ3d_core::visibility::CpuCameraCaster;
use pyo3::prelude::*;

use crate::errors::compute;

/// Generates labels of `root` into `out` and returns the run's summary as JSON. `config` is
/// the configuration text and its name (`.toml` for TOML, JSON otherwise).
#[pyfunction]
#[pyo3(signature = (root, out, config=None, scenes=Vec::new(), threads=None, shard=None, force=false, version=None, on_event=None))]
#[allow(clippy::too_many_arguments)]
pub fn generate(
    py: Python<'_>,
    root: PathBuf,
    out: PathBuf,
    config: Option<(PathBuf, String)>,
    scenes: Vec<String>,
    threads: Option<usize>,
    shard: Option<String>,
    force: bool,
    version: Option<String>,
    on_event: Option<Py<PyAny>>,
) -> PyResult<String> {
    let shard = match shard {
        Some(text) => (
            Shard::parse(&text).map_err(crate::errors::py_err)?,
            "shard=",
        ),
        None => (Shard::WHOLE, "no shard given"),
    };
    let failed_callback: Mutex<Option<PyErr>> = Mutex::new(None);
    let summary = compute(py, || {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads.unwrap_or(0))
            .build()
            .map_err(|e| Error::Invalid(format!("threads: {e}")))?;
        let timings = Timings::default();
        let request = GenerateRequest {
            root: &root,
            out: &out,
            version,
            config,
            scenes,
            shard,
            force,
            flow: false,
            cameras_cast_by: &CpuCameraCaster,
            timings: &timings,
        };
        pool.install(|| {
            run_generate(&request, &|event| {
                let Some(callback) = &on_event else { return };
                let text = serde_json::to_string(event).expect("serialisable");
                Python::attach(|py| {
                    if let Err(e) = callback.call1(py, (text,)) {
                        let mut first = failed_callback.lock().expect("not poisoned");
                        first.get_or_insert(e);
                    }
                });
            })
        })
    })?;
    if let Some(e) = failed_callback.into_inner().expect("not poisoned") {
        return Err(e);
    }
    Ok(serde_json::to_string(&summary).expect("serialisable"))
}

/// The report of `check` over generated `roots`, as JSON.
#[pyfunction]
#[pyo3(signature = (roots, scene_root=None))]
pub fn check(py: Python<'_>, roots: Vec<PathBuf>, scene_root: Option<PathBuf>) -> PyResult<String> {
    compute(py, || {
        let (report, _) = check_roots(&roots, scene_root.as_deref())?;
        Ok(serde_json::to_string(&report).expect("serialisable"))
    })
}
