//! OpenOccupancy (nuScenes-Occupancy): `scene_<scene token>/occupancy/<LIDAR_TOP sample_data
//! token>.npy`, an integer (N, 4) array of rows `[z, y, x, class]` (or (N, 7) rows
//! `[z, y, x, vx, vy, vz, class]` with velocity), one per occupied voxel, on 512 x 512 x 40
//! voxels of 0.2 m over `[-51.2, -51.2, -5, 51.2, 51.2, 3]` m in the LiDAR frame. Classes are
//! SurroundOcc's (0 noise, 1-16 Occ3D's). Where rows name one voxel more than once, the class
//! most rows give wins (ties to the lower id), as the loader's `nb_process_label` votes.

use std::collections::BTreeMap;
use std::path::Path;

use super::{Format, FormatLabel, sparse_rows};
use crate::error::Result;
use crate::grid::GridSpec;
use crate::taxonomy::Taxonomy;

/// The grid of OpenOccupancy's files (LiDAR frame).
pub const GRID: GridSpec = GridSpec {
    min: [-51.2, -51.2, -5.0],
    voxel_size: [0.2, 0.2, 0.2],
    dims: [512, 512, 40],
};

/// OpenOccupancy's classes: SurroundOcc's (`noise`, Occ3D's 1-16, `free` for absent rows).
pub const TAXONOMY: Taxonomy = Taxonomy {
    name: "OpenOccupancy",
    ..super::surroundocc::TAXONOMY
};

/// Reads an OpenOccupancy label, with its velocity columns (vx, vy) as flow where it has them.
pub fn read(path: &Path) -> Result<FormatLabel> {
    let what = "OpenOccupancy's (N, 4) rows [z, y, x, class] or (N, 7) rows with velocity";
    let rows = sparse_rows::read(path, &[4, 7], what)?;
    let mut label = FormatLabel::empty(Format::OpenOccupancy);
    let free = TAXONOMY.free_id();
    let mut votes: BTreeMap<usize, [u32; 17]> = BTreeMap::new();
    let mut flow = (rows.columns == 7).then(|| vec![[0.0f32; 2]; GRID.len()]);
    for r in 0..rows.len() {
        let class = rows.class(r, rows.columns - 1, free)?;
        let [z, y, x] = [rows.int(r, 0)?, rows.int(r, 1)?, rows.int(r, 2)?];
        let f = GRID.flat(rows.voxel(r, [x, y, z], &GRID)?);
        votes.entry(f).or_default()[class as usize] += 1;
        if let Some(flow) = &mut flow {
            let v = [rows.float(r, 3), rows.float(r, 4)];
            if !v.iter().all(|v| v.is_finite()) {
                return Err(rows.error(format!("row {r} has a velocity that is not finite")));
            }
            flow[f] = v.map(|v| v as f32);
        }
    }
    let semantics = label.semantics.as_mut_slice();
    for (f, counts) in votes {
        let most = (0..17).max_by_key(|&c| (counts[c], std::cmp::Reverse(c)));
        semantics[f] = most.expect("17 classes") as u8;
    }
    label.flow = flow;
    Ok(label)
}

/// Writes `label` as OpenOccupancy's int64 (N, 4) rows `[z, y, x, class]`, one per voxel that
/// is not free, in C order of the voxels. Flow is not written: the loader states neither the
/// frame nor the units of the velocity variant.
pub fn write(path: &Path, label: &FormatLabel) -> Result<()> {
    let values: Vec<i64> = sparse_rows::occupied(label)
        .flat_map(|([x, y, z], s)| [z as i64, y as i64, x as i64, s as i64])
        .collect();
    sparse_rows::write(path, &values, 4)
}
