//! Stage 2b, trails of unboxed movers: the static aggregation takes every sweep's points where
//! they were measured, so an object that moves without a box to follow it (a car the annotators
//! missed) leaves a trail of its points along its path. A point of another sweep that KNN labels
//! with a class that moves (a box-annotated class: vehicles, people, cycles, cones, barriers)
//! is dropped where the keyframe's own sweep saw through its voxel, or hit none of the 26
//! around it (the object was there only while out of that sweep's sight): the object has
//! left. Points outside the grid, where that sweep's view is not known, stay. A part of a
//! parked object outside its box (an excavator's arm) stands where the keyframe sweep meets
//! it, and stays.

use glam::Vec3;

use super::register::AROUND;
use super::split::UNLABELLED;
use crate::error::Result;
use crate::grid::GridSpec;
use crate::taxonomy::Taxonomy;
use crate::visibility::{LidarRays, LidarVisibilityOptions, VoxelState, lidar_visibility};

/// The static points of a keyframe's window, labelled: where each lies, its class, and whether
/// another sweep than the keyframe's measured it; and the keyframe sweep's own rays.
pub struct StaticPoints<'a> {
    /// Positions, keyframe ego frame.
    pub points: &'a [Vec3],
    /// Classes (or [`UNLABELLED`]).
    pub labels: &'a [u8],
    /// Measured by another sweep of the window.
    pub other_sweep: &'a [bool],
    /// The keyframe sweep's returns and their sensor origins.
    pub own: (&'a [Vec3], &'a [Vec3]),
}

/// Which of the static points are trail points.
pub fn trail_points(
    s: &StaticPoints<'_>,
    grid: &GridSpec,
    taxonomy: &Taxonomy,
) -> Result<Vec<bool>> {
    let moves = taxonomy.unboxed_static_table().map(|stays| !stays);
    let of_other_sweeps_moving = |i: usize| {
        let label = s.labels[i];
        s.other_sweep[i] && label != UNLABELLED && moves[label as usize]
    };
    if !(0..s.points.len()).any(of_other_sweeps_moving) {
        return Ok(vec![false; s.points.len()]);
    }
    // The classes do not matter here, only what the rays cross.
    let labels = vec![0u8; s.own.0.len()];
    let seen = lidar_visibility(
        grid,
        taxonomy,
        LidarRays {
            points: s.own.0,
            origins: s.own.1,
            labels: &labels,
        },
        LidarVisibilityOptions {
            rays_of_points_outside_grid: true,
        },
    )?;
    let state = seen.state.as_slice();
    let is = |ijk: [usize; 3], what: VoxelState| state[grid.flat(ijk)] == what as u8;
    // Outside the grid the keyframe sweep's view is not known: such points stay.
    let left = |p: Vec3| {
        grid.voxel_of(p.as_dvec3()).is_some_and(|ijk| {
            let c = ijk.map(|v| v as i64);
            let hit_near = AROUND.iter().any(|&(dx, dy, dz)| {
                let n = [c[0] + dx as i64, c[1] + dy as i64, c[2] + dz as i64];
                grid.contains(n) && is(n.map(|v| v as usize), VoxelState::Occupied)
            });
            is(ijk, VoxelState::Free) || !hit_near
        })
    };
    Ok((0..s.points.len())
        .map(|i| of_other_sweeps_moving(i) && left(s.points[i]))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::taxonomy::OCC3D_NUSCENES;

    /// Whether each of `points` (position, class, measured by another sweep) is a trail point;
    /// the keyframe sweep's returns are `own`, cast from (0.2, 0.2, 0.2).
    fn trails(points: &[(Vec3, u8, bool)], own: &[Vec3]) -> Vec<bool> {
        let grid = GridSpec::from_range([0.0, 0.0, 0.0, 8.0, 2.0, 0.4], [0.4; 3]).unwrap();
        let p: Vec<Vec3> = points.iter().map(|p| p.0).collect();
        let labels: Vec<u8> = points.iter().map(|p| p.1).collect();
        let other: Vec<bool> = points.iter().map(|p| p.2).collect();
        let origins = vec![Vec3::new(0.2, 0.2, 0.2); own.len()];
        let s = StaticPoints {
            points: &p,
            labels: &labels,
            other_sweep: &other,
            own: (own, &origins),
        };
        trail_points(&s, &grid, &OCC3D_NUSCENES).unwrap()
    }

    #[test]
    fn a_mover_s_points_are_dropped_where_the_keyframe_sweep_saw_it_gone() {
        // A row of 0.4 m voxels along x; the keyframe sweep's rays from voxel 0 hit a wall and a
        // car in voxel 6, passing voxels 1 to 5.
        let (car, wall) = (4, 15);
        let at = |x: f32, y: f32| Vec3::new(x, y, 0.2);
        let own = [at(2.6, 0.2), at(2.7, 0.3)];
        let points = [
            (own[0], wall, false),
            // Car points of other sweeps: seen through (voxels 3 and 5, the latter next to the
            // hit), beside the wall (voxel 7: the excavator's arm), and at y = 1.8, where the
            // keyframe sweep hit nothing near.
            (at(1.4, 0.2), car, true),
            (at(2.2, 0.2), car, true),
            (at(3.0, 0.2), car, true),
            (at(1.4, 1.8), car, true),
            // A wall point seen through stays (walls do not move), as do a car point of the
            // keyframe's own sweep, one outside the grid and an unlabelled one.
            (at(1.8, 0.2), wall, true),
            (own[1], car, false),
            (at(9.0, 0.2), car, true),
            (at(1.0, 0.2), UNLABELLED, true),
        ];
        let flags = trails(&points, &own);
        let want = [false, true, true, false, true, false, false, false, false];
        assert_eq!(flags, want);
    }
}
