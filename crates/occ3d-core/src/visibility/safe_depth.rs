//! Empty-space skipping for the pixel passes: per square tile of a camera's image, the depth up
//! to which every voxel that one of the tile's pixel rays can pass through is known not to
//! matter to the pass (already observed and free for camera visibility; free for refinement). A
//! pixel ray then skips the voxels it leaves before that depth ([`VoxelRay::skip_before`]), which
//! changes none of its results and none of its later steps.
//!
//! The bound is conservative. Without lens distortion a pixel ray's direction is linear in the
//! pixel coordinates, so the rays of a tile lie in the pyramid spanned by its four corner pixel
//! rays, and the part of that pyramid between two depths lies in the box of its eight corners. A
//! depth is safe only when every voxel meeting the boxes of all the slabs before it, widened by a
//! margin far above the traversal's rounding, is safe. Cameras with a lens get no skipping.
//!
//! [`VoxelRay::skip_before`]: crate::raycast::VoxelRay::skip_before

use std::ops::{BitOrAssign, Range};

use glam::{DMat3, DVec3};
use rayon::prelude::*;

use super::DEPTH_MAX;
use crate::geometry::PinholeCamera;
use crate::grid::GridSpec;
use crate::raycast::{VoxelPoint, whole_floor};

/// Edge of an image tile, pixels.
pub(super) const TILE: u32 = 32;

/// Widening of each slab's box, voxels: a pixel ray's traversal strays from the exact segment
/// by rounding (about 1e-12 voxels) and the start nudge (1e-9 voxels).
pub(super) const MARGIN: f64 = 1e-6;

/// The safe depth of every tile of one camera.
#[derive(Clone, Debug, PartialEq)]
pub struct SafeDepths {
    /// Safe depth per tile, metres along the optical axis (infinite: the whole ray).
    pub(super) depth: PerTile<f64>,
}

impl SafeDepths {
    /// The segment parameter of a pixel ray ([`super::pixel_traversal`]) through pixel `(u, v)`
    /// below which its voxels may be skipped.
    pub fn skip_param(&self, u: u32, v: u32) -> f64 {
        self.depth.at(u, v) / DEPTH_MAX
    }

    /// The `cast` of a pass ([`super::for_each_pixel_ray`]) that skips what these depths allow:
    /// [`SafeDepths::skip_param`], or `None` where the tile is safe to its end, since every
    /// voxel such a ray can pass through is safe and the ray can change nothing.
    pub fn cast(&self, u: u32, v: u32) -> Option<f64> {
        Some(self.skip_param(u, v)).filter(|t| t.is_finite())
    }

    /// The number of tiles and their safe depths, metres (for reports and tests).
    pub fn depths(&self) -> &[f64] {
        &self.depth.values
    }
}

/// The [`SafeDepths`] of each of `cameras`, where `safe(flat)` tells whether a pass may skip
/// voxel `flat`. Tiles are computed in parallel; the result does not depend on the thread count.
pub fn safe_depths(
    grid: &GridSpec,
    cameras: &[PinholeCamera],
    safe: &(impl Fn(usize) -> bool + Sync),
) -> Vec<SafeDepths> {
    cameras
        .iter()
        .map(|camera| {
            let march = camera.lens.is_none().then(|| March::of(grid, camera));
            let depth = PerTile::of_camera(camera, TILE, |tile| match &march {
                Some(march) => march.tile_depth(grid, camera, tile, safe),
                None => 0.0,
            });
            SafeDepths { depth }
        })
        .collect()
}

/// What every tile's march of one camera shares.
pub(super) struct March {
    /// `PinholeCamera::pixel_to_ray_matrix`.
    pixel_to_ray: DMat3,
    /// The camera centre, voxel units.
    origin: DVec3,
    origin_inside: bool,
    /// Distance from the centre to the farthest grid corner, metres: a point at depth z lies at
    /// least z metres from the centre (a direction of unit depth is at least a unit long), so
    /// beyond it no slab meets the grid.
    farthest: f64,
    /// Distance from the centre to the grid's box, metres (0 inside).
    nearest: f64,
    /// Slab thickness: half the smallest voxel edge, metres.
    step: f64,
}

