//! Synthetic Waymo Open Dataset segments: the synthetic street driven through with the Waymo rig
//! ([`super::waymo_rig`]) at `lidar_hz` frames a second, written as a real v1 segment
//! (`segment-<name>_with_camera_labels.tfrecord`: one `Frame` per record with the context's
//! calibrations, the vehicle pose, five camera JPEGs, the TOP LiDAR's first-return range image
//! with per-pixel vehicle poses, the four short-range LiDARs' first-return range images (scanned
//! at the frame's instant: the dataset gives them no pixel poses), laser boxes with ids, types and
//! speeds, and 3D segmentation labels of the TOP LiDAR on every frame of a 2 Hz subset), with
//! exact truth per frame on the Occ3D-Waymo grids: `truth/<name>/<timestamp>/labels.npz` (0.4 m),
//! `labels_fine.npz` (0.1 m, on request) and `points.npy` (the simulated points in the frame's
//! vehicle frame, float32 Nx3: the TOP LiDAR's, then the short-range ones' by `LaserName`, each
//! in range-image order) that a reader must reconstruct. Second returns are not simulated. Frames are named by their timestamp in microseconds,
//! as `generate` names the keyframes of a segment.

use std::path::{Path, PathBuf};

use glam::{EulerRot, Vec3};
use prost::Message;
use rayon::prelude::*;

use super::bvh::{Bvh, Part};
use super::exact_label::{TruthRig, exact_flow, exact_label};
use super::lidar::{Return, ScanPattern};
use super::waymo_rig::{self, COLUMNS, ROWS, RigLidar};
use super::world::{World, class};
use super::writer::jpeg;
use super::{
    SimSweep, SynthConfig, camera, lidar, mix, noise_of, street_to_global, sweeps_of, world_of,
};
use occ3d_core::datasets::waymo::camera::transform_of;
use occ3d_core::datasets::waymo::classes::{box_type, seg, segmentation_to_occ3d};
use occ3d_core::datasets::waymo::proto::{
    CameraImage, Context, Frame, Label, LabelBox, LabelMetadata, Laser, RangeImage,
};
use occ3d_core::datasets::waymo::range_image::{encode_int_matrix, encode_matrix};
use occ3d_core::datasets::waymo::tfrecord::encode_records;
use occ3d_core::error::{Error, Result};
use occ3d_core::geometry::{PinholeCamera, Pose};
use occ3d_core::grid::GridSpec;
use occ3d_core::io::npz::write_atomic;
use occ3d_core::io::point_array::point_array_npy;
use occ3d_core::io::save_label;
use occ3d_core::label::{Flavour, OccLabel};
use occ3d_core::release::layout::{FINE_TRUTH_FILE, LABEL_FILE, truth_dir};
use occ3d_core::visibility::field_of_view;

/// Microseconds of the first frame (a plausible Waymo-era timestamp).
const T0: i64 = 1_557_855_899_837_000;

/// Objects farther than this from the ego get no box (the TOP LiDAR's range).
const ANNOTATION_RANGE: f64 = 75.0;

/// What one frame holds.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WaymoFrameReport {
    /// Frame index in the segment.
    pub index: usize,
    /// Microseconds; the truth folder's name.
    pub timestamp_micros: i64,
    /// Returns in the TOP LiDAR's first-return range image.
    pub points: usize,
    /// Returns of the four short-range LiDARs.
    #[serde(default)]
    pub short_range_points: usize,
    /// Laser boxes.
    pub boxes: usize,
    /// Whether the frame carries 3D segmentation labels.
    pub segmentation: bool,
    /// Non-free voxels of the 0.4 m truth.
    pub truth_occupied: usize,
}

/// What a generation wrote.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WaymoSynthReport {
    /// The context name.
    pub segment: String,
    /// The segment file, relative to the output folder.
    pub file: PathBuf,
    pub frames: Vec<WaymoFrameReport>,
    /// Bytes of the segment file.
    pub bytes: u64,
}

