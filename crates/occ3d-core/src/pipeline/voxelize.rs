//! Stages 5 and 6, voxelisation with its LiDAR visibility: the labelled points go onto the
//! target grid through the core library's aggregated LiDAR visibility (Algorithm 2). A voxel holding points takes
//! their majority class; a voxel only crossed by rays is free; the rest stay unobserved.
//! Real rays are cast from each point's sensor origin: static points and the keyframe sweep's
//! own dynamic points. Points moved with their box, and mesh and ground samples, have no real
//! line of sight and only occupy their voxel (a zero-length ray). Measured points outrank
//! reconstructed samples: a voxel holding points takes their majority, and samples only label
//! voxels no point fell in (dense samples would otherwise outvote the measured classes of small
//! objects standing on the ground). With `voxelize.measured_labels_first`, measured labels
//! likewise outrank the others: a voxel holding returns labelled by lidarseg takes their
//! majority, not that of its KNN-labelled returns too (beside a curb, the KNN neighbours of a
//! road return are often the dense returns of the curb's face). Stage 5a ([`spilled_voxels`])
//! leaves free the voxels only a neighbouring surface's noisy returns reach, before the samples
//! fill: they fill none of them.

use glam::Vec3;

use super::aggregate::{Cloud, Source};
use super::config::VoxelizeConfig;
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

/// The voxels `points` fall in, each with the majority of their `labels`: zero-length rays,
/// which occupy and free nothing else.
fn occupied_by(
    grid: &GridSpec,
    taxonomy: &Taxonomy,
    points: &[Vec3],
    labels: &[u8],
) -> Result<LidarVisibility> {
    let rays = LidarRays {
        points,
        origins: points,
        labels,
    };
    lidar_visibility(grid, taxonomy, rays, OPTIONS)
}

/// Gives every voxel of `measured` that holds returns with a measured label
/// ([`Cloud::measured_label`]) the majority class of those returns.
fn measured_labels_first(
    grid: &GridSpec,
    taxonomy: &Taxonomy,
    cloud: &Cloud,
    measured: &mut LidarVisibility,
) -> Result<()> {
    let exact: Vec<usize> = (0..cloud.len())
        .filter(|&i| cloud.measured_label[i])
        .collect();
    if exact.is_empty() || exact.len() == cloud.len() {
        return Ok(());
    }
    let points: Vec<Vec3> = exact.iter().map(|&i| cloud.points[i]).collect();
    let labels: Vec<u8> = exact.iter().map(|&i| cloud.labels[i]).collect();
    let by_measured = occupied_by(grid, taxonomy, &points, &labels)?;
    let (state, label) = (by_measured.state.as_slice(), by_measured.label.as_slice());
    let occupied = VoxelState::Occupied as u8;
    for (v, l) in measured.label.as_mut_slice().iter_mut().enumerate() {
        if state[v] == occupied {
            *l = label[v];
        }
    }
    Ok(())
}

/// Voxelises `cloud` plus the labelled `samples` onto `grid`. With
/// `config.measured_labels_first`, a voxel holding returns with a measured label takes their
/// majority class, not that of all its returns; with a `config.spill_tolerance` above 0, the
/// spills of the points' surfaces ([`spilled_voxels`]) are left free, samples included.
pub fn voxelize(
    grid: &GridSpec,
    taxonomy: &Taxonomy,
    cloud: &Cloud,
    samples: (&[Vec3], &[u8]),
    config: &VoxelizeConfig,
) -> Result<LidarVisibility> {
    let origins = ray_origins(cloud);
    let rays = LidarRays {
        points: &cloud.points,
        origins: &origins,
        labels: &cloud.labels,
    };
    let mut measured = lidar_visibility(grid, taxonomy, rays, OPTIONS)?;
    if config.measured_labels_first {
        measured_labels_first(grid, taxonomy, cloud, &mut measured)?;
    }
    let spilled = match config.spill_tolerance > 0.0 {
        true => spilled_voxels(
            grid,
            &cloud.points,
            measured.label.as_slice(),
            config.spill_tolerance,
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
    let filled = occupied_by(grid, taxonomy, samples.0, samples.1)?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::taxonomy::OCC3D_NUSCENES;

    #[test]
    fn a_voxel_with_measured_labels_takes_their_majority() {
        // Two voxels along x, each with three KNN-labelled sidewalk returns and one road return,
        // measured (lidarseg) in the first voxel only.
        let grid = GridSpec::from_range([0.0, 0.0, 0.0, 0.8, 0.4, 0.4], [0.4; 3]).unwrap();
        let (road, sidewalk) = (11u8, 13u8);
        let mut cloud = Cloud::default();
        for (x, measured) in [(0.2f32, true), (0.6, false)] {
            for (n, label) in [sidewalk, sidewalk, sidewalk, road].into_iter().enumerate() {
                let p = Vec3::new(x, 0.1 + 0.05 * n as f32, 0.2);
                cloud.points.push(p);
                cloud.origins.push(p);
                cloud.labels.push(label);
                cloud.measured_label.push(measured && label == road);
                cloud.sources.push(Source::DynamicMoved);
                cloud.sweeps.push(0);
            }
        }
        let classes = |measured_first: bool| {
            let vis = voxelize(
                &grid,
                &OCC3D_NUSCENES,
                &cloud,
                (&[], &[]),
                &VoxelizeConfig {
                    measured_labels_first: measured_first,
                    spill_tolerance: 0.0,
                },
            )
            .unwrap();
            vis.label.into_vec()
        };
        assert_eq!(classes(true), vec![road, sidewalk]);
        assert_eq!(classes(false), vec![sidewalk, sidewalk]);
    }
}
