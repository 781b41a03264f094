//! Stage 1, dynamic/static split: every sweep's points are placed in the global frame, the ego
//! vehicle's own returns are dropped, and points inside an annotated box (grown by
//! `split.box_margin`) become that instance's dynamic points, stored in the box frame. Sweeps
//! between keyframes get boxes interpolated from the keyframes around them (centre and size
//! linearly, rotation by slerp); up to `split.box_extrapolation_s` outside a track, its nearest
//! box is used. A point inside several boxes goes to the first instance in token order.

use glam::{DQuat, DVec3, Vec3};
use rayon::prelude::*;

use super::config::SplitConfig;
use crate::error::{Error, Result};
use crate::geometry::Pose;
use crate::scene::{Box3, NO_POINT_LABEL, Sequence};

/// Label of a point nobody annotated (non-keyframe sweeps).
pub const UNLABELLED: u8 = 255;

/// One tracked object: its boxes at the keyframes where it is annotated.
#[derive(Clone, Debug, PartialEq)]
pub struct Instance {
    /// `instance` token.
    pub token: String,
    /// Occ3D class of its category (the fallback label of its points).
    pub class: u8,
    /// `(timestamp, box)` in time order.
    pub track: Vec<(u64, Box3)>,
}

/// An instance's box at one moment: box -> global pose and its size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlacedBox {
    /// Box -> global.
    pub pose: Pose,
    /// Width, length, height.
    pub size: [f64; 3],
}

impl PlacedBox {
    /// The box of an annotation.
    pub fn from_box(b: &Box3) -> PlacedBox {
        PlacedBox {
            pose: b.pose(),
            size: b.size,
        }
    }

    /// Whether a box-frame point lies inside the box grown by `margin`.
    pub fn contains_local(&self, local: DVec3, margin: f64) -> bool {
        local.x.abs() <= self.size[1] / 2.0 + margin
            && local.y.abs() <= self.size[0] / 2.0 + margin
            && local.z.abs() <= self.size[2] / 2.0 + margin
    }
}

impl Instance {
    /// The box at `t` (microseconds): interpolated inside the track, the nearest end within
    /// `extrapolation_us` outside it, else none.
    pub fn box_at(&self, t: u64, extrapolation_us: u64) -> Option<PlacedBox> {
        let (first, last) = (self.track.first()?, self.track.last()?);
        if t <= first.0 {
            return (first.0 - t <= extrapolation_us).then(|| PlacedBox::from_box(&first.1));
        }
        if t >= last.0 {
            return (t - last.0 <= extrapolation_us).then(|| PlacedBox::from_box(&last.1));
        }
        let after = self.track.partition_point(|(ts, _)| *ts <= t);
        let (t0, a) = &self.track[after - 1];
        let (t1, b) = &self.track[after];
        let s = (t - t0) as f64 / (t1 - t0) as f64;
        let rotation: DQuat = a.rotation.slerp(b.rotation, s);
        Some(PlacedBox {
            pose: Pose {
                rotation,
                translation: a.center.lerp(b.center, s),
            },
            size: std::array::from_fn(|k| a.size[k] + (b.size[k] - a.size[k]) * s),
        })
    }
}

/// The instances of a sequence, in token order.
pub fn instances(seq: &Sequence) -> Vec<Instance> {
    let mut by_token: std::collections::BTreeMap<&str, Instance> = Default::default();
    for kf in &seq.keyframes {
        for b in &kf.boxes {
            let entry = by_token
                .entry(b.instance_token.as_str())
                .or_insert_with(|| Instance {
                    token: b.instance_token.clone(),
                    class: seq.box_class(&b.category).unwrap_or(0),
                    track: Vec::new(),
                });
            entry.track.push((kf.timestamp, b.clone()));
        }
    }
    by_token
        .into_values()
        .map(|mut i| {
            i.track.sort_by_key(|(t, _)| *t);
            i
        })
        .collect()
}

/// A point of a dynamic instance, in its box frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DynamicPoint {
    /// Index into the instances.
    pub instance: u32,
    /// Box-frame position.
    pub local: Vec3,
    /// Box-frame position of the sensor that measured it.
    pub origin_local: Vec3,
    /// Occ3D class, or [`UNLABELLED`].
    pub label: u8,
    /// Which of the sweep's origins measured it.
    pub sensor: u8,
}