/// The segmentation type of a surface of class `class` (lidarseg) on object `object`: riders'
/// bicycles and motorcycles are cyclists, the rest maps by kind.
fn segmentation_type(world: &World, class: u8, object: u32) -> u8 {
    let rider = world
        .objects
        .get(object as usize)
        .and_then(|o| o.annotation)
        .is_some_and(|a| a.attribute == "cycle.with_rider");
    match class {
        class::ADULT => seg::PEDESTRIAN,
        class::BICYCLE if rider => seg::BICYCLIST,
        class::MOTORCYCLE if rider => seg::MOTORCYCLIST,
        class::BICYCLE => seg::BICYCLE,
        class::MOTORCYCLE => seg::MOTORCYCLE,
        class::CAR => seg::CAR,
        class::TRUCK => seg::TRUCK,
        class::BUS => seg::BUS,
        class::TRAILER | class::CONSTRUCTION => seg::OTHER_VEHICLE,
        class::TRAFFIC_CONE => seg::CONSTRUCTION_CONE,
        class::DRIVEABLE => seg::ROAD,
        class::SIDEWALK => seg::SIDEWALK,
        class::TERRAIN => seg::WALKABLE,
        class::OTHER_FLAT => seg::OTHER_GROUND,
        class::MANMADE => seg::BUILDING,
        class::VEGETATION => seg::VEGETATION,
        _ => seg::UNDEFINED,
    }
}

/// The `Label.Type` of an annotated object; `None` for the kinds Waymo does not box (barriers,
/// cones).
fn box_type_of(category: &str, attribute: &str) -> Option<i32> {
    if category.starts_with("human.pedestrian") {
        Some(box_type::PEDESTRIAN)
    } else if attribute == "cycle.with_rider" {
        Some(box_type::CYCLIST)
    } else if category.starts_with("vehicle.") {
        Some(box_type::VEHICLE)
    } else {
        None
    }
}

/// Vehicle -> global of the synthetic car at `t`.
fn vehicle_to_global(world: &World, t: f64) -> Pose {
    street_to_global().compose(&world.ego.pose(t))
}

/// The time column `c` of a sweep starting at `time` was fired.
fn column_time(config: &SynthConfig, time: f64, c: usize) -> f64 {
    if config.lidar_motion {
        time + c as f64 / COLUMNS as f64 / config.lidar_hz as f64
    } else {
        time
    }
}

/// `[roll, pitch, yaw, x, y, z]` of a vehicle -> global pose.
fn pose_vector(p: &Pose) -> [f32; 6] {
    let (yaw, pitch, roll) = p.rotation.to_euler(EulerRot::ZYX);
    let t = p.translation;
    [roll, pitch, yaw, t.x, t.y, t.z].map(|v| v as f32)
}

/// One frame's LiDAR payload: the range image, the pixel poses, the segmentation labels and the
/// returns' exact positions in the frame's vehicle frame.
struct Scan {
    range_image: Vec<f32>,
    pixel_poses: Vec<f32>,
    segmentation: Vec<i32>,
    points: Vec<Vec3>,
}

fn scan_payload(config: &SynthConfig, world: &World, sweep: &SimSweep) -> Scan {
    let ext = waymo_rig::lidar_to_vehicle();
    let frame_inv = world.ego.pose(sweep.time).inverse();
    let mut range_image = empty_range_image(ROWS * COLUMNS);
    let mut segmentation = vec![0i32; ROWS * COLUMNS * 2];
    let mut points = Vec::with_capacity(sweep.returns.len());
    let poses: Vec<Pose> = (0..COLUMNS)
        .map(|c| world.ego.pose(column_time(config, sweep.time, c)))
        .collect();
    for (px, r) in range_image_order(&sweep.returns, COLUMNS) {
        let col = r.column as usize;
        let p = Vec3::from(r.point.xyz).as_dvec3();
        range_image[px * 4] = p.length() as f32;
        range_image[px * 4 + 1] = r.point.intensity / 255.0;
        let in_vehicle =
            frame_inv.transform_point(poses[col].transform_point(ext.transform_point(p)));
        points.push(in_vehicle.as_vec3());
        let annotated = world
            .objects
            .get(r.object as usize)
            .is_some_and(|o| o.annotation.is_some());
        segmentation[px * 2] = if annotated { r.object as i32 + 1 } else { 0 };
        segmentation[px * 2 + 1] = segmentation_type(world, r.class, r.object) as i32;
    }
    let globals: Vec<[f32; 6]> = poses
        .iter()
        .map(|p| pose_vector(&street_to_global().compose(p)))
        .collect();
    let mut pixel_poses = Vec::with_capacity(ROWS * COLUMNS * 6);
    for _ in 0..ROWS {
        for g in &globals {
            pixel_poses.extend_from_slice(g);
        }
    }
    Scan {
        range_image,
        pixel_poses,
        segmentation,
        points,
    }
}

