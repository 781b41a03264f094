//! The exact label of a keyframe: semantics from the true geometry ([`super::truth`]), and masks
//! from the true lines of sight: the ideal (noise-free) rays of the sweeps around the keyframe,
//! cast from their sensor origins into the keyframe's geometry, and the cameras' pixel rays.
//! The nuScenes and Waymo scenes differ only in their rig, taxonomy and class mapping. The exact
//! flow of a keyframe ([`exact_flow`]) is each annotated object's own velocity on its voxels.

use glam::DVec3;

use super::bvh::{Bvh, Part};
use super::truth;
use super::world::World;
use occ3d_core::error::Result;
use occ3d_core::geometry::{PinholeCamera, Pose};
use occ3d_core::grid::GridSpec;
use occ3d_core::label::{Flavour, OccLabel};
use occ3d_core::visibility::{
    CameraVisibilityOptions, LidarRays, LidarVisibilityOptions, camera_mask, camera_observed,
    lidar_visibility,
};

/// The sensors that see a keyframe and how its classes are named.
pub(super) struct TruthRig<'a> {
    /// Label flavour (taxonomy and file keys).
    pub flavour: Flavour,
    /// The class of a part in the flavour's taxonomy.
    pub class_of: &'a dyn Fn(&Part) -> u8,
    /// The cameras, in the ego frame.
    pub cameras: &'a [PinholeCamera],
    /// Sensor -> street poses of the sweeps whose rays define the LiDAR mask.
    pub sensors: Vec<Pose>,
    /// Sensor-frame directions of one sweep's rays.
    pub directions: &'a [DVec3],
    /// The LiDAR's range, m.
    pub max_range: f64,
}

/// The exact label on `grid` of `world` at `time`, seen by `rig`.
pub(super) fn exact_label(
    world: &World,
    time: f64,
    grid: GridSpec,
    rig: &TruthRig,
) -> Result<OccLabel> {
    let taxonomy = rig.flavour.taxonomy();
    let street_to_ego = world.ego.pose(time).inverse();
    let parts = world.parts_at(time);
    let ego_object = world.objects.len() as u32;
    let in_ego: Vec<Part> = parts
        .iter()
        .map(|p| Part {
            shape: p.shape.transformed(&street_to_ego),
            ..*p
        })
        .collect();
    let semantics = truth::voxelize(&grid, &in_ego, ego_object, taxonomy, rig.class_of);
    let bvh = Bvh::new(parts);
    let (mut points, mut origins, mut labels) = (Vec::new(), Vec::new(), Vec::new());
    for sensor in &rig.sensors {
        let origin = street_to_ego.transform_point(sensor.translation).as_vec3();
        for &dir in rig.directions {
            let d = sensor.transform_vector(dir);
            let (end, label) = match bvh.cast(sensor.translation, d, rig.max_range) {
                Some(h) if bvh.parts()[h.part].object == ego_object => continue,
                Some(h) => (
                    sensor.translation + d * h.hit.t,
                    (rig.class_of)(&bvh.parts()[h.part]),
                ),
                None => (sensor.translation + d * rig.max_range, 0),
            };
            // Nudge hits just inside the surface so they fall in the voxel of the solid.
            let end = street_to_ego.transform_point(end + d * 1e-4);
            points.push(end.as_vec3());
            origins.push(origin);
            labels.push(label);
        }
    }
    let rays = LidarRays {
        points: &points,
        origins: &origins,
        labels: &labels,
    };
    let options = LidarVisibilityOptions {
        rays_of_points_outside_grid: true,
    };
    let mask_lidar = lidar_visibility(&grid, taxonomy, rays, options)?.mask();
    let free = taxonomy.free_id();
    let occupancy = semantics.map(|s| u8::from(s != free));
    let observed = camera_observed(
        &grid,
        &occupancy,
        rig.cameras,
        CameraVisibilityOptions::default(),
    )?;
    let mask_camera = camera_mask(&observed, &mask_lidar)?;
    Ok(OccLabel {
        mask_lidar,
        mask_camera,
        semantics,
        ..OccLabel::empty(grid, rig.flavour)
    })
}

/// The exact flow of `label` (of `world` at `time`): every occupied voxel of a box-annotated
/// class whose centre lies in an annotated object's box at `time`, grown by half a voxel (the
/// first such object), gets that object's velocity, which is constant and without rotation;
/// `[vx, vy]` in m/s in the ego frame, C order. Other voxels get zero.
pub(super) fn exact_flow(world: &World, time: f64, label: &OccLabel) -> Vec<[f32; 2]> {
    let grid = &label.grid;
    let ego = world.ego.pose(time);
    let street_to_ego = ego.inverse();
    let boxes: Vec<_> = world
        .objects
        .iter()
        .filter_map(|o| {
            let (annotation, pose) = o.box_at(time)?;
            Some((
                annotation,
                pose.inverse(),
                street_to_ego.transform_vector(o.velocity),
            ))
        })
        .collect();
    let margin = grid.voxel_size.iter().copied().fold(0.0, f64::max) / 2.0;
    let grown = |size: [f64; 3]| size.map(|s| s + 2.0 * margin);
    let unboxed_static = label.taxonomy().unboxed_static_table();
    let mut flow = vec![[0.0f32; 2]; grid.len()];
    for (f, &class) in label.semantics.as_slice().iter().enumerate() {
        if unboxed_static[class as usize] {
            continue;
        }
        let p = ego.transform_point(grid.voxel_center(grid.unflat(f)));
        let inside = boxes.iter().find(|(a, to_box, _)| {
            let local = to_box.transform_point(p);
            super::world::Annotation {
                size: grown(a.size),
                ..*a
            }
            .contains_local(local)
        });
        if let Some((_, _, v)) = inside {
            flow[f] = [v.x as f32, v.y as f32];
        }
    }
    flow
}
