//! Aggregated LiDAR visibility (Algorithm 2): one ray per point from the point back to its sensor
//! origin. A voxel holding a point is occupied; a voxel only traversed is free; occupied wins over
//! free; every other voxel stays unobserved. A voxel's label is the majority label of the points
//! in it (ties go to the lowest class id), not the last point written as in the GPU original.
//!
//! Files, in the order a pass uses them: [`grouping`] brings the points of each origin together
//! when they come interleaved (a user's file may hold them in any order); [`sweeps`] splits the
//! cloud into runs of points with one origin; [`cast`] walks their rays in parallel blocks into
//! one [`shared_marks`] map and counts each point in its voxel ([`hits`]); a sweep's [`cover`]
//! leaves out of each walk the voxels near its origin that the sweeps cast before it marked
//! already. Marks are only ever set, so what a walk leaves out changes nothing: the traversed
//! voxels, and with them the result, are those of every ray walked in full, whatever the thread
//! count.

mod cast;
mod cover;
mod grouping;
mod hits;
mod shared_marks;
mod sweeps;

use glam::Vec3;

use self::cast::{SweepRays, cast};
use self::cover::OriginCover;
use self::shared_marks::{SharedMarks, SharedMarksPass, with_shared_marks};
use crate::error::{Error, Result};
use crate::grid::{Dense3, GridSpec};
use crate::par_scan::position_first;
use crate::raycast::VoxelPoint;
use crate::taxonomy::Taxonomy;

/// Occupancy state of a voxel after LiDAR ray casting.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum VoxelState {
    /// Neither hit nor traversed.
    Unobserved = 0,
    /// Traversed by at least one ray and holding no point.
    Free = 1,
    /// Holding at least one point.
    Occupied = 2,
}

/// The rays of an aggregated point cloud: points, the sensor origin each was measured from, and
/// each point's class id; all in the grid's (ego) frame.
#[derive(Clone, Copy, Debug)]
pub struct LidarRays<'a> {
    /// Point positions.
    pub points: &'a [Vec3],
    /// Sensor origin of each point.
    pub origins: &'a [Vec3],
    /// Class id of each point.
    pub labels: &'a [u8],
}

/// Options of [`lidar_visibility`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct LidarVisibilityOptions {
    /// Also cast the rays of points outside the grid (they can only mark free space). The paper
    /// filters such points out first; `false` follows it.
    pub rays_of_points_outside_grid: bool,
}

/// Result of [`lidar_visibility`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LidarVisibility {
    /// [`VoxelState`] per voxel, as `u8`.
    pub state: Dense3<u8>,
    /// Majority class of the points in each occupied voxel; free id elsewhere.
    pub label: Dense3<u8>,
}

impl LidarVisibility {
    /// `mask_lidar`: 1 where the state is not unobserved.
    pub fn mask(&self) -> Dense3<u8> {
        self.state
            .map(|s| u8::from(s != VoxelState::Unobserved as u8))
    }
}

/// Casts every ray of `rays` through `grid` (see the module documentation). Fails on mismatched
/// lengths, non-finite coordinates and class ids that are not object classes of `taxonomy`.
pub fn lidar_visibility(
    grid: &GridSpec,
    taxonomy: &Taxonomy,
    rays: LidarRays<'_>,
    options: LidarVisibilityOptions,
) -> Result<LidarVisibility> {
    validate(taxonomy, &rays)?;
    let grouped = grouping::group_by_origin(rays);
    let rays = grouped.as_ref().map_or(rays, |g| g.rays());
    let (traversed, hits) = with_shared_marks(
        grid.len(),
        LidarPass {
            grid,
            rays,
            options,
        },
    );
    let mut state = Dense3::from_vec(grid.dims, traversed).expect("grid-sized map");
    let mut label = Dense3::filled(grid.dims, taxonomy.free_id());
    let (st, lb) = (state.as_mut_slice(), label.as_mut_slice());
    hits::for_each_occupied(grid.len(), hits, |flat, majority| {
        st[flat] = VoxelState::Occupied as u8;
        lb[flat] = majority;
    });
    Ok(LidarVisibility { state, label })
}

