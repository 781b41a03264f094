//! Occlusion reasoning (paper Section 3.3 and Appendix Algorithms 2 and 3): which voxels the
//! aggregated LiDAR and the current cameras observe.
//!
//! Both passes split their rays into fixed blocks that the threads take as they come free, mark
//! voxels in a per-thread bit map (20 MB per thread on the 164M-voxel fine grid) and OR the maps
//! together, so the result depends neither on the thread count nor on the scheduling.

mod camera;
pub mod explain;
mod field_of_view;
mod lidar;
pub mod recompute;
mod safe_depth;
mod settled;

pub use camera::{
    CameraCaster, CameraSkip, CameraVisibilityOptions, CpuCameraCaster, DEPTH_MAX, PixelRay,
    camera_mask, camera_observed, camera_skip, check_camera_inputs, for_each_pixel_ray,
    for_each_row_traversal, in_full, pixel_rows, pixel_traversal,
};
pub use field_of_view::field_of_view;
pub use lidar::{LidarRays, LidarVisibility, LidarVisibilityOptions, VoxelState, lidar_visibility};
pub use safe_depth::{PerTile, SafeDepths, beyond_safe_depths, safe_depths};

use rayon::prelude::*;
use std::ops::Range;
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::grid::bits::VoxelBits;

/// A per-thread map of what rays did to each voxel, merged across threads by an operation that
/// is associative and commutative (OR of bits, sums of counts), so that the result does not
/// depend on the thread count.
pub trait RayMarks: Send + Sync + Sized {
    /// The map of `n_voxels` before any ray.
    fn zeroed(n_voxels: usize) -> Self;
    /// Merges `others` into `self`.
    fn merge(&mut self, others: &[Self]);
}

/// A per-thread map of which voxels rays marked.
pub trait VoxelMarks: RayMarks {
    /// Marks `flat`.
    fn mark(&mut self, flat: usize);
    /// Whether `flat` is marked.
    fn is_marked(&self, flat: usize) -> bool;
    /// `value` where marked, 0 elsewhere, one byte per voxel.
    fn into_bytes(self, value: u8) -> Vec<u8>;
}

/// Per-thread mark maps above this many bytes in all are bit maps (an eighth of the memory, a
/// little slower to mark); below it, byte maps.
const BYTE_MARKS_BUDGET: usize = 256 << 20;

/// Runs `pass` with byte maps when one per thread for `n_voxels` fits [`BYTE_MARKS_BUDGET`],
/// else with bit maps; the marks come back as bytes either way.
pub(crate) fn with_voxel_marks<R>(n_voxels: usize, pass: impl MarksPass<R>) -> R {
    if n_voxels.saturating_mul(rayon::current_num_threads()) <= BYTE_MARKS_BUDGET {
        pass.run::<Vec<u8>>()
    } else {
        pass.run::<VoxelBits>()
    }
}

/// A ray pass generic over its mark map (see [`with_voxel_marks`]).
pub(crate) trait MarksPass<R> {
    fn run<M: VoxelMarks>(self) -> R;
}

/// Marked or not: one byte per voxel, ORed.
impl RayMarks for Vec<u8> {
    fn zeroed(n_voxels: usize) -> Self {
        vec![0; n_voxels]
    }

    fn merge(&mut self, others: &[Self]) {
        merge_elementwise(self, others, |o, v| *o |= v);
    }
}

impl VoxelMarks for Vec<u8> {
    #[inline]
    fn mark(&mut self, flat: usize) {
        self[flat] = 1;
    }

    #[inline]
    fn is_marked(&self, flat: usize) -> bool {
        self[flat] != 0
    }

    fn into_bytes(mut self, value: u8) -> Vec<u8> {
        if value != 1 {
            self.par_iter_mut().for_each(|b| *b *= value);
        }
        self
    }
}

impl VoxelMarks for VoxelBits {
    #[inline]
    fn mark(&mut self, flat: usize) {
        self.set(flat);
    }

