//! numpy arrays across the boundary: the Python layer hands over C-contiguous arrays of the
//! right dtype (it converts any array-like first); these read them as slices, check their shape,
//! and make label arrays from the library's grids without copying.

use numpy::ndarray::Dim;
use numpy::{IntoPyArray, PyArray, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use occ3d_core::Dense3;
use pyo3::prelude::*;

use crate::errors::invalid;

/// `array`'s elements, after checking that it is contiguous and of `shape`.
pub fn slice<'a, T: numpy::Element>(
    array: &'a PyReadonlyArrayDyn<'_, T>,
    name: &str,
    shape: &[usize],
) -> PyResult<&'a [T]> {
    if array.shape() != shape {
        return Err(invalid(format!(
            "{name} has shape {:?}, expected {shape:?}",
            array.shape()
        )));
    }
    array
        .as_slice()
        .map_err(|_| invalid(format!("{name} is not contiguous")))
}

/// The grid shape of a 3-dimensional array.
pub fn dims_of<T: numpy::Element>(
    array: &PyReadonlyArrayDyn<'_, T>,
    name: &str,
) -> PyResult<[usize; 3]> {
    array.shape().try_into().map_err(|_| {
        invalid(format!(
            "{name} must be 3-dimensional (X, Y, Z), not {:?}",
            array.shape()
        ))
    })
}

/// A grid array as an `(X, Y, Z)` numpy array, without copying.
pub fn to_numpy<'py, T: numpy::Element + Copy>(
    py: Python<'py>,
    grid: Dense3<T>,
) -> PyResult<Bound<'py, PyArray<T, Dim<[usize; 3]>>>> {
    let dims = grid.dims();
    grid.into_vec().into_pyarray(py).reshape(dims)
}

/// `N x 3` rows as points.
pub fn points(array: &PyReadonlyArrayDyn<'_, f32>, name: &str) -> PyResult<Vec<glam::Vec3>> {
    let shape = array.shape();
    if shape.len() != 2 || shape[1] != 3 {
        return Err(invalid(format!("{name} must be N x 3, not {shape:?}")));
    }
    let flat = slice(array, name, &[shape[0], 3])?;
    Ok(flat
        .chunks_exact(3)
        .map(|p| glam::Vec3::new(p[0], p[1], p[2]))
        .collect())
}