impl March {
    pub(super) fn of(grid: &GridSpec, camera: &PinholeCamera) -> March {
        let centre = camera.center();
        let origin = DVec3::from_array(VoxelPoint::of(grid, centre).coords());
        let dims = grid.dims.map(|n| n as f64);
        let farthest = grid_corners(grid)
            .map(|c| c.distance(centre))
            .into_iter()
            .fold(0.0, f64::max);
        March {
            pixel_to_ray: camera.pixel_to_ray_matrix(),
            origin,
            origin_inside: (0..3).all(|k| origin[k] >= 0.0 && origin[k] < dims[k]),
            farthest,
            nearest: distance_to_box(grid, centre),
            step: grid
                .voxel_size
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min)
                * 0.5,
        }
    }

    /// This march with slabs `parts` times thinner.
    pub(super) fn finer(self, parts: u32) -> March {
        March {
            step: self.step / parts as f64,
            ..self
        }
    }

    /// The safe depth of tile `(tx, ty)`: slabs are checked from the camera centre outwards
    /// until one meets a voxel that is not safe (the depth is that slab's near end) or no later
    /// slab can meet the grid (infinite).
    fn tile_depth(
        &self,
        grid: &GridSpec,
        camera: &PinholeCamera,
        tile: (u32, u32),
        safe: &impl Fn(usize) -> bool,
    ) -> f64 {
        self.slabs(grid, camera, TILE, tile, None, |_, range| {
            all_runs_in(grid, range, |mut run| run.all(safe))
        })
        .unwrap_or(f64::INFINITY)
    }

    /// Calls `visit` with the near depth of each slab of tile `tile` (of `edge` pixels) and
    /// the voxels that the slab's box meets, slab by slab outwards from depth `from` (from the
    /// camera centre, or from where the tile can first meet the grid, when `None`), until
    /// `visit` returns `false`, which gives that slab's near depth, or no later slab can meet
    /// the grid (`None`).
    pub(super) fn slabs(
        &self,
        grid: &GridSpec,
        camera: &PinholeCamera,
        edge: u32,
        (tx, ty): (u32, u32),
        from: Option<f64>,
        mut visit: impl FnMut(f64, [(usize, usize); 3]) -> bool,
    ) -> Option<f64> {
        let first = |t: u32| (t * edge) as f64 + 0.5;
        let last = |t: u32, n: u32| ((t + 1) * edge).min(n) as f64 - 0.5;
        let (u0, u1) = (first(tx), last(tx, camera.width));
        let (v0, v1) = (first(ty), last(ty, camera.height));
        let rays = [(u0, v0), (u1, v0), (u0, v1), (u1, v1)]
            .map(|(u, v)| self.pixel_to_ray * DVec3::new(u, v, 1.0));
        let per_metre = |d: DVec3| -> DVec3 {
            DVec3::from_array(std::array::from_fn(|k| d[k] / grid.voxel_size[k]))
        };
        let corners = rays.map(per_metre);
        let dims = grid.dims.map(|n| n as f64);
        // No grid point is nearer the centre than the grid's box, and no ray of the tile is
        // longer per unit of depth than its longest corner ray: before that depth no slab meets
        // the grid (widened for rounding), which bounds the march of a camera far outside it.
        let longest = rays.iter().map(|r| r.length()).fold(0.0, f64::max);
        let mut near = from.unwrap_or(match self.origin_inside {
            true => 0.0,
            false => self.nearest / longest * (1.0 - 1e-6),
        });
        while near <= self.farthest {
            let far = near + self.step;
            let at = |c: DVec3, z: f64| self.origin + c * z;
            let (mut lo, mut hi) = (at(corners[0], near), at(corners[0], near));
            for c in corners {
                for z in [near, far] {
                    lo = lo.min(at(c, z));
                    hi = hi.max(at(c, z));
                }
            }
            match voxel_range(lo, hi, dims) {
                Some(range) if !visit(near, range) => return Some(near),
                Some(_) => {}
                // From a centre inside the grid the pyramid meets the grid at every depth up to
                // the one where it leaves for good.
                None if self.origin_inside => break,
                None => {}
            }
            near = far;
        }
        None
    }
}

/// What the voxels beyond the safe depths of each camera's tiles hold: per tile, the union
/// (`|=`) of `of(flat)` over every voxel that one of the tile's pixel rays can pass through
/// after it skipped what `depths` allow, on the same conservative bound (nothing for a tile
/// safe to its end). `None` for a camera with a lens, whose rays no pyramid bounds. A pass
/// leaves out the rays that, by their tile's union, can change nothing. Tiles for which
/// `needed(camera index, tile)` is false are not marched and get `T::default()`.
pub fn beyond_safe_depths<T>(
    grid: &GridSpec,
    cameras: &[PinholeCamera],
    depths: &[SafeDepths],
    needed: &(impl Fn(usize, (u32, u32)) -> bool + Sync),
    of: &(impl Fn(usize) -> T + Sync),
) -> Vec<Option<PerTile<T>>>
where
    T: Default + BitOrAssign + Send,
{
    cameras
        .iter()
        .zip(depths)
        .enumerate()
        .map(|(c, (camera, depths))| {
            let march = camera.lens.is_none().then(|| March::of(grid, camera))?;
            let edge = depths.depth.edge;
            Some(PerTile::of_camera(camera, edge, |tile| {
                let mut union = T::default();
                let from = *depths.depth.of_tile(tile);
                if from.is_finite() && needed(c, tile) {
                    march.slabs(grid, camera, edge, tile, Some(from), |_, range| {
                        all_runs_in(grid, range, |run| {
                            run.for_each(|f| union |= of(f));
                            true
                        })
                    });
                }
                union
            }))
        })
        .collect()
}

