//! Stages 5 and 6, voxelisation with its LiDAR visibility: the labelled points go onto the
//! target grid through the core library's aggregated LiDAR visibility (Algorithm 2). A voxel holding points takes
//! their majority class; a voxel only crossed by rays is free; the rest stay unobserved.
//! Real rays are cast from each point's sensor origin: static points and the keyframe sweep's
//! own dynamic points. Points moved with their box, and mesh and ground samples, have no real
//! line of sight and only occupy their voxel (a zero-length ray). Measured points outrank
//! reconstructed samples: a voxel holding points takes their majority, and samples only label
//! voxels no point fell in (dense samples would otherwise outvote the measured classes of small
//! objects standing on the ground). Stage 5a ([`spilled_voxels`]) leaves free the voxels only a
//! neighbouring surface's noisy returns reach, before the samples fill: they fill none of them.

use glam::Vec3;

use super::aggregate::{Cloud, Source};
use super::spill::spilled_voxels;
use crate::error::Result;
use crate::grid::GridSpec;
use crate::taxonomy::Taxonomy;
use crate::visibility::{
    LidarRays, LidarVisibility, LidarVisibilityOptions, VoxelState, lidar_visibility,
};

/// The options both LiDAR passes are cast with: as the paper, points outside the grid cast no
/// ray.
pub const OPTIONS: LidarVisibilityOptions = LidarVisibilityOptions {
    rays_of_points_outside_grid: false,
};

/// Where each point's ray starts: its sensor for static points and the keyframe sweep's own
/// dynamic points, the point itself (a zero-length ray) for points moved with their box.
pub fn ray_origins(cloud: &Cloud) -> Vec<Vec3> {
    (0..cloud.len())
        .map(|i| match cloud.sources[i] {
            Source::Static | Source::StaticCurrent | Source::DynamicCurrent => cloud.origins[i],
            Source::DynamicMoved => cloud.points[i],
        })
        .collect()
}

/// Voxelises `cloud` plus the labelled `samples` onto `grid`; with a `spill_tolerance` above 0,
/// the spills of the points' surfaces ([`spilled_voxels`]) are left free, samples included.
pub fn voxelize(
    grid: &GridSpec,
    taxonomy: &Taxonomy,
    cloud: &Cloud,
    samples: (&[Vec3], &[u8]),
    spill_tolerance: f64,
) -> Result<LidarVisibility> {
    let origins = ray_origins(cloud);
    let rays = |points, origins, labels| LidarRays {
        points,
        origins,
        labels,
    };
    let options = OPTIONS;
    let mut measured = lidar_visibility(
        grid,
        taxonomy,
        rays(&cloud.points, &origins, &cloud.labels),
        options,
    )?;
    let spilled = match spill_tolerance > 0.0 {
        true => spilled_voxels(
            grid,
            &cloud.points,
            measured.label.as_slice(),
            spill_tolerance,
        ),
        false => Vec::new(),
    };
    for &v in &spilled {
        measured.state.as_mut_slice()[v] = VoxelState::Free as u8;
        measured.label.as_mut_slice()[v] = taxonomy.free_id();
    }
    if samples.0.is_empty() {
        return Ok(measured);
    }
    let filled = lidar_visibility(
        grid,
        taxonomy,
        rays(samples.0, samples.0, samples.1),
        options,
    )?;
    let occupied = VoxelState::Occupied as u8;
    let mut spilled = spilled.into_iter().peekable();
    let state = measured.state.as_mut_slice().iter_mut();
    for (v, ((s, l), (fs, fl))) in state
        .zip(measured.label.as_mut_slice())
        .zip(filled.state.as_slice().iter().zip(filled.label.as_slice()))
        .enumerate()
    {
        if spilled.next_if_eq(&v).is_some() {
            continue;
        }
        if *fs == occupied && *s != occupied {
            *s = occupied;
            *l = *fl;
        }
    }
    Ok(measured)
}