/// One sweep after the split.
#[derive(Clone, Debug, PartialEq)]
pub struct SplitSweep {
    /// Sensor origins, scene frame (global minus [`SplitScene::origin`]): `[0]` the sweep's own
    /// sensor, then any other LiDAR whose points the sweep holds (a Waymo frame's).
    pub origins: Vec<Vec3>,
    /// Static points, scene frame.
    pub static_points: Vec<Vec3>,
    /// Their Occ3D classes, or [`UNLABELLED`].
    pub static_labels: Vec<u8>,
    /// Which of `origins` measured each static point; empty when all come from `origins[0]`.
    pub static_sensors: Vec<u8>,
    /// Points inside boxes.
    pub dynamic: Vec<DynamicPoint>,
}

/// A whole sequence after the split.
#[derive(Clone, Debug, PartialEq)]
pub struct SplitScene {
    /// Global position the scene frame is centred on (the first sweep's ego), so that f32
    /// coordinates stay precise.
    pub origin: DVec3,
    /// Tracked instances.
    pub instances: Vec<Instance>,
    /// Every sweep, in sequence order; a sweep whose files could not be read holds the error
    /// (only the keyframes whose window needs it fail).
    pub sweeps: Vec<std::result::Result<SplitSweep, String>>,
}

impl SplitSweep {
    /// Adds a static point (scene frame) measured by origin `sensor`.
    pub fn push_static(&mut self, point: Vec3, label: u8, sensor: u8) {
        if sensor != 0 && self.static_sensors.is_empty() {
            self.static_sensors.resize(self.static_points.len(), 0);
        }
        if !self.static_sensors.is_empty() {
            self.static_sensors.push(sensor);
        }
        self.static_points.push(point);
        self.static_labels.push(label);
    }

    /// Which of `origins` measured static point `i`.
    pub fn static_sensor(&self, i: usize) -> usize {
        self.static_sensors.get(i).map_or(0, |&s| s as usize)
    }

    /// The origin of the sensor that measured static point `i`.
    pub fn static_origin(&self, i: usize) -> Vec3 {
        self.origins[self.static_sensor(i)]
    }
}

impl SplitScene {
    /// Scene frame -> global.
    pub fn scene_to_global(&self) -> Pose {
        Pose {
            rotation: DQuat::IDENTITY,
            translation: self.origin,
        }
    }
}

/// Loads and splits every sweep of `seq` (in parallel; the result does not depend on the thread
/// count). Fails only for a sequence without sweeps; unreadable sweeps are kept as errors.
pub fn split_sequence(seq: &Sequence, config: &SplitConfig) -> Result<SplitScene> {
    let origin = seq
        .sweeps
        .first()
        .map(|s| s.ego_to_global.translation)
        .ok_or_else(|| Error::Invalid(format!("scene {}: no LiDAR sweeps", seq.name)))?;
    let instances = instances(seq);
    let sweeps = (0..seq.sweeps.len())
        .into_par_iter()
        .map(|i| split_sweep(seq, i, &instances, origin, config).map_err(|e| e.to_string()))
        .collect();
    Ok(SplitScene {
        origin,
        instances,
        sweeps,
    })
}

