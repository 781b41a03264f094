//! SurroundOcc's labels: `<LIDAR_TOP file>.pcd.bin.npy`, an integer (N, 4) array of rows
//! `[x_idx, y_idx, z_idx, class]`, one per occupied voxel (empty voxels are absent), on
//! 200 x 200 x 16 voxels of 0.5 m over `[-50, -50, -5, 50, 50, 3]` m in the LiDAR frame.
//! Classes 1-16 are Occ3D's; 0 is noise, which SurroundOcc's loader ignores. Its prediction
//! dumps (`pred.npy`) are float (N, 4) rows of metric voxel centres and class, read the same way.
//! Where two rows name one voxel the later wins, as numpy's assignment does when densifying.

use std::path::Path;

use super::{Format, FormatLabel};
use crate::error::{Error, Result};
use crate::grid::{Dense3, GridSpec};
use crate::io::npy::{DType, NpyArray, element_f64, element_i64, shape_str};
use crate::io::npz::write_atomic;
use crate::taxonomy::{OCC3D_NUSCENES, Taxonomy};

/// The grid of SurroundOcc's files (LiDAR frame).
pub const GRID: GridSpec = GridSpec {
    min: [-50.0, -50.0, -5.0],
    voxel_size: [0.5, 0.5, 0.5],
    dims: [200, 200, 16],
};

/// SurroundOcc's classes: Occ3D-nuScenes' with `noise` for 0 (ids 0-16 as in the files) and
/// `free` (17) for the absent rows.
pub const TAXONOMY: Taxonomy = Taxonomy {
    name: "SurroundOcc",
    general_object: FREE,
    classes: &SURROUNDOCC_CLASSES,
};

const FREE: u8 = 17;

static SURROUNDOCC_CLASSES: [crate::taxonomy::ClassInfo; 18] = {
    let mut classes = [OCC3D_NUSCENES.classes[0]; 18];
    let mut i = 0;
    while i < 18 {
        classes[i] = OCC3D_NUSCENES.classes[i];
        i += 1;
    }
    classes[0].name = "noise";
    classes
};

/// Reads a SurroundOcc label or prediction dump.
pub fn read(path: &Path) -> Result<FormatLabel> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let rows = NpyArray::parse(bytes).map_err(|m| Error::bad_file(path, m))?;
    if rows.shape.len() != 2 || rows.shape[1] != 4 || rows.dtype == DType::Bool {
        return Err(Error::bad_file(
            path,
            format!(
                "{} array of shape {}, expected SurroundOcc's (N, 4) rows [x, y, z, class]",
                rows.dtype.numpy_name(),
                shape_str(&rows.shape)
            ),
        ));
    }
    let mut label = FormatLabel::empty(Format::SurroundOcc);
    let metric = !rows.dtype.is_integer();
    let size = rows.dtype.size();
    let semantics = label.semantics.as_mut_slice();
    for (r, row) in rows.data().chunks_exact(4 * size).enumerate() {
        let value = |k: usize| &row[k * size..(k + 1) * size];
        let class = element_f64(rows.dtype, value(3));
        if !(0.0..FREE as f64).contains(&class) || class.fract() != 0.0 {
            return Err(Error::bad_file(
                path,
                format!("row {r} has class {class}; SurroundOcc classes are 0..16"),
            ));
        }
        let ijk = if metric {
            let p = [0, 1, 2].map(|k| element_f64(rows.dtype, value(k)));
            GRID.voxel_of(glam::DVec3::from_array(p)).ok_or_else(|| {
                Error::bad_file(
                    path,
                    format!("row {r}: point {p:?} is outside the grid {GRID}"),
                )
            })?
        } else {
            let idx = [0, 1, 2].map(|k| element_i64(rows.dtype, value(k)));
            if !GRID.contains(idx) {
                return Err(Error::bad_file(
                    path,
                    format!("row {r}: voxel {idx:?} is outside the {:?} grid", GRID.dims),
                ));
            }
            idx.map(|i| i as usize)
        };
        semantics[GRID.flat(ijk)] = class as u8;
    }
    Ok(label)
}

/// Writes `label` as SurroundOcc's int64 (N, 4) rows, one per voxel that is not free, in C
/// order of the voxels.
pub fn write(path: &Path, label: &FormatLabel) -> Result<()> {
    if label.grid != GRID {
        return Err(Error::Invalid(format!(
            "{}: SurroundOcc files are on {GRID}, this label is on {}",
            path.display(),
            label.grid
        )));
    }
    let rows = occupied_rows(&label.semantics);
    let n = rows.len() / 4;
    let bytes = rows.iter().flat_map(|v| v.to_le_bytes()).collect();
    let array = NpyArray::new(DType::I64, vec![n, 4], bytes).expect("n rows of 4");
    write_atomic(path, &array.to_npy_bytes())
}

/// `[x, y, z, class]` of every voxel that is not free, flattened.
fn occupied_rows(semantics: &Dense3<u8>) -> Vec<i64> {
    let mut rows = Vec::new();
    for (f, &s) in semantics.as_slice().iter().enumerate() {
        if s != FREE {
            let [x, y, z] = GRID.unflat(f);
            rows.extend([x as i64, y as i64, z as i64, s as i64]);
        }
    }
    rows
}