/// A value per square image tile of a camera ([`beyond_safe_depths`]).
#[derive(Clone, Debug, PartialEq)]
pub struct PerTile<T> {
    /// Edge of a tile, pixels.
    edge: u32,
    tiles_across: u32,
    values: Vec<T>,
}

impl<T: Send> PerTile<T> {
    /// `value(tile)` for every tile `(column, row)` of `edge` pixels of `camera`'s image,
    /// computed in parallel (the result does not depend on the thread count).
    pub(super) fn of_camera(
        camera: &PinholeCamera,
        edge: u32,
        value: impl Fn((u32, u32)) -> T + Sync,
    ) -> PerTile<T> {
        let tiles_across = camera.width.div_ceil(edge);
        let down = camera.height.div_ceil(edge);
        let values = (0..tiles_across * down)
            .into_par_iter()
            .map(|t| value((t % tiles_across, t / tiles_across)))
            .collect();
        PerTile {
            edge,
            tiles_across,
            values,
        }
    }
}

impl<T> PerTile<T> {
    /// The value of the tile holding pixel `(u, v)`.
    pub fn at(&self, u: u32, v: u32) -> &T {
        self.of_tile((u / self.edge, v / self.edge))
    }

    /// The value of tile `(column, row)`.
    pub fn of_tile(&self, (tx, ty): (u32, u32)) -> &T {
        &self.values[(ty * self.tiles_across + tx) as usize]
    }
}

/// The voxels `[lo, hi]` (voxel units) widened by [`MARGIN`] meet, clamped to the grid; `None`
/// when they miss it (a non-finite bound widens to the whole axis).
fn voxel_range(lo: DVec3, hi: DVec3, dims: [f64; 3]) -> Option<[(usize, usize); 3]> {
    let mut range = [(0, 0); 3];
    for k in 0..3 {
        range[k] = voxel_span(lo[k], hi[k], dims[k] as i64 - 1)?;
    }
    Some(range)
}

/// The voxels `[lo, hi]` (voxel units, along one axis whose last voxel is `last`) widened by
/// [`MARGIN`] meet, clamped to the axis; `None` when they miss it (an infinite or NaN bound
/// widens to the whole axis).
pub(super) fn voxel_span(lo: f64, hi: f64, last: i64) -> Option<(usize, usize)> {
    let first = whole_floor(lo - MARGIN).max(0);
    let end = match hi.is_nan() {
        true => last,
        false => whole_floor(hi + MARGIN).min(last),
    };
    (first <= end).then_some((first as usize, end as usize))
}

/// Whether `pred` holds for every run of flat indices that `[(i0, i1), (j0, j1), (k0, k1)]`
/// (inclusive) covers, one run per `(i, j)` along the last axis (contiguous in memory), asked
/// in C order up to the first that fails.
#[inline]
pub(super) fn all_runs_in(
    grid: &GridSpec,
    [(i0, i1), (j0, j1), (k0, k1)]: [(usize, usize); 3],
    mut pred: impl FnMut(Range<usize>) -> bool,
) -> bool {
    (i0..=i1).all(|i| {
        (j0..=j1).all(|j| {
            let row = grid.flat([i, j, 0]);
            pred(row + k0..row + k1 + 1)
        })
    })
}

fn distance_to_box(grid: &GridSpec, p: DVec3) -> f64 {
    let (lo, hi) = (grid.min, grid.max());
    DVec3::from_array(std::array::from_fn(|k| {
        (lo[k] - p[k]).max(p[k] - hi[k]).max(0.0)
    }))
    .length()
}

fn grid_corners(grid: &GridSpec) -> [DVec3; 8] {
    let (lo, hi) = (grid.min, grid.max());
    std::array::from_fn(|c| {
        DVec3::from_array(std::array::from_fn(|k| {
            if c >> k & 1 == 0 { lo[k] } else { hi[k] }
        }))
    })
}
