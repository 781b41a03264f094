//! Which pixel rays of a camera pass can still change what the pass observes, by small image
//! tiles. After the sparse pass of camera visibility (every eighth ray each way, walked in full)
//! most rays of the full pass walk only voxels the sparse rays already marked: on the real
//! nuScenes extract about 3 rays in 100 mark anything new, and 94 of 100 tiles of 8 x 8 pixels
//! hold no such ray. A tile's rays can change nothing when every voxel they can pass through
//! before they must stop is marked.
//!
//! The bound is [`March`]'s: the rays of a tile lie, slab by slab of depth, in the box of the
//! slab's corners. From the coarse tile's safe depth (everything before it marked and free) the
//! slabs are checked outwards. A slab whose box holds only marked free voxels lets the rays on;
//! one with an unmarked voxel means some ray may mark it, and the tile is cast, skipping to its
//! own safe depth (the first slab holding anything else than marked free voxels). A slab whose
//! box holds only occupied, marked voxels stops every ray that reaches it: each enters one of
//! those voxels there, and a camera ray stops at the first occupied voxel. So does leaving the
//! grid. A tile whose march ends either way before any unmarked voxel is settled: none of its
//! rays is cast. Cameras with a lens get no bound and cast every ray from the camera centre, as
//! for [`safe_depths`].

use super::safe_depth::{March, PerTile, TILE, all_runs_in};
use super::{SafeDepths, safe_depths};
use crate::geometry::PinholeCamera;
use crate::grid::GridSpec;

/// Edge of a settled tile, pixels: a quarter of the coarse tile's, so each lies in one.
const EDGE: u32 = TILE / 4;

/// The march of a settled tile takes slabs this many times thinner than the safe depths' (a
/// quarter of the smallest voxel edge): a thinner slab's box holds fewer voxels beside the
/// rays, so more tiles settle. On the real extract 2 parts left out the most rays for the
/// march's cost (measured against 1 and 4).
const SLAB_PARTS: u32 = 2;

/// Per camera, per tile of [`EDGE`] pixels, where the camera pass casts its rays from: the
/// tile's own safe depth, or infinity where no ray of the tile can change what the pass
/// observes (as [`SafeDepths::cast`] reads it). Every tile starts from the safe depth of its
/// coarse tile ([`safe_depths`] of the marked free voxels).
pub(super) fn settled_depths(
    grid: &GridSpec,
    cameras: &[PinholeCamera],
    marked: &(impl Fn(usize) -> bool + Sync),
    occupied: &(impl Fn(usize) -> bool + Sync),
) -> Vec<SafeDepths> {
    let coarse = safe_depths(grid, cameras, &|f| marked(f) && !occupied(f));
    cameras
        .iter()
        .zip(&coarse)
        .map(|(camera, coarse)| {
            let march = camera
                .lens
                .is_none()
                .then(|| March::of(grid, camera).finer(SLAB_PARTS));
            let depth = PerTile::of_camera(camera, EDGE, |(tx, ty)| {
                let from = *coarse.depth.at(tx * EDGE, ty * EDGE);
                match &march {
                    Some(march) if from.is_finite() => {
                        tile_start(grid, camera, march, (tx, ty), from, marked, occupied)
                    }
                    _ => from,
                }
            });
            SafeDepths { depth }
        })
        .collect()
}

/// Where the rays of `tile` are cast from (see [`settled_depths`]): the march from `from`.
fn tile_start(
    grid: &GridSpec,
    camera: &PinholeCamera,
    march: &March,
    tile: (u32, u32),
    from: f64,
    marked: &impl Fn(usize) -> bool,
    occupied: &impl Fn(usize) -> bool,
) -> f64 {
    let (mut own_safe, mut unmarked) = (None, false);
    march.slabs(grid, camera, EDGE, tile, Some(from), |near, range| {
        let (mut all_free, mut all_occupied) = (true, true);
        let all_marked = all_runs_in(grid, range, |mut run| {
            run.all(|f| {
                let occ = occupied(f);
                all_free &= !occ;
                all_occupied &= occ;
                marked(f)
            })
        });
        if !(all_free && all_marked) {
            own_safe.get_or_insert(near);
        }
        unmarked = !all_marked;
        // On while every voxel is marked and they do not all stop the rays.
        all_marked && !all_occupied
    });
    own_safe.filter(|_| unmarked).unwrap_or(f64::INFINITY)
}
