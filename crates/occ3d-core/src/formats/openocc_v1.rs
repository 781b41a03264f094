//! OpenOcc v1 (OccNet): `occ_gt_release_v1_0/<split>/scene-XXXX/NNN_occ.npy`, an integer (n, 2)
//! array of rows `[flat index, class]` with `flat = x + 200 y + 200 * 200 z` (x fastest), on
//! 200 x 200 x 16 voxels of 0.5 m over `[-50, -50, -5, 50, 50, 3]` m in the LiDAR frame.
//! Classes 0-15 are OpenOcc v2's; free (16) is what densifying fills in. The release's flow
//! and invalid files, named per token by its `occ_gt_*.json`, are not read here.

use std::path::Path;

use super::{Format, FormatLabel, sparse_rows};
use crate::error::Result;
use crate::grid::GridSpec;
use crate::taxonomy::Taxonomy;

/// The grid of OpenOcc v1's files (LiDAR frame).
pub const GRID: GridSpec = GridSpec {
    min: [-50.0, -50.0, -5.0],
    voxel_size: [0.5, 0.5, 0.5],
    dims: [200, 200, 16],
};

/// OpenOcc v1's classes: OpenOcc v2's.
pub const TAXONOMY: Taxonomy = Taxonomy {
    name: "OpenOcc v1",
    ..super::openocc_v2::TAXONOMY
};

/// The release's flat index of voxel `[x, y, z]`.
fn release_flat([x, y, z]: [usize; 3]) -> usize {
    x + GRID.dims[0] * (y + GRID.dims[1] * z)
}

/// Reads an OpenOcc v1 `_occ.npy`.
pub fn read(path: &Path) -> Result<FormatLabel> {
    let rows = sparse_rows::read(path, &[2], "OpenOcc v1's (n, 2) rows [flat index, class]")?;
    let mut label = FormatLabel::empty(Format::OpenOccV1);
    let free = TAXONOMY.free_id();
    let [nx, ny, nz] = GRID.dims.map(|n| n as i64);
    let semantics = label.semantics.as_mut_slice();
    for r in 0..rows.len() {
        let index = rows.int(r, 0)?;
        let class = rows.class(r, 1, free)?;
        if !(0..nx * ny * nz).contains(&index) {
            return Err(rows.error(format!(
                "row {r}: flat index {index} is outside the {:?} grid",
                GRID.dims
            )));
        }
        let ijk = [index % nx, (index / nx) % ny, index / (nx * ny)];
        semantics[GRID.flat(ijk.map(|i| i as usize))] = class;
    }
    Ok(label)
}

/// Writes `label` as OpenOcc v1's int64 (n, 2) rows, one per voxel that is not free, in the
/// release's flat order.
pub fn write(path: &Path, label: &FormatLabel) -> Result<()> {
    let mut rows: Vec<(usize, u8)> = sparse_rows::occupied(label)
        .map(|(ijk, s)| (release_flat(ijk), s))
        .collect();
    rows.sort_unstable();
    let values: Vec<i64> = rows
        .iter()
        .flat_map(|&(f, s)| [f as i64, s as i64])
        .collect();
    sparse_rows::write(path, &values, 2)
}
