//! The difference of two labels' semantics, voxel by voxel: added (free -> occupied), removed
//! (occupied -> free) and relabelled (occupied -> another class). One rule for the renderer's
//! diff layers, the region tool's preview counts and every other comparison.

/// How one voxel changed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VoxelChange {
    /// Free before, occupied now.
    Added,
    /// Occupied before, free now.
    Removed,
    /// Occupied before and now, another class.
    Relabelled,
}

/// How a voxel of class `before` changed to `after`; `None` when it did not (or stayed free).
pub fn classify(after: u8, before: u8, free: u8) -> Option<VoxelChange> {
    match (after != free, before != free) {
        (true, false) => Some(VoxelChange::Added),
        (false, true) => Some(VoxelChange::Removed),
        (true, true) if after != before => Some(VoxelChange::Relabelled),
        _ => None,
    }
}

/// Voxel counts of a difference.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DiffCounts {
    /// Free -> occupied.
    pub added: usize,
    /// Occupied -> free.
    pub removed: usize,
    /// Occupied -> another class.
    pub relabelled: usize,
}

impl DiffCounts {
    /// Counts the changes from `before` to `after` (same length).
    pub fn between(after: &[u8], before: &[u8], free: u8) -> DiffCounts {
        let mut c = DiffCounts::default();
        for (&a, &b) in after.iter().zip(before) {
            match classify(a, b, free) {
                Some(VoxelChange::Added) => c.added += 1,
                Some(VoxelChange::Removed) => c.removed += 1,
                Some(VoxelChange::Relabelled) => c.relabelled += 1,
                None => {}
            }
        }
        c
    }

    /// All changed voxels.
    pub fn total(&self) -> usize {
        self.added + self.removed + self.relabelled
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_pair_of_states_is_classified_by_hand() {
        let free = 17;
        assert_eq!(classify(3, free, free), Some(VoxelChange::Added));
        assert_eq!(classify(free, 3, free), Some(VoxelChange::Removed));
        assert_eq!(classify(4, 3, free), Some(VoxelChange::Relabelled));
        assert_eq!(classify(3, 3, free), None);
        assert_eq!(classify(free, free, free), None);
        let c = DiffCounts::between(
            &[3, free, 4, 3, free, 5],
            &[free, 3, 3, 3, free, free],
            free,
        );
        assert_eq!(
            c,
            DiffCounts {
                added: 2,
                removed: 1,
                relabelled: 1
            }
        );
        assert_eq!(c.total(), 4);
    }
}