/// The rays of [`lidar_visibility`], on whichever mark map fits: the traversed voxels
/// ([`VoxelState::Free`] bytes) and the hit entries of all points ([`hits`]).
struct LidarPass<'a> {
    grid: &'a GridSpec,
    rays: LidarRays<'a>,
    options: LidarVisibilityOptions,
}

impl SharedMarksPass<(Vec<u8>, Vec<u64>)> for LidarPass<'_> {
    fn run<M: SharedMarks>(self) -> (Vec<u8>, Vec<u64>) {
        let (grid, rays) = (self.grid, self.rays);
        let sweeps: Vec<SweepRays> = sweeps::sweeps(grid, rays.origins)
            .into_iter()
            .map(|s| {
                let origin = || VoxelPoint::of(grid, rays.origins[s.points.start].as_dvec3());
                SweepRays {
                    cover: s.covered.then(|| OriginCover::new(origin())),
                    points: s.points,
                }
            })
            .collect();
        let marks = M::zeroed(grid.len());
        let outside_too = self.options.rays_of_points_outside_grid;
        let hits = cast(grid, rays, outside_too, &sweeps, &marks);
        (marks.into_bytes(VoxelState::Free as u8), hits.concat())
    }
}

fn validate(taxonomy: &Taxonomy, rays: &LidarRays<'_>) -> Result<()> {
    let n = rays.points.len();
    if rays.origins.len() != n || rays.labels.len() != n {
        return Err(Error::Invalid(format!(
            "LiDAR rays: {n} points but {} origins and {} labels",
            rays.origins.len(),
            rays.labels.len()
        )));
    }
    let first = |values: &[Vec3]| position_first(values, |v| !v.is_finite());
    if let Some(i) = first(rays.points) {
        return Err(Error::Invalid(format!(
            "LiDAR point {i} is not finite: {:?}",
            rays.points[i]
        )));
    }
    if let Some(i) = first(rays.origins) {
        return Err(Error::Invalid(format!(
            "LiDAR origin {i} is not finite: {:?}",
            rays.origins[i]
        )));
    }
    let free = taxonomy.free_id();
    if let Some(i) = position_first(rays.labels, |&l| l >= free) {
        return Err(Error::Invalid(format!(
            "LiDAR point {i} has class id {}, not an object class of {} (0..{})",
            rays.labels[i],
            taxonomy.name,
            free - 1
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use std::sync::atomic::AtomicU8;

    use super::shared_marks::SharedBits;
    use super::*;
    use crate::rng::Rng;

    #[test]
    fn bit_and_byte_mark_maps_give_the_same_voxels() {
        let grid = GridSpec::OCC3D_NUSCENES;
        let mut r = Rng::new(3);
        let n = 20_000;
        let point = |r: &mut Rng| {
            Vec3::new(
                r.range(-45.0, 45.0) as f32,
                r.range(-45.0, 45.0) as f32,
                r.range(-1.5, 6.0) as f32,
            )
        };
        let points: Vec<Vec3> = (0..n).map(|_| point(&mut r)).collect();
        // Points from seven origins in turn, then sweeps of 2000 points 0.5 m apart (covered).
        let origins: Vec<Vec3> = (0..n)
            .map(|i| match i < 6000 {
                true => Vec3::new((i % 7) as f32, 0.0, 1.8),
                false => Vec3::new((i / 2000) as f32 * 0.5, 0.0, 1.8),
            })
            .collect();
        let labels: Vec<u8> = (0..n).map(|i| (i % 17) as u8).collect();
        let rays = LidarRays {
            points: &points,
            origins: &origins,
            labels: &labels,
        };
        for outside in [false, true] {
            let pass = || LidarPass {
                grid: &grid,
                rays,
                options: LidarVisibilityOptions {
                    rays_of_points_outside_grid: outside,
                },
            };
            let (bytes, hits_a) = pass().run::<Vec<AtomicU8>>();
            let (bits, hits_b) = pass().run::<SharedBits>();
            assert_eq!(hits_a, hits_b);
            assert!(bytes == bits, "traversed voxels differ");
            assert!(
                bytes
                    .iter()
                    .filter(|&&b| b == VoxelState::Free as u8)
                    .count()
                    > 10_000
            );
        }
    }
}
