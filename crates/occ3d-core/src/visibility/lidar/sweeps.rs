//! The sweeps of an aggregated cloud: runs of consecutive points with one origin. A sweep with
//! enough rays and its origin inside the grid gets a cover ([`super::cover`]); every other point
//! is walked in full.

use std::ops::Range;

use glam::Vec3;
use rayon::prelude::*;

use crate::grid::GridSpec;
use crate::par_scan::SCAN_CHUNK;
use crate::raycast::VoxelPoint;

/// Sweeps with fewer rays walk in full: their cover would cost more than it saves.
pub(super) const MIN_COVERED_RAYS: usize = 1024;

/// One covered sweep, or consecutive points walked in full.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(super) struct Sweep {
    pub points: Range<usize>,
    pub covered: bool,
}

/// The sweeps of `origins` in order, consecutive uncovered ones as one. The points where the
/// origin changes are found in parallel: the scan reads every origin.
pub(super) fn sweeps(grid: &GridSpec, origins: &[Vec3]) -> Vec<Sweep> {
    let changes: Vec<usize> = (1..origins.len().max(1))
        .step_by(SCAN_CHUNK)
        .collect::<Vec<_>>()
        .into_par_iter()
        .flat_map_iter(|from| {
            let to = (from + SCAN_CHUNK).min(origins.len());
            (from..to).filter(|&i| origins[i] != origins[i - 1])
        })
        .collect();
    let starts = std::iter::once(0).chain(changes.iter().copied());
    let ends = changes
        .iter()
        .copied()
        .chain(std::iter::once(origins.len()));
    let mut out: Vec<Sweep> = Vec::new();
    for (start, end) in starts.zip(ends).filter(|(s, e)| s < e) {
        let o = origins[start];
        let covered = end - start >= MIN_COVERED_RAYS
            && VoxelPoint::of(grid, o.as_dvec3()).voxel(grid).is_some();
        match out.last_mut() {
            Some(last) if !last.covered && !covered => last.points.end = end,
            _ => out.push(Sweep {
                points: start..end,
                covered,
            }),
        }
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
        assert_eq!(sweeps(&grid, &[]), []);
    }

    #[test]
    fn runs_that_cross_the_scan_chunks_are_found_whole() {
        let grid = GridSpec::OCC3D_NUSCENES;
        // Origins that change just before, at and after chunk boundaries, and runs over several.
        let changes = [
            5,
            SCAN_CHUNK - 1,
            SCAN_CHUNK,
            SCAN_CHUNK + 1,
            3 * SCAN_CHUNK + 7,
        ];
        let n = 4 * SCAN_CHUNK + 3;
        let origins: Vec<Vec3> = (0..n)
            .map(|i| Vec3::new(changes.iter().filter(|&&c| c <= i).count() as f32, 0.0, 1.8))
            .collect();
        let got = sweeps(&grid, &origins);
        // The runs of 5, 1 and 1 rays are walked in full, the two short ones as one.
        let want = [
            (0..5, false),
            (5..SCAN_CHUNK - 1, true),
            (SCAN_CHUNK - 1..SCAN_CHUNK + 1, false),
            (SCAN_CHUNK + 1..3 * SCAN_CHUNK + 7, true),
            (3 * SCAN_CHUNK + 7..n, true),
        ];
        let got: Vec<_> = got.into_iter().map(|s| (s.points, s.covered)).collect();
        assert_eq!(got, want);
    }
}
