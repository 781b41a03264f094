//! SurroundOcc's labels: `<LIDAR_TOP file>.pcd.bin.npy`, an integer (N, 4) array of rows
//! `[x_idx, y_idx, z_idx, class]`, one per occupied voxel (empty voxels are absent), on
//! 200 x 200 x 16 voxels of 0.5 m over `[-50, -50, -5, 50, 50, 3]` m in the LiDAR frame.
//! Classes 1-16 are Occ3D's; 0 is noise, which SurroundOcc's loader ignores. Its prediction
//! dumps (`pred.npy`) are float (N, 4) rows of metric voxel centres and class, read the same way.
//! Where two rows name one voxel the later wins, as numpy's assignment does when densifying.

use std::path::Path;

use super::{Format, FormatLabel, sparse_rows};
use crate::error::Result;
use crate::grid::GridSpec;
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
    let what = "SurroundOcc's (N, 4) rows [x, y, z, class]";
    let rows = sparse_rows::read(path, &[4], what)?;
    let mut label = FormatLabel::empty(Format::SurroundOcc);
    let semantics = label.semantics.as_mut_slice();
    for r in 0..rows.len() {
        let class = rows.class(r, 3, FREE)?;
        let ijk = if rows.is_integer() {
            rows.voxel(
                r,
                [rows.int(r, 0)?, rows.int(r, 1)?, rows.int(r, 2)?],
                &GRID,
            )?
        } else {
            let p = [0, 1, 2].map(|k| rows.float(r, k));
            GRID.voxel_of(glam::DVec3::from_array(p)).ok_or_else(|| {
                rows.error(format!("row {r}: point {p:?} is outside the grid {GRID}"))
            })?
        };
        semantics[GRID.flat(ijk)] = class;
    }
    Ok(label)
}

/// Writes `label` as SurroundOcc's int64 (N, 4) rows, one per voxel that is not free, in C
/// order of the voxels.
pub fn write(path: &Path, label: &FormatLabel) -> Result<()> {
    let values: Vec<i64> = sparse_rows::occupied(label)
        .flat_map(|([x, y, z], s)| [x as i64, y as i64, z as i64, s as i64])
        .collect();
    sparse_rows::write(path, &values, 4)
}
