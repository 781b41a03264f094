//! Stage 10, flow labels (`flow.enabled`): every occupied voxel of a box-annotated class whose
//! centre lies in one of the keyframe's boxes (grown by half a voxel) gets that box's rigid-body
//! velocity at the voxel centre; every other voxel gets zero. The velocity is the motion of the
//! voxel's point fixed in the box between the instance's annotations before and after the
//! keyframe (a central difference; one-sided at either end of its track, none beyond
//! `flow.max_time_diff_s`), as the nuScenes devkit's `box_velocity` takes it for the centre. It
//! is the object's own velocity over the ground (not relative to the ego), in m/s, expressed in
//! the ego frame, `[vx, vy]`: the layout of OpenOcc v2's `flow`.

use glam::{DMat3, DVec3};

use super::config::FlowConfig;
use super::split::Instance;
use crate::geometry::Pose;
use crate::grid::{Dense3, GridSpec};
use crate::scene::Box3;
use crate::taxonomy::Taxonomy;

/// One box of the keyframe with the velocity field of its object: `v(p) = spin (p - c) + drift`
/// in the global frame.
struct MovingBox<'a> {
    annotation: &'a Box3,
    spin: DMat3,
    drift: DVec3,
}

/// The annotation of `instance` at `time` (microseconds) and its velocity field, when the
/// instance is annotated then.
fn moving_box<'a>(instance: &'a Instance, time: u64, config: &FlowConfig) -> Option<MovingBox<'a>> {
    let at = instance.track.iter().position(|(t, _)| *t == time)?;
    let annotation = &instance.track[at].1;
    let first = &instance.track[at.saturating_sub(1)];
    let last = &instance.track[(at + 1).min(instance.track.len() - 1)];
    let central = at > 0 && at + 1 < instance.track.len();
    let limit = config.max_time_diff_s * if central { 2.0 } else { 1.0 };
    let dt = (last.0 - first.0) as f64 * 1e-6;
    if dt <= 0.0 || dt > limit {
        return Some(MovingBox {
            annotation,
            spin: DMat3::ZERO,
            drift: DVec3::ZERO,
        });
    }
    // A point fixed in the box is at B_first B_now^-1 p before and B_last B_now^-1 p after.
    let now_inv = DMat3::from_quat(annotation.rotation).transpose();
    let (ra, rb) = (
        DMat3::from_quat(first.1.rotation),
        DMat3::from_quat(last.1.rotation),
    );
    Some(MovingBox {
        annotation,
        spin: (rb - ra) * now_inv * (1.0 / dt),
        drift: (last.1.center - first.1.center) / dt,
    })
}

