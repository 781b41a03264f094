//! Occlusion reasoning (paper Section 3.3 and Appendix Algorithms 2 and 3): which voxels the
//! aggregated LiDAR and the current cameras observe.
//!
//! Both passes split their rays into one contiguous block per thread, mark voxels in a per-thread
//! byte map and OR the maps together, so the result does not depend on the thread count.

mod camera;
mod lidar;
pub mod recompute;

pub use camera::{
    CameraVisibilityOptions, DEPTH_MAX, camera_mask, camera_observed, for_each_pixel_ray,
};
pub use lidar::{LidarRays, LidarVisibility, LidarVisibilityOptions, VoxelState, lidar_visibility};

use rayon::prelude::*;
use std::ops::Range;

/// Runs `work` over `n_items` split into one contiguous block per rayon thread, each with its
/// own zeroed byte map of `n_voxels`; returns the OR of the maps and the per-block results in
/// block order.
pub(crate) fn blocks_with_or_map<R: Send>(
    n_items: usize,
    n_voxels: usize,
    work: impl Fn(Range<usize>, &mut [u8]) -> R + Sync,
) -> (Vec<u8>, Vec<R>) {
    blocks_with_map(n_items, n_voxels, |a: &mut u8, b| *a |= b, work)
}

/// [`blocks_with_or_map`] for any map element, combined by `combine` (which must be associative
/// and commutative, like OR or integer addition, for the result not to depend on the thread
/// count).
pub(crate) fn blocks_with_map<T: Copy + Default + Send + Sync, R: Send>(
    n_items: usize,
    n_voxels: usize,
    combine: impl Fn(&mut T, T) + Sync,
    work: impl Fn(Range<usize>, &mut [T]) -> R + Sync,
) -> (Vec<T>, Vec<R>) {
    let threads = rayon::current_num_threads().max(1);
    let per = n_items.div_ceil(threads).max(1);
    let ranges: Vec<Range<usize>> = (0..threads)
        .map(|t| (t * per).min(n_items)..((t + 1) * per).min(n_items))
        .filter(|r| !r.is_empty())
        .collect();
    let (maps, results): (Vec<Vec<T>>, Vec<R>) = ranges
        .into_par_iter()
        .map(|r| {
            let mut map = vec![T::default(); n_voxels];
            let out = work(r, &mut map);
            (map, out)
        })
        .unzip();
    let mut maps = maps.into_iter();
    let Some(mut map) = maps.next() else {
        return (vec![T::default(); n_voxels], results);
    };
    let others: Vec<Vec<T>> = maps.collect();
    if !others.is_empty() {
        const CHUNK: usize = 1 << 16;
        map.par_chunks_mut(CHUNK).enumerate().for_each(|(c, out)| {
            for m in &others {
                for (o, v) in out.iter_mut().zip(&m[c * CHUNK..]) {
                    combine(o, *v);
                }
            }
        });
    }
    (map, results)
}
