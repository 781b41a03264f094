//! One map of traversed voxels that every thread of the LiDAR pass marks at once. Marking only
//! ever sets, so the map at the end is the union of every walk whatever the order of the stores;
//! a thread that reads a voxel another has just marked may see it unmarked, which only makes a
//! cover ([`super::cover`]) leave out less. Sweeps cast later are covered by the marks of all
//! sweeps cast before them, not only of a few seeds, and no per-thread map is merged.

use std::ops::Range;
use std::sync::atomic::{AtomicU8, AtomicU64, Ordering};

use rayon::prelude::*;

use crate::grid::bits::VoxelBits;

/// A map of marked voxels shared by threads.
pub(super) trait SharedMarks: Sync + Sized {
    /// The map of `n_voxels`, none marked.
    fn zeroed(n_voxels: usize) -> Self;
    /// Marks `flat`.
    fn mark(&self, flat: usize);
    /// Whether every voxel of `flats` is marked (by a store this thread can see).
    fn all_marked(&self, flats: Range<usize>) -> bool;
    /// `value` where marked, 0 elsewhere, one byte per voxel.
    fn into_bytes(self, value: u8) -> Vec<u8>;
}

/// A pass generic over its shared mark map (see [`with_shared_marks`]).
pub(super) trait SharedMarksPass<R> {
    fn run<M: SharedMarks>(self) -> R;
}

/// Grids up to this many voxels get a byte map, larger ones a bit map: an eighth of the memory,
/// which on the 164M-voxel Waymo fine grid measured faster (20 MB against 164 MB to zero, walk
/// through the caches and convert).
const BYTE_MAP_VOXELS: usize = 16 << 20;

/// Runs `pass` with a byte map up to [`BYTE_MAP_VOXELS`], else with a bit map.
pub(super) fn with_shared_marks<R>(n_voxels: usize, pass: impl SharedMarksPass<R>) -> R {
    if n_voxels <= BYTE_MAP_VOXELS {
        pass.run::<Vec<AtomicU8>>()
    } else {
        pass.run::<SharedBits>()
    }
}

/// A byte per voxel. A mark stores only into a voxel not marked yet: most walks pass voxels that
/// others marked long before, and a store each time would pull the line away from the other
/// threads' caches.
impl SharedMarks for Vec<AtomicU8> {
    fn zeroed(n_voxels: usize) -> Self {
        (0..n_voxels).map(|_| AtomicU8::new(0)).collect()
    }

    #[inline]
    fn mark(&self, flat: usize) {
        let byte = &self[flat];
        if byte.load(Ordering::Relaxed) == 0 {
            byte.store(1, Ordering::Relaxed);
        }
    }

    #[inline]
    fn all_marked(&self, flats: Range<usize>) -> bool {
        self[flats].iter().all(|b| b.load(Ordering::Relaxed) != 0)
    }

    fn into_bytes(self, value: u8) -> Vec<u8> {
        self.into_par_iter()
            .map(|b| b.into_inner() * value)
            .collect()
    }
}

/// A bit per voxel: a mark reads its word first and only sets a bit not yet set.
pub(super) struct SharedBits {
    words: Vec<AtomicU64>,
    len: usize,
}

impl SharedMarks for SharedBits {
    fn zeroed(n_voxels: usize) -> Self {
        SharedBits {
            words: (0..n_voxels.div_ceil(64))
                .map(|_| AtomicU64::new(0))
                .collect(),
            len: n_voxels,
        }
    }

    #[inline]
    fn mark(&self, flat: usize) {
        let (word, bit) = (&self.words[flat / 64], 1u64 << (flat % 64));
        if word.load(Ordering::Relaxed) & bit == 0 {
            word.fetch_or(bit, Ordering::Relaxed);
        }
    }

    /// Word by word, each under the mask of the bits of `flats` it holds.
    #[inline]
    fn all_marked(&self, flats: Range<usize>) -> bool {
        if flats.is_empty() {
            return true;
        }
        let (first, last) = (flats.start / 64, (flats.end - 1) / 64);
        self.words[first..=last]
            .iter()
            .enumerate()
            .all(|(i, word)| {
                let low = if i == 0 { flats.start % 64 } else { 0 };
                let high = if first + i == last {
                    (flats.end - 1) % 64
                } else {
                    63
                };
                let mask = (u64::MAX >> (63 - high)) & (u64::MAX << low);
                word.load(Ordering::Relaxed) & mask == mask
            })
    }

    fn into_bytes(self, value: u8) -> Vec<u8> {
        let words = self.words.into_iter().map(AtomicU64::into_inner).collect();
        VoxelBits::from_words(words, self.len)
            .expect("a word per 64 voxels")
            .to_bytes(value)
    }
}
