//! Measuring in a label: the distance between two points (with its horizontal and vertical
//! parts), and the height of a voxel above the ground under it: the top of the highest voxel of
//! a flat class ([`FLAT_CLASSES`]) below it in its column or, where its column has none, in the
//! nearest column that has, within [`GROUND_SEARCH_VOXELS`].

use glam::DVec3;

use crate::label::OccLabel;
use crate::taxonomy::FLAT_CLASSES;

/// How far around a voxel's column the ground is looked for, in voxels.
pub const GROUND_SEARCH_VOXELS: usize = 10;

/// A distance and its parts, metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Distance {
    /// Straight.
    pub total: f64,
    /// In the x-y plane.
    pub horizontal: f64,
    /// Along z (signed: `b` above `a` is positive).
    pub vertical: f64,
}

/// From `a` to `b`.
pub fn distance(a: DVec3, b: DVec3) -> Distance {
    let d = b - a;
    Distance {
        total: d.length(),
        horizontal: d.truncate().length(),
        vertical: d.z,
    }
}

/// A voxel's height above the ground.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Height {
    /// From the ground's top to the voxel's bottom, metres (0 for a ground voxel).
    pub metres: f64,
    /// The ground voxel's class.
    pub ground: &'static str,
    /// How far (horizontally, metres) the ground column is from the voxel's.
    pub beside: f64,
}

/// The height of voxel `ijk` of `label` above the ground; `None` when no column within
/// [`GROUND_SEARCH_VOXELS`] has a flat voxel below it.
pub fn height_above_ground(label: &OccLabel, ijk: [usize; 3]) -> Option<Height> {
    let tax = label.taxonomy();
    let is_flat: Vec<bool> = tax
        .classes
        .iter()
        .map(|c| FLAT_CLASSES.contains(&c.name))
        .collect();
    let grid = &label.grid;
    let sem = label.semantics.as_slice();
    let class_of = |i: usize, j: usize, k: usize| sem[grid.flat([i, j, k])];
    let own = class_of(ijk[0], ijk[1], ijk[2]);
    if is_flat.get(own as usize).copied().unwrap_or(false) {
        return Some(Height {
            metres: 0.0,
            ground: tax.name(own),
            beside: 0.0,
        });
    }
    let top_below = |i: usize, j: usize| {
        (0..ijk[2]).rev().find(|&k| {
            is_flat
                .get(class_of(i, j, k) as usize)
                .copied()
                .unwrap_or(false)
        })
    };
    let [nx, ny, _] = grid.dims;
    let (vx, vy) = (grid.voxel_size[0], grid.voxel_size[1]);
    let r = GROUND_SEARCH_VOXELS as i64;
    let mut best: Option<(f64, usize, usize, usize)> = None;
    for di in -r..=r {
        for dj in -r..=r {
            let (i, j) = (ijk[0] as i64 + di, ijk[1] as i64 + dj);
            if i < 0 || j < 0 || i >= nx as i64 || j >= ny as i64 || di * di + dj * dj > r * r {
                continue;
            }
            let (i, j) = (i as usize, j as usize);
            let away = (di as f64 * vx).hypot(dj as f64 * vy);
            if best.is_some_and(|b| b.0 <= away) {
                continue;
            }
            if let Some(k) = top_below(i, j) {
                best = Some((away, i, j, k));
            }
        }
    }
    let (beside, i, j, k) = best?;
    let vz = grid.voxel_size[2];
    Some(Height {
        metres: (ijk[2] - k - 1) as f64 * vz,
        ground: tax.name(class_of(i, j, k)),
        beside,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::{Dense3, GridSpec};
    use crate::label::Flavour;

    /// A 5 x 5 x 10 grid of 0.4 m voxels, free but for a road voxel at (0, 0, 1) and a car
    /// column at (4, 4, 3..=5).
    fn label() -> OccLabel {
        let grid = GridSpec {
            min: [0.0, 0.0, -1.0],
            voxel_size: [0.4; 3],
            dims: [5, 5, 10],
        };
        let mut l = OccLabel::empty(grid, Flavour::Nuscenes);
        let mut sem = Dense3::filled(grid.dims, 17u8);
        sem.as_mut_slice()[grid.flat([0, 0, 1])] = 11;
        for k in 3..=5 {
            sem.as_mut_slice()[grid.flat([4, 4, k])] = 4;
        }
        l.semantics = sem;
        l
    }

    #[test]
    fn the_height_is_measured_from_the_nearest_ground_column_below() {
        let l = label();
        // Voxel (4, 4, 5): its column has no ground; the nearest is (0, 0), 4 * 0.4 * sqrt 2
        // away, whose top is k = 1: from z = -1 + 2 * 0.4 to the voxel's bottom -1 + 5 * 0.4.
        let h = height_above_ground(&l, [4, 4, 5]).unwrap();
        assert!((h.metres - 1.2).abs() < 1e-9, "{h:?}");
        assert_eq!(h.ground, "driveable_surface");
        assert!((h.beside - 1.6 * 2f64.sqrt()).abs() < 1e-9);
        // The road voxel is the ground; a voxel below the road's height has none.
        assert_eq!(height_above_ground(&l, [0, 0, 1]).unwrap().metres, 0.0);
        assert_eq!(height_above_ground(&l, [4, 4, 1]), None);
    }

    #[test]
    fn a_distance_and_its_parts() {
        let d = distance(DVec3::new(1.0, 2.0, 0.0), DVec3::new(4.0, 6.0, -12.0));
        assert_eq!((d.total, d.horizontal, d.vertical), (13.0, 5.0, -12.0));
    }
}
