//! How the library's errors and panics reach Python: a missing file is `FileNotFoundError`,
//! another failed read or write `OSError`, bad content or arguments `ValueError`, each with the
//! command line's one-line message; a panic (a bug) is `RuntimeError`, never an abort. Every
//! computation runs through [`compute`], with the GIL released.

use std::panic::{AssertUnwindSafe, catch_unwind};

use occ3d_core::Error;
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

/// The Python exception of a library error.
pub fn py_err(e: Error) -> PyErr {
    let message = e.to_string();
    match &e {
        Error::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
            PyFileNotFoundError::new_err(message)
        }
        Error::Io { .. } => PyOSError::new_err(message),
        Error::BadFile { .. } | Error::Invalid(_) => PyValueError::new_err(message),
    }
}

/// A `ValueError` with `message`.
pub fn invalid(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(message.into())
}

/// Runs `f` with the GIL released, so that other Python threads run meanwhile. Its error becomes
/// the matching Python exception; a panic becomes `RuntimeError`.
pub fn compute<T: Send>(
    py: Python<'_>,
    f: impl FnOnce() -> Result<T, Error> + Send,
) -> PyResult<T> {
    py.detach(|| catch_unwind(AssertUnwindSafe(f)))
        .map_err(|panic| {
            let what = panic
                .downcast_ref::<String>()
                .map(String::as_str)
                .or_else(|| panic.downcast_ref::<&str>().copied())
                .unwrap_or("no message");
            PyRuntimeError::new_err(format!(
                "occ3d internal error (a bug; please report it): {what}"
            ))
        })?
        .map_err(py_err)
}

/// Panics inside [`compute`], so that the tests can prove a panic raises `RuntimeError` and
/// leaves the interpreter running.
#[pyfunction]
pub fn _panic_for_tests(py: Python<'_>) -> PyResult<()> {
    compute(py, || -> Result<(), Error> { panic!("a deliberate panic") })
}
