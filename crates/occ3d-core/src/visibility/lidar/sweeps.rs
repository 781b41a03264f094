//! The sweeps of an aggregated cloud: runs of consecutive points with one origin. A sweep with
//! enough rays and its origin inside the grid gets a cover ([`super::cover`]); every other point
//! is walked in full.

use std::ops::Range;

use glam::Vec3;

use crate::grid::GridSpec;
use crate::raycast::VoxelPoint;

/// Sweeps with fewer rays walk in full: their cover would cost more than it saves.
const MIN_COVERED_RAYS: usize = 1024;

/// One covered sweep, or consecutive points walked in full.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(super) struct Sweep {
    pub points: Range<usize>,
    pub covered: bool,
}

/// The sweeps of `origins` in order, consecutive uncovered ones as one.
pub(super) fn sweeps(grid: &GridSpec, origins: &[Vec3]) -> Vec<Sweep> {
    let mut out: Vec<Sweep> = Vec::new();
    let mut start = 0;
    while start < origins.len() {
        let o = origins[start];
        let len = origins[start..].iter().take_while(|&&p| p == o).count();
        let covered =
            len >= MIN_COVERED_RAYS && VoxelPoint::of(grid, o.as_dvec3()).voxel(grid).is_some();
        match out.last_mut() {
            Some(last) if !last.covered && !covered => last.points.end += len,
            _ => out.push(Sweep {
                points: start..start + len,
                covered,
            }),
        }
        start += len;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_sweeps_inside_the_grid_are_covered_and_the_rest_walk_in_full() {
        let grid = GridSpec::OCC3D_NUSCENES;
        let runs = [
            (Vec3::new(0.0, 0.0, 1.8), 1500),
            (Vec3::new(0.5, 0.0, 1.8), 1024),
            (Vec3::new(9.0, 0.0, 1.8), 10),
            (Vec3::new(300.0, 0.0, 1.8), 2000),
            (Vec3::new(1.0, 0.0, 1.8), 1023),
            (Vec3::new(0.0, 0.0, 1.8), 3000),
        ];
        let origins: Vec<Vec3> = runs.iter().flat_map(|&(o, n)| vec![o; n]).collect();
        let sweep = |points: Range<usize>, covered| Sweep { points, covered };
        let want = [
            sweep(0..1500, true),
            sweep(1500..2524, true),
            // Short, outside the grid, short again: in full, as one.
            sweep(2524..5557, false),
            sweep(5557..8557, true),
        ];
        assert_eq!(sweeps(&grid, &origins), want);
    }
}
