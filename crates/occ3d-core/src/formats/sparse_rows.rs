//! The row files of the sparse formats (SurroundOcc, OpenOccupancy, OpenOcc v1): one `.npy`
//! array of rows, one per occupied voxel (in C or Fortran order), read with every value checked
//! and written in numpy's own layout.

use std::path::{Path, PathBuf};

use super::FormatLabel;
use crate::error::{Error, Result};
use crate::grid::GridSpec;
use crate::io::npy::{DType, NpyArray, element_f64, element_i64, shape_str};
use crate::io::npz::write_atomic;

/// A 2-D numeric array of rows, as read from `path`.
pub struct Rows {
    path: PathBuf,
    array: NpyArray,
    /// Values per row.
    pub columns: usize,
}

/// Reads the rows at `path`: a numeric (N, C) array with C one of `columns` (`what` names the
/// layout in the error otherwise).
pub fn read(path: &Path, columns: &[usize], what: &str) -> Result<Rows> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let array = NpyArray::parse_rows(bytes).map_err(|m| Error::bad_file(path, m))?;
    match array.shape[..] {
        [_, c] if columns.contains(&c) && array.dtype != DType::Bool => Ok(Rows {
            path: path.to_path_buf(),
            columns: c,
            array,
        }),
        _ => Err(Error::bad_file(
            path,
            format!(
                "{} array of shape {}, expected {what}",
                array.dtype.numpy_name(),
                shape_str(&array.shape)
            ),
        )),
    }
}

impl Rows {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.array.shape[0]
    }

    /// Whether the values are integers (float rows hold metric values or velocities).
    pub fn is_integer(&self) -> bool {
        self.array.dtype.is_integer()
    }

    fn bytes(&self, r: usize, k: usize) -> &[u8] {
        let size = self.array.dtype.size();
        let at = (r * self.columns + k) * size;
        &self.array.data()[at..at + size]
    }

    /// Value `k` of row `r` as a float.
    pub fn float(&self, r: usize, k: usize) -> f64 {
        element_f64(self.array.dtype, self.bytes(r, k))
    }

    /// Value `k` of row `r` as a whole number; a float that is not whole is refused.
    pub fn int(&self, r: usize, k: usize) -> Result<i64> {
        if self.is_integer() {
            return Ok(element_i64(self.array.dtype, self.bytes(r, k)));
        }
        let v = self.float(r, k);
        if v.fract() != 0.0 || !v.is_finite() {
            return Err(self.error(format!(
                "row {r} holds {v} in column {k}, not a whole number"
            )));
        }
        Ok(v as i64)
    }

    /// Value `k` of row `r` as a class id below `free`.
    pub fn class(&self, r: usize, k: usize, free: u8) -> Result<u8> {
        let class = self.int(r, k)?;
        if !(0..i64::from(free)).contains(&class) {
            return Err(self.error(format!(
                "row {r} has class {class}; classes are 0..{}",
                free - 1
            )));
        }
        Ok(class as u8)
    }

    /// Voxel index `ijk` of row `r`, checked against `grid`.
    pub fn voxel(&self, r: usize, ijk: [i64; 3], grid: &GridSpec) -> Result<[usize; 3]> {
        if !grid.contains(ijk) {
            return Err(self.error(format!(
                "row {r}: voxel {ijk:?} is outside the {:?} grid",
                grid.dims
            )));
        }
        Ok(ijk.map(|i| i as usize))
    }

    /// An error naming the file.
    pub fn error(&self, message: String) -> Error {
        Error::bad_file(&self.path, message)
    }
}

/// The voxels of `label` that are not free, `([x, y, z], class)` in C order: the rows a sparse
/// format writes.
pub fn occupied(label: &FormatLabel) -> impl Iterator<Item = ([usize; 3], u8)> + '_ {
    let free = label.taxonomy().free_id();
    let semantics = label.semantics.as_slice();
    (0..semantics.len())
        .filter(move |&f| semantics[f] != free)
        .map(|f| (label.grid.unflat(f), semantics[f]))
}

/// Writes `values` as an int64 array of rows of `columns`, atomically.
pub fn write(path: &Path, values: &[i64], columns: usize) -> Result<()> {
    let bytes = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    let array = NpyArray::new(DType::I64, vec![values.len() / columns, columns], bytes)
        .expect("whole rows");
    write_atomic(path, &array.to_npy_bytes())
}
