//! Stage 2b, trails of unboxed movers: the static aggregation takes every sweep's points where
//! they were measured, so an object that moves without a box to follow it (a car the annotators
//! missed) leaves a trail of its points along its path. A point of another sweep that KNN labels
//! with a class that moves (a box-annotated class: vehicles, people, cycles, cones, barriers)
//! is dropped where the keyframe's own sweep saw through its voxel, or hit none of the 26
//! around it (the object was there only while out of that sweep's sight): the object has
//! left. Points outside the grid, where that sweep's view is not known, stay. A part of a parked object outside its box (an
//! excavator's arm) stands where the keyframe sweep meets it, and stays.

use glam::Vec3;

use super::aggregate::{Cloud, Source};
use super::register::AROUND;
use super::split::UNLABELLED;
use crate::error::Result;
use crate::grid::GridSpec;
use crate::taxonomy::Taxonomy;
use crate::visibility::{LidarRays, LidarVisibilityOptions, VoxelState, lidar_visibility};

/// Drops the trail points of the static `cloud` (its points so far are all static); returns how
/// many.
pub fn drop_trails(cloud: &mut Cloud, grid: &GridSpec, taxonomy: &Taxonomy) -> Result<usize> {
    let moves = taxonomy.unboxed_static_table().map(|stays| !stays);
    let of_other_sweeps_moving = |i: usize| {
        let label = cloud.labels[i];
        cloud.sources[i] == Source::Static && label != UNLABELLED && moves[label as usize]
    };
    if !(0..cloud.len()).any(of_other_sweeps_moving) {
        return Ok(0);
    }
    let own: Vec<usize> = (0..cloud.len())
        .filter(|&i| cloud.sources[i] == Source::StaticCurrent)
        .collect();
    let points: Vec<Vec3> = own.iter().map(|&i| cloud.points[i]).collect();
    let origins: Vec<Vec3> = own.iter().map(|&i| cloud.origins[i]).collect();
    // The classes do not matter here, only what the rays cross.
    let labels = vec![0u8; own.len()];
    let seen = lidar_visibility(
        grid,
        taxonomy,
        LidarRays {
            points: &points,
            origins: &origins,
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
    let trail: Vec<bool> = (0..cloud.len())
        .map(|i| of_other_sweeps_moving(i) && left(cloud.points[i]))
        .collect();
    let dropped = trail.iter().filter(|&&t| t).count();
    cloud.retain(|i| !trail[i]);
    Ok(dropped)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::taxonomy::OCC3D_NUSCENES;

    fn cloud(points: &[(Vec3, u8, Source)]) -> Cloud {
        Cloud {
            points: points.iter().map(|p| p.0).collect(),
            origins: vec![Vec3::new(0.2, 0.2, 0.2); points.len()],
            labels: points.iter().map(|p| p.1).collect(),
            sources: points.iter().map(|p| p.2).collect(),
            sweeps: points
                .iter()
                .map(|p| (p.2 == Source::Static) as u32)
                .collect(),
        }
    }

    #[test]
    fn a_mover_s_points_are_dropped_where_the_keyframe_sweep_saw_it_gone() {
        // A row of 0.4 m voxels along x; the keyframe sweep's ray from voxel 0 hits a wall in
        // voxel 6, passing voxels 1 to 5.
        let grid = GridSpec::from_range([0.0, 0.0, 0.0, 8.0, 2.0, 0.4], [0.4; 3]).unwrap();
        let (car, wall) = (4, 15);
        let at = |x: f32, y: f32| Vec3::new(x, y, 0.2);
        let mut c = cloud(&[
            (at(2.6, 0.2), wall, Source::StaticCurrent),
            // Car points of other sweeps: seen through (voxels 3 and 5, the latter next to the
            // hit), beside the wall (voxel 7: the excavator's arm), and at y = 1.8, where the
            // keyframe sweep hit nothing near.
            (at(1.4, 0.2), car, Source::Static),
            (at(2.2, 0.2), car, Source::Static),
            (at(3.0, 0.2), car, Source::Static),
            (at(1.4, 1.8), car, Source::Static),
            // A wall point seen through stays (walls do not move), as does a car point of the
            // keyframe's own sweep, and one outside the grid.
            (at(1.8, 0.2), wall, Source::Static),
            (at(2.7, 0.3), car, Source::StaticCurrent),
            (at(9.0, 0.2), car, Source::Static),
        ]);
        let dropped = drop_trails(&mut c, &grid, &OCC3D_NUSCENES).unwrap();
        assert_eq!(dropped, 3);
        let kept: Vec<(Vec3, u8)> = c.points.iter().copied().zip(c.labels.clone()).collect();
        assert_eq!(
            kept,
            vec![
                (at(2.6, 0.2), wall),
                (at(3.0, 0.2), car),
                (at(1.8, 0.2), wall),
                (at(2.7, 0.3), car),
                (at(9.0, 0.2), car)
            ]
        );
    }
}