/// A range image of `pixels` pixels without returns.
fn empty_range_image(pixels: usize) -> Vec<f32> {
    [-1f32, 0.0, 0.0, -1.0].repeat(pixels)
}

/// `returns` in range image order (row by row), each with its pixel index in an image of
/// `columns` columns.
fn range_image_order(returns: &[Return], columns: usize) -> Vec<(usize, &Return)> {
    let mut ordered: Vec<(usize, &Return)> = returns
        .iter()
        .map(|r| (r.point.ring as usize * columns + r.column as usize, r))
        .collect();
    ordered.sort_by_key(|(px, _)| *px);
    ordered
}

/// A short-range LiDAR's scan of frame `i` at its instant, in `bvh` (the world posed then): the
/// range image and the returns in the frame's vehicle frame.
fn short_range_scan(
    (config, world, bvh): (&SynthConfig, &World, &Bvh),
    lidar: &RigLidar,
    (i, time): (usize, f64),
) -> (Vec<f32>, Vec<Vec3>) {
    let sensor = world.ego.pose(time).compose(&lidar.mount);
    let mut rng =
        occ3d_core::rng::Rng::new(mix(config.seed, 9, i as u64 * 8 + lidar.name() as u64));
    let mut returns = lidar::scan(bvh, lidar, &|_| sensor, Some((noise_of(config), &mut rng)));
    returns.retain(|r| lidar.sees(r.point.xyz));
    let (rows, columns) = lidar.size();
    let mut range_image = empty_range_image(rows * columns);
    let mut points = Vec::with_capacity(returns.len());
    for (px, r) in range_image_order(&returns, columns) {
        let p = Vec3::from(r.point.xyz).as_dvec3();
        range_image[px * 4] = p.length() as f32;
        range_image[px * 4 + 1] = r.point.intensity / 255.0;
        points.push(lidar.mount.transform_point(p).as_vec3());
    }
    (range_image, points)
}

/// The laser boxes of frame `sweep`, in its vehicle frame.
fn laser_labels(world: &World, sweep: &SimSweep, points: &[Vec3]) -> Vec<Label> {
    let t = sweep.time;
    let ego = world.ego.pose(t);
    let ego_inv = ego.inverse();
    world
        .objects
        .iter()
        .enumerate()
        .filter_map(|(o, obj)| {
            let (a, centre) = obj.box_at(t)?;
            let kind = box_type_of(a.category, a.attribute)?;
            if (obj.pose(t).translation - ego.translation).length() > ANNOTATION_RANGE {
                return None;
            }
            let local = ego_inv.compose(&centre);
            let heading = local.rotation.to_euler(EulerRot::ZYX).0;
            let inv = local.inverse();
            let inside = points
                .iter()
                .filter(|p| a.contains_local(inv.transform_point(p.as_dvec3())))
                .count();
            let speed = ego_inv.transform_vector(obj.velocity);
            Some(Label {
                r#box: Some(LabelBox {
                    center_x: Some(local.translation.x),
                    center_y: Some(local.translation.y),
                    center_z: Some(local.translation.z),
                    width: Some(a.size[0]),
                    length: Some(a.size[1]),
                    height: Some(a.size[2]),
                    heading: Some(heading),
                }),
                metadata: Some(LabelMetadata {
                    speed_x: Some(speed.x),
                    speed_y: Some(speed.y),
                    speed_z: Some(speed.z),
                    accel_x: Some(0.0),
                    accel_y: Some(0.0),
                    accel_z: Some(0.0),
                }),
                r#type: Some(kind),
                id: Some(format!("synth-object-{o}")),
                num_lidar_points_in_box: Some(inside as i32),
            })
        })
        .collect()
}