fn split_sweep(
    seq: &Sequence,
    index: usize,
    instances: &[Instance],
    origin: DVec3,
    config: &SplitConfig,
) -> Result<SplitSweep> {
    let sweep = &seq.sweeps[index];
    let loaded = sweep.load_sweep_points(true)?;
    let points = &loaded.points;
    let labels = match &loaded.labels {
        Some(raw) => raw
            .iter()
            .map(|&l| {
                if l == NO_POINT_LABEL {
                    return Ok(UNLABELLED);
                }
                seq.point_class(l).ok_or_else(|| {
                    Error::bad_file(
                        sweep.lidarseg_path.as_deref().unwrap_or(&sweep.points_path),
                        format!("point label {l} is outside the dataset's label set"),
                    )
                })
            })
            .collect::<Result<Vec<u8>>>()?,
        None => vec![UNLABELLED; points.len()],
    };
    let extrapolation_us = (config.box_extrapolation_s * 1e6) as u64;
    let boxes: Vec<(u32, PlacedBox, Pose)> = instances
        .iter()
        .enumerate()
        .filter_map(|(i, inst)| {
            let b = inst.box_at(sweep.timestamp, extrapolation_us)?;
            Some((i as u32, b, b.pose.inverse()))
        })
        .collect();
    let sensor_to_ego = sweep.sensor_to_ego;
    let ego_to_global = sweep.ego_to_global;
    let sensors_global: Vec<DVec3> = loaded
        .origins
        .iter()
        .map(|&o| ego_to_global.transform_point(sensor_to_ego.transform_point(o)))
        .collect();
    let (ego_min, ego_max) = (
        DVec3::from(config.ego_box_min),
        DVec3::from(config.ego_box_max),
    );
    let mut out = SplitSweep {
        origins: sensors_global
            .iter()
            .map(|&o| (o - origin).as_vec3())
            .collect(),
        static_points: Vec::with_capacity(points.len()),
        static_labels: Vec::with_capacity(points.len()),
        static_sensors: Vec::new(),
        dynamic: Vec::new(),
    };
    for (i, (p, &label)) in points.iter().zip(&labels).enumerate() {
        let ego = sensor_to_ego.transform_point(DVec3::from(p.xyz.map(f64::from)));
        if ego.cmpge(ego_min).all() && ego.cmple(ego_max).all() {
            continue;
        }
        let sensor = loaded.sensor_of(i);
        if sensor != 0 && !config.other_lidars {
            continue;
        }
        let global = ego_to_global.transform_point(ego);
        let inside = boxes.iter().find_map(|(i, b, inv)| {
            let local = inv.transform_point(global);
            b.contains_local(local, config.box_margin)
                .then_some((*i, local, inv))
        });
        match inside {
            Some((instance, local, inv)) => out.dynamic.push(DynamicPoint {
                instance,
                local: local.as_vec3(),
                origin_local: inv.transform_point(sensors_global[sensor]).as_vec3(),
                label,
                sensor: sensor as u8,
            }),
            None => out.push_static((global - origin).as_vec3(), label, sensor as u8),
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn car(t: u64, x: f64, yaw_deg: f64, length: f64) -> (u64, Box3) {
        (
            t,
            Box3 {
                instance_token: "car".into(),
                category: "vehicle.car".into(),
                center: DVec3::new(x, 0.0, 1.0),
                size: [2.0, length, 1.5],
                rotation: DQuat::from_rotation_z(yaw_deg.to_radians()),
            },
        )
    }

    #[test]
    fn boxes_interpolate_between_keyframes_and_extrapolate_briefly() {
        let inst = Instance {
            token: "car".into(),
            class: 4,
            track: vec![
                car(1_000_000, 0.0, 0.0, 4.0),
                car(1_500_000, 10.0, 90.0, 5.0),
            ],
        };
        let mid = inst.box_at(1_250_000, 100_000).unwrap();
        assert!((mid.pose.translation - DVec3::new(5.0, 0.0, 1.0)).length() < 1e-12);
        let yaw = mid
            .pose
            .rotation
            .to_euler(glam::EulerRot::ZYX)
            .0
            .to_degrees();
        assert!((yaw - 45.0).abs() < 1e-9, "{yaw}");
        assert!((mid.size[1] - 4.5).abs() < 1e-12);
        // 0.1 s before the track: the first box; 0.2 s before with a 0.1 s allowance: none.
        assert_eq!(
            inst.box_at(900_000, 100_000).unwrap().pose.translation.x,
            0.0
        );
        assert!(inst.box_at(800_000, 100_000).is_none());
        assert_eq!(
            inst.box_at(1_600_000, 100_000).unwrap().pose.translation.x,
            10.0
        );
        assert!(inst.box_at(1_700_000, 100_000).is_none());
    }

    #[test]
    fn margin_grows_every_side() {
        let b = PlacedBox::from_box(&car(0, 0.0, 0.0, 4.0).1);
        assert!(b.contains_local(DVec3::new(2.0, 1.0, 0.75), 0.0));
        assert!(!b.contains_local(DVec3::new(2.1, 0.0, 0.0), 0.0));
        assert!(b.contains_local(DVec3::new(2.1, 0.0, 0.0), 0.2));
        assert!(!b.contains_local(DVec3::new(0.0, 0.0, 0.96), 0.2));
    }
}