/// The flow of every voxel of `semantics` (the keyframe at `time`, whose ego frame is placed by
/// `ego_to_global`), C order.
pub fn box_flow(
    grid: &GridSpec,
    taxonomy: &Taxonomy,
    semantics: &Dense3<u8>,
    instances: &[Instance],
    (time, ego_to_global): (u64, &Pose),
    config: &FlowConfig,
) -> Vec<[f32; 2]> {
    let boxes: Vec<MovingBox> = instances
        .iter()
        .filter_map(|i| moving_box(i, time, config))
        .collect();
    let margin = grid.voxel_size.iter().copied().fold(0.0, f64::max) / 2.0;
    let global_to_ego = ego_to_global.inverse();
    let unboxed_static = taxonomy.unboxed_static_table();
    let mut flow = vec![[0.0f32; 2]; grid.len()];
    for (f, &class) in semantics.as_slice().iter().enumerate() {
        if unboxed_static[class as usize] {
            continue;
        }
        let p = ego_to_global.transform_point(grid.voxel_center(grid.unflat(f)));
        if let Some(b) = boxes.iter().find(|b| b.annotation.contains(p, margin)) {
            let v = b.spin * (p - b.annotation.center) + b.drift;
            let v = global_to_ego.transform_vector(v);
            flow[f] = [v.x as f32, v.y as f32];
        }
    }
    flow
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DQuat;

    fn annotation(center: DVec3, yaw: f64) -> Box3 {
        Box3 {
            instance_token: "car".into(),
            category: "vehicle.car".into(),
            center,
            size: [2.0, 4.0, 1.6],
            rotation: DQuat::from_rotation_z(yaw),
        }
    }

    /// A car turning about a fixed point at a known yaw rate: the flow at each of its voxels is
    /// the rotation's velocity there, `omega x (p - pivot)`, seen from an ego turned by 90°.
    #[test]
    fn a_turning_box_gives_each_voxel_its_rigid_body_velocity() {
        let grid = GridSpec::from_range([-8.0, -8.0, -1.0, 8.0, 8.0, 3.0], [0.4; 3]).unwrap();
        let tax = &crate::taxonomy::OCC3D_NUSCENES;
        let (pivot, radius, omega) = (DVec3::new(0.0, -10.0, 0.0), 10.0, 0.2);
        // Annotations 0.5 s apart; at time 1 s the car is at the top of its circle.
        let at = |s: f64| {
            let yaw = omega * (s - 1.0);
            let c = pivot + DVec3::new(-(yaw.sin()), yaw.cos(), 0.0) * radius;
            annotation(c + DVec3::new(0.0, 0.0, 0.8), yaw + std::f64::consts::PI)
        };
        let instance = Instance {
            token: "car".into(),
            class: 4,
            track: vec![
                (500_000, at(0.5)),
                (1_000_000, at(1.0)),
                (1_500_000, at(1.5)),
            ],
        };
        let mut semantics = Dense3::filled(grid.dims, tax.free_id());
        let ego = Pose {
            rotation: DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2),
            translation: DVec3::ZERO,
        };
        let car = at(1.0);
        let mut cars = Vec::new();
        for f in 0..grid.len() {
            let p = ego.transform_point(grid.voxel_center(grid.unflat(f)));
            if car.contains(p, 0.0) {
                semantics.as_mut_slice()[f] = 4;
                cars.push((f, p));
            }
        }
        // A road voxel inside the box stays still.
        let road = cars[0].0;
        semantics.as_mut_slice()[road] = 11;
        let config = FlowConfig::default();
        let flow = box_flow(
            &grid,
            tax,
            &semantics,
            &[instance],
            (1_000_000, &ego),
            &config,
        );
        assert!(cars.len() > 50);
        // The central difference of a rotation over +-0.05 rad is the velocity times
        // sin(0.1)/0.1, within 0.2 % of it.
        for &(f, p) in &cars[1..] {
            let v = DVec3::new(0.0, 0.0, omega).cross(p - pivot);
            let v = ego.inverse().transform_vector(v) * (0.1f64.sin() / 0.1);
            let got = flow[f];
            assert!(
                (got[0] as f64 - v.x).abs() < 1e-4 && (got[1] as f64 - v.y).abs() < 1e-4,
                "voxel {f}: {got:?} against {v:?}"
            );
        }
        assert_eq!(flow[road], [0.0, 0.0]);
        let moving = flow.iter().filter(|v| v[0] != 0.0 || v[1] != 0.0).count();
        assert_eq!(moving, cars.len() - 1);
    }

    #[test]
    fn annotations_too_far_apart_give_no_velocity() {
        let a = annotation(DVec3::ZERO, 0.0);
        let b = annotation(DVec3::new(10.0, 0.0, 0.0), 0.0);
        let instance = Instance {
            token: "car".into(),
            class: 4,
            track: vec![(0, a), (2_000_000, b)],
        };
        let config = FlowConfig::default();
        let far = moving_box(&instance, 0, &config).unwrap();
        assert_eq!(far.drift, DVec3::ZERO);
        let near = moving_box(
            &instance,
            0,
            &FlowConfig {
                max_time_diff_s: 2.0,
                ..config
            },
        )
        .unwrap();
        assert_eq!(near.drift, DVec3::new(5.0, 0.0, 0.0));
        assert!(moving_box(&instance, 1, &FlowConfig::default()).is_none());
    }
}
