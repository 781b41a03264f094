//! A box of voxels given by inclusive index corners: the region of the region tool, of
//! `ReplaceRegion` and of splitting an instance.

use crate::grid::GridSpec;

/// Voxels `min..=max` on every axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VoxelBox {
    /// Lower corner (inclusive).
    pub min: [usize; 3],
    /// Upper corner (inclusive).
    pub max: [usize; 3],
}

impl VoxelBox {
    /// Whether the corners are ordered and inside a grid of `dims`.
    pub fn fits(&self, dims: [usize; 3]) -> bool {
        (0..3).all(|a| self.min[a] <= self.max[a] && self.max[a] < dims[a])
    }

    /// Its voxels' outer faces on `grid`, metres: the low corner and the high one.
    pub fn faces(&self, grid: &GridSpec) -> (glam::DVec3, glam::DVec3) {
        let edge = |a: usize, i: usize| grid.min[a] + i as f64 * grid.voxel_size[a];
        (
            glam::DVec3::from_array(std::array::from_fn(|a| edge(a, self.min[a]))),
            glam::DVec3::from_array(std::array::from_fn(|a| edge(a, self.max[a] + 1))),
        )
    }

    /// Whether voxel `ijk` is inside.
    pub fn contains(&self, ijk: [usize; 3]) -> bool {
        (0..3).all(|a| (self.min[a]..=self.max[a]).contains(&ijk[a]))
    }

    /// Number of voxels.
    pub fn len(&self) -> usize {
        (0..3).map(|a| self.max[a] + 1 - self.min[a]).product()
    }

    /// Whether the box holds no voxel (never, for ordered corners).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Flat indices of its voxels on `grid`, in C order (the order of `ReplaceRegion` arrays).
    pub fn flats(&self, grid: &GridSpec) -> Vec<usize> {
        let mut out = Vec::with_capacity(self.len());
        for i in self.min[0]..=self.max[0] {
            for j in self.min[1]..=self.max[1] {
                for k in self.min[2]..=self.max[2] {
                    out.push(grid.flat([i, j, k]));
                }
            }
        }
        out
    }
}