/// The five camera images of the frame at `time`.
fn images(world: &World, cameras: &[(i32, PinholeCamera)], time: f64) -> Result<Vec<CameraImage>> {
    let ego_object = world.objects.len() as u32;
    let bvh = Bvh::new(
        world
            .parts_at(time)
            .into_iter()
            .filter(|p| p.object != ego_object)
            .collect(),
    );
    let pose = transform_of(&vehicle_to_global(world, time));
    cameras
        .iter()
        .map(|(id, cam)| {
            let r = camera::render(&bvh, cam, &world.ego.pose(time));
            Ok(CameraImage {
                name: Some(*id),
                image: Some(jpeg(r.width, r.height, &r.rgb)?.into()),
                pose: Some(pose.clone()),
                pose_timestamp: Some(time + T0 as f64 / 1e6),
                shutter: Some(0.0),
                camera_trigger_time: Some(time + T0 as f64 / 1e6),
                camera_readout_done_time: Some(time + T0 as f64 / 1e6),
            })
        })
        .collect()
}

/// Everything one frame writes.
struct SimFrame {
    record: Vec<u8>,
    points: Vec<Vec3>,
    truth: OccLabel,
    fine_truth: Option<OccLabel>,
    report: WaymoFrameReport,
}

struct Segment<'a> {
    config: &'a SynthConfig,
    world: World,
    sweeps: Vec<SimSweep>,
    cameras: Vec<(i32, PinholeCamera)>,
    short_range: Vec<RigLidar>,
    name: String,
    fine_truth: bool,
}

impl Segment<'_> {
    fn frame(&self, i: usize) -> Result<SimFrame> {
        let sweep = &self.sweeps[i];
        let scan = scan_payload(self.config, &self.world, sweep);
        let segmented = i.is_multiple_of((self.config.lidar_hz / 2) as usize);
        let laser_labels = laser_labels(&self.world, sweep, &scan.points);
        let mut lasers = vec![Laser {
            name: Some(waymo_rig::TOP),
            ri_return1: Some(RangeImage {
                range_image_compressed: Some(
                    encode_matrix([ROWS, COLUMNS, 4], &scan.range_image).into(),
                ),
                camera_projection_compressed: None,
                range_image_pose_compressed: Some(
                    encode_matrix([ROWS, COLUMNS, 6], &scan.pixel_poses).into(),
                ),
                segmentation_label_compressed: segmented
                    .then(|| encode_int_matrix([ROWS, COLUMNS, 2], &scan.segmentation).into()),
            }),
            ri_return2: None,
        }];
        let mut points = scan.points;
        let top_points = points.len();
        let bvh = Bvh::new(self.world.parts_at(sweep.time));
        for lidar in &self.short_range {
            let (range_image, lidar_points) =
                short_range_scan((self.config, &self.world, &bvh), lidar, (i, sweep.time));
            let (rows, columns) = lidar.size();
            lasers.push(Laser {
                name: Some(lidar.name()),
                ri_return1: Some(RangeImage {
                    range_image_compressed: Some(
                        encode_matrix([rows, columns, 4], &range_image).into(),
                    ),
                    camera_projection_compressed: None,
                    range_image_pose_compressed: None,
                    segmentation_label_compressed: None,
                }),
                ri_return2: None,
            });
            points.extend(lidar_points);
        }
        let mut laser_calibrations = vec![waymo_rig::laser_calibration()];
        laser_calibrations.extend(self.short_range.iter().map(|l| l.calibration.clone()));
        let frame = Frame {
            context: Some(Context {
                name: Some(self.name.clone()),
                camera_calibrations: waymo_rig::camera_calibrations(&self.cameras),
                laser_calibrations,
            }),
            timestamp_micros: Some(T0 + (sweep.time * 1e6).round() as i64),
            pose: Some(transform_of(&vehicle_to_global(&self.world, sweep.time))),
            images: images(&self.world, &self.cameras, sweep.time)?,
            lasers,
            laser_labels,
        };
        let mut truth = self.truth(i, GridSpec::OCC3D_WAYMO_COARSE)?;
        truth.flow = Some(exact_flow(&self.world, sweep.time, &truth));
        let fine_truth = match self.fine_truth {
            true => Some(self.truth(i, GridSpec::OCC3D_WAYMO_FINE)?),
            false => None,
        };
        let free = Flavour::Waymo.taxonomy().free_id();
        let report = WaymoFrameReport {
            index: i,
            timestamp_micros: frame.timestamp_micros.unwrap_or_default(),
            points: top_points,
            short_range_points: points.len() - top_points,
            boxes: frame.laser_labels.len(),
            segmentation: segmented,
            truth_occupied: truth
                .semantics
                .as_slice()
                .iter()
                .filter(|&&s| s != free)
                .count(),
        };
        Ok(SimFrame {
            record: frame.encode_to_vec(),
            points,
            truth,
            fine_truth,
            report,
        })
    }

    /// Exact Occ3D-Waymo truth of frame `i` on `grid`, with its field of view and pose.
    fn truth(&self, i: usize, grid: GridSpec) -> Result<OccLabel> {
        let w = self.config.truth_window;
        let (lo, hi) = (i.saturating_sub(w), (i + w).min(self.sweeps.len() - 1));
        let pinholes: Vec<_> = self.cameras.iter().map(|(_, c)| c.clone()).collect();
        let class_of = |p: &Part| {
            segmentation_to_occ3d(segmentation_type(&self.world, p.class, p.object) as i32)
                .expect("a segmentation type")
        };
        let directions = RigLidar::top().directions();
        let rig = TruthRig {
            flavour: Flavour::Waymo,
            class_of: &class_of,
            cameras: &pinholes,
            sensors: self.sweeps[lo..=hi]
                .iter()
                .map(|s| {
                    self.world
                        .ego
                        .pose(s.time)
                        .compose(&waymo_rig::lidar_to_vehicle())
                })
                .collect(),
            directions: &directions,
            max_range: waymo_rig::MAX_RANGE,
        };
        let time = self.sweeps[i].time;
        let mut label = exact_label(&self.world, time, grid, &rig)?;
        label.infov = Some(field_of_view(&grid, &pinholes)?);
        label.ego2global = Some(vehicle_to_global(&self.world, time).to_matrix());
        Ok(label)
    }
}

