//! The paint and erase brush's voxel selection: a ball (or, piercing, a vertical cylinder) of
//! voxels around the one under the cursor, less free voxels, protected classes and, on request,
//! voxels no camera observes.

use crate::grid::GridSpec;
use crate::label::OccLabel;

/// Which voxels a brush stroke touches.
#[derive(Clone, Debug, PartialEq)]
pub struct BrushShape {
    /// Radius in voxels (0: the voxel itself).
    pub radius: u32,
    /// Every depth of the column instead of a ball around the surface voxel.
    pub pierce: bool,
    /// Classes never touched, indexed by class id.
    pub protect: [bool; 256],
    /// Only voxels with `mask_camera` set.
    pub camera_visible_only: bool,
}

impl Default for BrushShape {
    fn default() -> Self {
        BrushShape {
            radius: 1,
            pierce: false,
            protect: [false; 256],
            camera_visible_only: false,
        }
    }
}

impl BrushShape {
    /// Flat indices (C order) of the occupied voxels the brush covers around `center`.
    pub fn voxels(&self, label: &OccLabel, center: [usize; 3]) -> Vec<u32> {
        let grid: &GridSpec = &label.grid;
        let free = label.taxonomy().free_id();
        let sem = label.semantics.as_slice();
        let camera = label.mask_camera.as_slice();
        let r = self.radius as i64;
        let c = center.map(|v| v as i64);
        let (k_lo, k_hi) = if self.pierce {
            (0, grid.dims[2] as i64 - 1)
        } else {
            (c[2] - r, c[2] + r)
        };
        let mut out = Vec::new();
        for i in c[0] - r..=c[0] + r {
            for j in c[1] - r..=c[1] + r {
                for k in k_lo..=k_hi {
                    let dk = if self.pierce { 0 } else { k - c[2] };
                    let (di, dj) = (i - c[0], j - c[1]);
                    if di * di + dj * dj + dk * dk > r * r || !grid.contains([i, j, k]) {
                        continue;
                    }
                    let f = grid.flat([i as usize, j as usize, k as usize]);
                    let s = sem[f];
                    let visible = !self.camera_visible_only || camera[f] != 0;
                    if s != free && !self.protect[s as usize] && visible {
                        out.push(f as u32);
                    }
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::label::Flavour;

    fn label() -> OccLabel {
        let mut l = OccLabel::empty(GridSpec::OCC3D_NUSCENES, Flavour::Nuscenes);
        l.semantics.as_mut_slice().fill(11);
        l
    }

    /// Brute force: every voxel of the grid tested against the ball.
    fn reference(shape: &BrushShape, label: &OccLabel, c: [usize; 3]) -> Vec<u32> {
        let free = label.taxonomy().free_id();
        (0..label.grid.len())
            .filter(|&f| {
                let [i, j, k] = label.grid.unflat(f).map(|v| v as i64);
                let [ci, cj, ck] = c.map(|v| v as i64);
                let dk = if shape.pierce { 0 } else { k - ck };
                let r = shape.radius as i64;
                let s = label.semantics.as_slice()[f];
                (i - ci).pow(2) + (j - cj).pow(2) + dk * dk <= r * r
                    && s != free
                    && !shape.protect[s as usize]
                    && (!shape.camera_visible_only || label.mask_camera.as_slice()[f] != 0)
            })
            .map(|f| f as u32)
            .collect()
    }

    #[test]
    fn ball_and_column_match_a_brute_force_scan_at_the_grid_edges() {
        let mut l = label();
        l.semantics.as_mut_slice()[l.grid.flat([1, 1, 1])] = 3;
        l.mask_camera.as_mut_slice()[l.grid.flat([0, 0, 0])] = 1;
        let mut shape = BrushShape {
            radius: 2,
            ..Default::default()
        };
        for c in [[0, 0, 0], [1, 1, 1], [199, 100, 15], [100, 199, 8]] {
            shape.pierce = false;
            assert_eq!(shape.voxels(&l, c), reference(&shape, &l, c));
            shape.pierce = true;
            assert_eq!(shape.voxels(&l, c), reference(&shape, &l, c));
        }
        // A radius-1 ball in the open has 7 voxels; the corner voxel keeps 4 of them.
        shape.radius = 1;
        shape.pierce = false;
        assert_eq!(shape.voxels(&l, [100, 100, 8]).len(), 7);
        assert_eq!(shape.voxels(&l, [0, 0, 0]).len(), 4);
        shape.protect[3] = true;
        assert!(
            !shape
                .voxels(&l, [1, 1, 1])
                .contains(&(l.grid.flat([1, 1, 1]) as u32))
        );
        shape.camera_visible_only = true;
        assert_eq!(shape.voxels(&l, [0, 0, 0]), vec![0]);
    }
}
