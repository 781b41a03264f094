//! The points' voxels and labels, counted: each entry is a `(flat << 8 | label)` key with a
//! count in its low bits, one entry per run of equal keys. Consecutive points of a sweep often
//! fall in one voxel with one label, so there are several times fewer entries than points to
//! sort. A voxel's label is then the label with the largest count; ties go to the lowest label.

/// The hit entries of some points, in their order.
pub(super) struct Hits {
    count_bits: u32,
    entries: Vec<u64>,
}

impl Hits {
    /// No hits yet, for a grid of `n_voxels`.
    pub(super) fn new(n_voxels: usize, capacity: usize) -> Hits {
        Hits {
            count_bits: count_bits(n_voxels),
            entries: Vec::with_capacity(capacity),
        }
    }

    /// Adds a point of class `label` in voxel `flat`.
    #[inline]
    pub(super) fn push(&mut self, flat: usize, label: u8) {
        let key = (flat as u64) << 8 | u64::from(label);
        let full = (1u64 << self.count_bits) - 1;
        if let Some(last) = self.entries.last_mut()
            && *last >> self.count_bits == key
            && *last & full < full
        {
            *last += 1;
        } else {
            self.entries.push(key << self.count_bits | 1);
        }
    }

    pub(super) fn into_entries(self) -> Vec<u64> {
        self.entries
    }
}

/// Calls `occupied(flat, label)` for each voxel holding points, in ascending order, with its
/// majority label, from the entries of all points (in any order; they are sorted here).
pub(super) fn for_each_occupied(
    n_voxels: usize,
    mut entries: Vec<u64>,
    mut occupied: impl FnMut(usize, u8),
) {
    use rayon::slice::ParallelSliceMut;
    entries.par_sort_unstable();
    let cb = count_bits(n_voxels);
    let count = |e: &u64| e & ((1u64 << cb) - 1);
    for voxel in entries.chunk_by(|a, b| a >> (cb + 8) == b >> (cb + 8)) {
        // Labels come in ascending order and only a strictly larger count replaces.
        let mut best = (0u64, 0u8);
        for same in voxel.chunk_by(|a, b| a >> cb == b >> cb) {
            let n: u64 = same.iter().map(count).sum();
            if n > best.0 {
                best = (n, (same[0] >> cb) as u8);
            }
        }
        occupied((voxel[0] >> (cb + 8)) as usize, best.1);
    }
}

/// Bits of an entry left for its count below a key of `n_voxels` voxels and 8 label bits. A grid
/// of 2^55 voxels or more leaves none, but its byte maps could never be allocated.
fn count_bits(n_voxels: usize) -> u32 {
    let key_bits = usize::BITS - n_voxels.saturating_sub(1).leading_zeros() + 8;
    64u32.saturating_sub(key_bits).max(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn occupied(n_voxels: usize, points: &[(usize, u8)]) -> Vec<(usize, u8)> {
        let mut hits = Hits::new(n_voxels, 0);
        for &(flat, label) in points {
            hits.push(flat, label);
        }
        let mut out = Vec::new();
        for_each_occupied(n_voxels, hits.into_entries(), |f, l| out.push((f, l)));
        out
    }

    #[test]
    fn counted_entries_give_the_majority_label_ties_to_the_lowest() {
        // Voxel 5: 3 x label 2 in two runs, 3 x label 1 -> a tie, 1 wins; voxel 9: 4 x 7, 2 x 3.
        let points = [(5, 2), (5, 2), (9, 7), (5, 1), (5, 1), (5, 1), (5, 2)];
        let more = [(9, 7), (9, 3), (9, 7), (9, 3), (9, 7)];
        let all: Vec<_> = points.iter().chain(&more).copied().collect();
        assert_eq!(occupied(10, &all), [(5, 1), (9, 7)]);
    }

    #[test]
    fn a_full_count_starts_a_new_entry() {
        // 2^40 voxels leave 16 bits of count: 70,000 points of one key need two entries.
        let n = 1usize << 40;
        let mut hits = Hits::new(n, 0);
        for _ in 0..70_000 {
            hits.push(n - 1, 3);
        }
        hits.push(n - 1, 4);
        assert_eq!(hits.entries.len(), 3);
        let mut out = Vec::new();
        for_each_occupied(n, hits.into_entries(), |f, l| out.push((f, l)));
        assert_eq!(out, [(n - 1, 3)]);
    }

    #[test]
    fn key_and_count_fill_the_entry_exactly() {
        for (n, key_bits) in [
            (1, 8),
            (2, 9),
            (256, 16),
            (257, 17),
            (640_000, 28),
            (1 << 40, 48),
        ] {
            assert_eq!(count_bits(n), 64 - key_bits, "{n} voxels");
        }
    }
}
