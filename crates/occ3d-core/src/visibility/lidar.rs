//! Aggregated LiDAR visibility (Algorithm 2): one ray per point from the point back to its sensor
//! origin. A voxel holding a point is occupied; a voxel only traversed is free; occupied wins over
//! free; every other voxel stays unobserved. A voxel's label is the majority label of the points
//! in it (ties go to the lowest class id), not the last point written as in the GPU original.

use glam::Vec3;

use super::{MarksPass, VoxelMarks, blocks_with_marks, with_voxel_marks};
use crate::error::{Error, Result};
use crate::grid::{Dense3, GridSpec};
use crate::raycast::{VoxelPoint, VoxelRay};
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
    let (traversed, hit_blocks) = with_voxel_marks(
        grid.len(),
        LidarPass {
            grid,
            rays,
            options,
        },
    );
    let mut hits: Vec<u64> = hit_blocks.into_iter().flatten().collect();
    sort_keys(&mut hits);
    let free_id = taxonomy.free_id();
    let mut state = Dense3::from_vec(grid.dims, traversed).expect("grid-sized map");
    let mut label = Dense3::filled(grid.dims, free_id);
    let (st, lb) = (state.as_mut_slice(), label.as_mut_slice());
    for run in hits.chunk_by(|a, b| a >> 8 == b >> 8) {
        let flat = (run[0] >> 8) as usize;
        st[flat] = VoxelState::Occupied as u8;
        lb[flat] = majority(run);
    }
    Ok(LidarVisibility { state, label })
}

/// The rays of [`lidar_visibility`], on whichever mark map fits: the traversed voxels
/// ([`VoxelState::Free`] bytes) and each block's `(flat << 8 | label)` hit keys.
struct LidarPass<'a> {
    grid: &'a GridSpec,
    rays: LidarRays<'a>,
    options: LidarVisibilityOptions,
}

impl MarksPass<(Vec<u8>, Vec<Vec<u64>>)> for LidarPass<'_> {
    /// Each point is converted to voxel units once, for its own voxel and its ray; a run of
    /// points from one origin (a sweep) converts the origin once; the rays are set up in batches
    /// ([`VoxelRay::set_up_each`]) and then walked.
    fn run<M: VoxelMarks>(self) -> (Vec<u8>, Vec<Vec<u64>>) {
        const BATCH: usize = 256;
        let (grid, rays) = (self.grid, self.rays);
        let (free, hits) =
            blocks_with_marks(rays.points.len(), grid.len(), |range, free: &mut M| {
                let mut hits: Vec<u64> = Vec::with_capacity(range.len());
                let mut origin = None;
                let mut batch: Vec<(VoxelPoint, VoxelPoint)> = Vec::with_capacity(BATCH);
                let mut set_up: Vec<VoxelRay> = Vec::with_capacity(BATCH);
                for i in range {
                    let p = VoxelPoint::of(grid, rays.points[i].as_dvec3());
                    if let Some(ijk) = p.voxel(grid) {
                        hits.push(((grid.flat(ijk) as u64) << 8) | rays.labels[i] as u64);
                    } else if !self.options.rays_of_points_outside_grid {
                        continue;
                    }
                    let o = rays.origins[i];
                    let end = match origin {
                        Some((at, end)) if at == o => end,
                        _ => {
                            let end = VoxelPoint::of(grid, o.as_dvec3());
                            origin = Some((o, end));
                            end
                        }
                    };
                    batch.push((p, end));
                    if batch.len() == BATCH {
                        mark_traversed(grid, &batch, &mut set_up, free);
                        batch.clear();
                    }
                }
                mark_traversed(grid, &batch, &mut set_up, free);
                hits
            });
        (free.into_bytes(VoxelState::Free as u8), hits)
    }
}

/// Marks every voxel the segments `rays` (`start -> end` in voxel units) pass through, setting
/// them up in `set_up` (kept between batches so that no batch allocates).
fn mark_traversed<M: VoxelMarks>(
    grid: &GridSpec,
    rays: &[(VoxelPoint, VoxelPoint)],
    set_up: &mut Vec<VoxelRay>,
    free: &mut M,
) {
    set_up.clear();
    VoxelRay::set_up_each(grid, rays, set_up);
    for ray in set_up.iter() {
        ray.for_each_flat(|f| {
            free.mark(f);
            true
        });
    }
}

/// The most frequent label of one voxel's sorted `(flat << 8 | label)` keys; ties go to the lowest
/// label because runs come in ascending label order and only a strictly larger count replaces.
fn majority(run: &[u64]) -> u8 {
    let mut best = (0usize, 0u8);
    for same in run.chunk_by(|a, b| a == b) {
        if same.len() > best.0 {
            best = (same.len(), (same[0] & 0xff) as u8);
        }
    }
    best.1
}

fn sort_keys(keys: &mut [u64]) {
    use rayon::slice::ParallelSliceMut;
    keys.par_sort_unstable();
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
    let finite = |v: &Vec3| v.is_finite();
    if let Some(i) = rays.points.iter().position(|p| !finite(p)) {
        return Err(Error::Invalid(format!(
            "LiDAR point {i} is not finite: {:?}",
            rays.points[i]
        )));
    }
    if let Some(i) = rays.origins.iter().position(|p| !finite(p)) {
        return Err(Error::Invalid(format!(
            "LiDAR origin {i} is not finite: {:?}",
            rays.origins[i]
        )));
    }
    let free = taxonomy.free_id();
    if let Some(i) = rays.labels.iter().position(|&l| l >= free) {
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
    use super::*;
    use crate::grid::bits::VoxelBits;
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
        let origins: Vec<Vec3> = (0..n)
            .map(|i| Vec3::new((i % 7) as f32, 0.0, 1.8))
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
            let (bytes, hits_a) = pass().run::<Vec<u8>>();
            let (bits, hits_b) = pass().run::<VoxelBits>();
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