/// Generates the segment of `config` under `out` (created if needed), with the 0.1 m truth when
/// `fine_truth`, and reports what it wrote.
pub fn generate_waymo(
    config: &SynthConfig,
    fine_truth: bool,
    out: &Path,
) -> Result<WaymoSynthReport> {
    config.validate()?;
    if config.pose_noise != [0.0; 2]
        || config.calibration_error != [0.0; 2]
        || config.realism.camera_lag_ms != 0.0
    {
        return Err(Error::Invalid(
            "synth: Waymo segments record exact poses and calibrations and an unlagged camera; \
             pose noise, calibration error and camera lag are for nuScenes scenes"
                .into(),
        ));
    }
    let world = world_of(config);
    let sweeps = sweeps_of(
        config,
        &world,
        &RigLidar::top(),
        waymo_rig::lidar_to_vehicle(),
    );
    let segment = Segment {
        config,
        world,
        sweeps,
        cameras: waymo_rig::cameras(config.image_size[0]),
        short_range: RigLidar::short_range(),
        name: format!("synth-{:04}", config.seed),
        fine_truth,
    };
    let frames = (0..segment.sweeps.len())
        .into_par_iter()
        .map(|i| segment.frame(i))
        .collect::<Result<Vec<_>>>()?;
    let mkdir = |p: &Path| std::fs::create_dir_all(p).map_err(|e| Error::io(p, e));
    mkdir(out)?;
    let file = PathBuf::from(format!(
        "segment-{}_with_camera_labels.tfrecord",
        segment.name
    ));
    let bytes = encode_records(frames.iter().map(|f| f.record.as_slice()));
    write_atomic(&out.join(&file), &bytes)?;
    for f in &frames {
        let dir = truth_dir(out, &segment.name, &f.report.timestamp_micros.to_string());
        mkdir(&dir)?;
        save_label(dir.join(LABEL_FILE), &f.truth)?;
        if let Some(fine) = &f.fine_truth {
            save_label(dir.join(FINE_TRUTH_FILE), fine)?;
        }
        let npy = point_array_npy(&f.points);
        write_atomic(&dir.join("points.npy"), &npy.to_npy_bytes())?;
    }
    let report = WaymoSynthReport {
        segment: segment.name,
        file,
        frames: frames.into_iter().map(|f| f.report).collect(),
        bytes: bytes.len() as u64,
    };
    let json = serde_json::json!({
        "config": config,
        "format": "waymo",
        "fine_truth": fine_truth,
        "report": report,
    });
    let text = serde_json::to_string_pretty(&json).expect("json");
    write_atomic(&out.join("synth-report.json"), text.as_bytes())?;
    Ok(report)
}