    #[inline]
    fn is_marked(&self, flat: usize) -> bool {
        self.contains(flat)
    }

    fn into_bytes(self, value: u8) -> Vec<u8> {
        self.to_bytes(value)
    }
}

/// Marked or not: one bit per voxel.
impl RayMarks for VoxelBits {
    fn zeroed(n_voxels: usize) -> Self {
        VoxelBits::new(n_voxels)
    }

    fn merge(&mut self, others: &[Self]) {
        self.union_with(others);
    }
}

/// Counts per voxel, summed.
impl RayMarks for Vec<u64> {
    fn zeroed(n_voxels: usize) -> Self {
        vec![0; n_voxels]
    }

    fn merge(&mut self, others: &[Self]) {
        merge_elementwise(self, others, |o, v| *o += v);
    }
}

/// Folds every map of `others` into `map` element by element with `op`, in parallel chunks.
pub(crate) fn merge_elementwise<T: Copy + Send + Sync, S: AsRef<[T]> + Sync>(
    map: &mut [T],
    others: &[S],
    op: impl Fn(&mut T, T) + Sync,
) {
    const CHUNK: usize = 1 << 16;
    map.par_chunks_mut(CHUNK).enumerate().for_each(|(c, out)| {
        for m in others {
            for (o, v) in out.iter_mut().zip(&m.as_ref()[c * CHUNK..]) {
                op(o, *v);
            }
        }
    });
}

/// Runs `work` over `n_items` split into [`BLOCKS`] contiguous blocks, each thread marking its
/// own zeroed map of `n_voxels` ([`blocks_in_order`]); returns the merged map and the per-block
/// results in block order. The blocks do not depend on the thread count and the merge is
/// associative and commutative, so neither the thread count nor the order in which threads took
/// blocks shows in the result.
pub(crate) fn blocks_with_marks<M: RayMarks, R: Send>(
    n_items: usize,
    n_voxels: usize,
    work: impl Fn(Range<usize>, &mut M) -> R + Sync,
) -> (M, Vec<R>) {
    let (maps, results) = blocks_in_order(n_items, || M::zeroed(n_voxels), work);
    let mut maps = maps.into_iter();
    let Some(mut map) = maps.next() else {
        return (M::zeroed(n_voxels), results);
    };
    let others: Vec<M> = maps.collect();
    if !others.is_empty() {
        map.merge(&others);
    }
    (map, results)
}

/// Runs `work` over `n_items` split into [`BLOCKS`] contiguous blocks, which the rayon threads
/// take one at a time in order as they come free (rays differ in length, so fixed shares leave a
/// thread idle), each thread with its own state from `init`; returns the threads' states and the
/// per-block results in block order.
pub(crate) fn blocks_in_order<S: Send, R: Send>(
    n_items: usize,
    init: impl Fn() -> S + Sync,
    work: impl Fn(Range<usize>, &mut S) -> R + Sync,
) -> (Vec<S>, Vec<R>) {
    let per = n_items.div_ceil(BLOCKS).max(1);
    let n_blocks = n_items.div_ceil(per);
    let next = AtomicUsize::new(0);
    let threads = rayon::current_num_threads().clamp(1, n_blocks.max(1));
    let (states, done): (Vec<S>, Vec<Vec<(usize, R)>>) = (0..threads)
        .into_par_iter()
        .map(|_| {
            let mut state = init();
            let mut done = Vec::new();
            loop {
                let b = next.fetch_add(1, Ordering::Relaxed);
                if b >= n_blocks {
                    break;
                }
                done.push((b, work(b * per..((b + 1) * per).min(n_items), &mut state)));
            }
            (state, done)
        })
        .unzip();
    let mut done: Vec<(usize, R)> = done.into_iter().flatten().collect();
    done.sort_unstable_by_key(|(b, _)| *b);
    (states, done.into_iter().map(|(_, r)| r).collect())
}

/// How many blocks [`blocks_in_order`] splits its items into: enough for the threads to even
/// out, few enough that a block's overhead does not show.
const BLOCKS: usize = 64;
