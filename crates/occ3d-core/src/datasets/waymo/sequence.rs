//! A Waymo segment as a [`Sequence`]: every frame is a keyframe (Occ3D-Waymo labels all of
//! them) and a sweep in the TOP LiDAR's frame, posed by the frame's vehicle pose with that
//! LiDAR's extrinsic. A sweep holds both returns of all five LiDARs, each point with the origin
//! of the LiDAR that measured it (the TOP LiDAR's ego-motion compensated by its pixel poses, as
//! the dataset defines); its laser boxes are placed in the global frame, its cameras converted to
//! the project's camera convention with their lens distortion, and frames with 3D segmentation
//! labels carry point labels (the TOP LiDAR's, both returns; the short-range LiDARs' points have
//! none and get theirs from their neighbours). A frame that cannot be read, lacks its pose or
//! timestamp is skipped with a note naming the file, record and field, and the other frames are
//! still used; so is a camera image without a calibration. Points are decoded when a stage asks
//! for them.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{DQuat, DVec3};

use super::camera::{camera_from_calibration, pose_of};
use super::classes::box_category;
use super::describe::{CAMERA_NAMES, LASER_NAMES};
use super::proto::{Frame, Label, LaserCalibration};
use super::range_image::{
    Returns, decode_int_matrix, decode_matrix, range_image_returns, transform_matrix,
};
use super::segment::WaymoSegment;
use crate::error::{Error, Result};
use crate::geometry::Pose;
use crate::label::Flavour;
use crate::scene::points::LidarPoint;
use crate::scene::{
    Box3, CameraFrame, ImageReader, Keyframe, NO_POINT_LABEL, Sequence, Sweep, SweepPoints,
    SweepReader,
};

/// `LaserName.TOP`.
const TOP: i32 = 1;

/// A frame of a segment file, where a sweep's points (and its cameras' images) are.
#[derive(Clone)]
pub struct WaymoRecord {
    /// The open segment (its file is the sweep's `points_path`).
    pub segment: Arc<WaymoSegment>,
    /// The frame index.
    pub frame: usize,
}

impl SweepReader for WaymoRecord {
    fn read(&self, sweep: &Sweep, with_labels: bool) -> Result<SweepPoints> {
        sweep_points(self, &sweep.sensor_to_ego, with_labels)
    }

    fn read_labels(&self, sweep: &Sweep, n_points: usize) -> Result<Vec<u8>> {
        sweep_labels(self, &sweep.sensor_to_ego, n_points)
    }

    fn describe(&self, _: &Sweep) -> String {
        format!("{} frame {}", self.segment.path().display(), self.frame)
    }
}

/// A camera's JPEG inside a frame: the frame and the camera's `CameraName` value.
pub struct WaymoImage {
    /// The frame holding the image.
    pub record: WaymoRecord,
    /// `CameraName`, when the image names its camera.
    pub camera: Option<i32>,
}

impl ImageReader for WaymoImage {
    fn decode(&self, camera: &CameraFrame) -> Result<image::DynamicImage> {
        let origin = format!(
            "{}: record {}",
            self.record.segment.path().display(),
            self.record.frame
        );
        let frame = self.record.segment.frame_shared(self.record.frame)?;
        let jpeg = frame
            .images
            .iter()
            .find(|im| self.camera.is_some() && im.name == self.camera)
            .and_then(|im| im.image.clone())
            .ok_or_else(|| {
                Error::Invalid(format!(
                    "{origin}: no image of camera {}",
                    camera.camera.name
                ))
            })?;
        crate::io::image::decode_image_bytes(&jpeg, &origin, "camera image")
    }

    fn describe(&self, _: &CameraFrame) -> String {
        format!(
            "{} frame {} camera {:?}",
            self.record.segment.path().display(),
            self.record.frame,
            self.camera
        )
    }
}

/// The segment files of `root`: the file itself when it is a `.tfrecord`, the `.tfrecord` files
/// of a folder (sorted), or `None` when there are none.
pub fn segment_files(root: &Path) -> Result<Option<Vec<PathBuf>>> {
    let is_segment = |p: &Path| p.extension().is_some_and(|e| e == "tfrecord");
    if is_segment(root) {
        return Ok(Some(vec![root.to_path_buf()]));
    }
    if !root.is_dir() {
        return Ok(None);
    }
    let mut found = Vec::new();
    for entry in std::fs::read_dir(root).map_err(|e| Error::io(root, e))? {
        let path = entry.map_err(|e| Error::io(root, e))?.path();
        if path.is_file() && is_segment(&path) {
            found.push(path);
        }
    }
    found.sort();
    Ok((!found.is_empty()).then_some(found))
}

/// The scene name of a segment file: its name without `segment-`, `_with_camera_labels` and
/// the extension.
pub fn scene_name(path: &Path) -> String {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let stem = stem.strip_prefix("segment-").unwrap_or(&stem);
    stem.strip_suffix("_with_camera_labels")
        .unwrap_or(stem)
        .to_string()
}

/// Reads the segment at `path`.
pub fn read_segment(path: &Path) -> Result<Sequence> {
    let segment = Arc::new(WaymoSegment::open(path)?);
    let mut seq = Sequence {
        flavour: Flavour::Waymo,
        name: scene_name(path),
        token: String::new(),
        keyframes: Vec::new(),
        sweeps: Vec::new(),
        sweeps_listed: segment.len(),
        notes: Vec::new(),
    };
    for i in 0..segment.len() {
        let frame = match segment.frame(i) {
            Ok(f) => f,
            Err(e) => {
                seq.notes.push(format!("skipped: {e}"));
                continue;
            }
        };
        match add_frame(&mut seq, &segment, i, &frame) {
            Ok(()) => {}
            Err(e) => seq.notes.push(format!("skipped: {e}")),
        }
    }
    if seq.sweeps.is_empty() {
        return Err(Error::bad_file(
            path,
            "no frame of the segment could be used",
        ));
    }
    Ok(seq)
}

fn name_of(names: &[&str], id: Option<i32>) -> String {
    id.and_then(|i| names.get(usize::try_from(i).ok()?))
        .map_or_else(|| format!("{id:?}"), |n| n.to_string())
}

fn top_calibration<'a>(
    frame: &'a Frame,
    at: &dyn Fn(&str) -> String,
) -> Result<&'a LaserCalibration> {
    frame
        .context
        .as_ref()
        .and_then(|c| c.laser_calibrations.iter().find(|l| l.name == Some(TOP)))
        .ok_or_else(|| Error::Invalid(at("context.laser_calibrations: no TOP LiDAR")))
}

/// Adds frame `i` as a sweep and a keyframe.
fn add_frame(
    seq: &mut Sequence,
    segment: &Arc<WaymoSegment>,
    i: usize,
    frame: &Frame,
) -> Result<()> {
    let path = segment.path();
    let here = format!("{}: record {i}", path.display());
    let at = |field: &str| format!("{here}: {field}");
    let timestamp = frame
        .timestamp_micros
        .and_then(|t| u64::try_from(t).ok())
        .ok_or_else(|| Error::Invalid(at("timestamp_micros: missing or negative")))?;
    let pose = frame
        .pose
        .as_ref()
        .ok_or_else(|| Error::Invalid(at("pose: missing")))?;
    let ego_to_global = pose_of(&transform_matrix(pose, &at("pose"))?);
    let top = top_calibration(frame, &at)?;
    let extrinsic = top
        .extrinsic
        .as_ref()
        .ok_or_else(|| Error::Invalid(at("TOP laser calibration: no extrinsic")))?;
    let sensor_to_ego = pose_of(&transform_matrix(extrinsic, &at("TOP extrinsic"))?);
    if seq.token.is_empty() {
        seq.token = frame
            .context
            .as_ref()
            .and_then(|c| c.name.clone())
            .unwrap_or_default();
    }
    let labelled = frame
        .lasers
        .iter()
        .find(|l| l.name == Some(TOP))
        .and_then(|l| l.ri_return1.as_ref())
        .and_then(|r| r.segmentation_label_compressed.as_ref())
        .is_some_and(|b| !b.is_empty());
    let token = timestamp.to_string();
    let mut boxes = Vec::new();
    for (k, label) in frame.laser_labels.iter().enumerate() {
        match global_box(label, &ego_to_global) {
            Some(b) => boxes.push(b),
            None => seq.notes.push(format!(
                "{here}: laser_labels[{k}]: incomplete or of an unknown type, left out"
            )),
        }
    }
    let mut cameras = Vec::new();
    for image in &frame.images {
        let name = name_of(&CAMERA_NAMES, image.name);
        let calibration = frame
            .context
            .as_ref()
            .and_then(|c| c.camera_calibrations.iter().find(|c| c.name == image.name));
        let Some(calibration) = calibration else {
            seq.notes.push(format!(
                "{here}: image {name} left out: no calibration for it in \
                 context.camera_calibrations"
            ));
            continue;
        };
        let camera = match camera_from_calibration(calibration, &name) {
            Ok(c) => c,
            Err(e) => {
                seq.notes
                    .push(format!("{here}: image {name} left out: {e}"));
                continue;
            }
        };
        let image_pose = match &image.pose {
            Some(p) => pose_of(&transform_matrix(p, &at("image pose"))?),
            None => ego_to_global,
        };
        cameras.push(CameraFrame {
            token: format!("{token}-{name}"),
            timestamp: image
                .pose_timestamp
                .map_or(timestamp, |t| (t * 1e6).round() as u64),
            camera,
            ego_to_global: image_pose,
            image_path: path.to_path_buf(),
            image: Arc::new(WaymoImage {
                record: WaymoRecord {
                    segment: segment.clone(),
                    frame: i,
                },
                camera: image.name,
            }),
            semantic_path: None,
        });
    }
    seq.sweeps.push(Sweep {
        token: token.clone(),
        timestamp,
        is_key_frame: labelled,
        points_path: path.to_path_buf(),
        lidarseg_path: labelled.then(|| path.to_path_buf()),
        reader: Arc::new(WaymoRecord {
            segment: segment.clone(),
            frame: i,
        }),
        sensor_to_ego,
        ego_to_global,
    });
    seq.keyframes.push(Keyframe {
        token,
        timestamp,
        lidar: seq.sweeps.len() - 1,
        boxes,
        cameras,
    });
    Ok(())
}

/// A laser box (vehicle frame) in the global frame; `None` when a field is missing.
fn global_box(label: &Label, ego_to_global: &Pose) -> Option<Box3> {
    let b = label.r#box.as_ref()?;
    let centre = DVec3::new(b.center_x?, b.center_y?, b.center_z?);
    let local = Pose {
        rotation: DQuat::from_rotation_z(b.heading?),
        translation: centre,
    };
    let global = ego_to_global.compose(&local);
    let size = [b.width?, b.length?, b.height?];
    if !(size.iter().all(|s| s.is_finite() && *s >= 0.0) && global.translation.is_finite()) {
        return None;
    }
    Some(Box3 {
        instance_token: label.id.clone()?,
        category: box_category(label.r#type?)?.to_string(),
        center: global.translation,
        size,
        rotation: global.rotation,
    })
}

/// The returns of one LiDAR's first or second return image, in the frame's vehicle frame.
struct LaserReturns {
    /// `LaserName`.
    laser: i32,
    /// The range image's compressed segmentation labels, when it has them.
    segmentation: Option<bytes::Bytes>,
    returns: Returns,
    /// The LiDAR's position in the vehicle frame.
    origin: DVec3,
}

/// Every return of every LiDAR of `record`, the TOP LiDAR's first (its pixel poses compensate the
/// ego motion of both its returns; the short-range LiDARs have none).
fn frame_returns(record: &WaymoRecord) -> Result<Vec<LaserReturns>> {
    let path = record.segment.path();
    let i = record.frame;
    let frame = record.segment.frame(i)?;
    let at = |field: &str| format!("{}: record {i}: {field}", path.display());
    let frame_pose = transform_matrix(
        frame
            .pose
            .as_ref()
            .ok_or_else(|| Error::Invalid(at("pose: missing")))?,
        &at("pose"),
    )?;
    let mut lasers: Vec<_> = frame.lasers.iter().collect();
    lasers.sort_by_key(|l| (l.name != Some(TOP), l.name));
    let mut out = Vec::new();
    for laser in lasers {
        let name = name_of(&LASER_NAMES, laser.name);
        let images = [(1, &laser.ri_return1), (2, &laser.ri_return2)];
        let has_returns = images.iter().any(|(_, ri)| {
            ri.as_ref()
                .and_then(|r| r.range_image_compressed.as_ref())
                .is_some_and(|b| !b.is_empty())
        });
        if !has_returns {
            continue;
        }
        let calibration = frame
            .context
            .as_ref()
            .and_then(|c| c.laser_calibrations.iter().find(|l| l.name == laser.name))
            .ok_or_else(|| {
                Error::Invalid(at(&format!(
                    "context.laser_calibrations: no calibration of the {name} LiDAR"
                )))
            })?;
        let extrinsic = calibration.extrinsic.as_ref().ok_or_else(|| {
            Error::Invalid(at(&format!("{name} laser calibration: no extrinsic")))
        })?;
        let origin = transform_matrix(extrinsic, &at(&format!("{name} extrinsic")))?
            .transform_point3(DVec3::ZERO);
        let poses = match (laser.name == Some(TOP), &laser.ri_return1) {
            (true, Some(ri)) => ri
                .range_image_pose_compressed
                .as_ref()
                .filter(|b| !b.is_empty())
                .map(|b| decode_matrix(b, 6, &at("TOP range_image_pose_compressed")))
                .transpose()?,
            _ => None,
        };
        for (k, ri) in images {
            let Some(image) = ri else { continue };
            let motion = poses.as_ref().map(|p| (p, frame_pose));
            let returns = range_image_returns(calibration, image, motion)
                .map_err(|e| Error::Invalid(at(&format!("{name} ri_return{k}: {e}"))))?;
            out.push(LaserReturns {
                laser: laser.name.unwrap_or_default(),
                segmentation: image
                    .segmentation_label_compressed
                    .clone()
                    .filter(|b| !b.is_empty()),
                returns,
                origin,
            });
        }
    }
    Ok(out)
}

/// The points of a Waymo sweep in its sensor frame `sensor_to_ego`, every LiDAR's and return's,
/// with their sensors and, when `labelled`, their segmentation types ([`NO_POINT_LABEL`] for the
/// short-range LiDARs'), from one read and decode of its frame.
pub fn sweep_points(
    record: &WaymoRecord,
    sensor_to_ego: &Pose,
    labelled: bool,
) -> Result<SweepPoints> {
    let lasers = frame_returns(record)?;
    let to_sensor = sensor_to_ego.inverse();
    let mut out = SweepPoints {
        labels: labelled.then(Vec::new),
        origins: vec![DVec3::ZERO],
        ..SweepPoints::default()
    };
    let mut sensor_of: Vec<i32> = vec![TOP];
    for laser in &lasers {
        let sensor = match sensor_of.iter().position(|&l| l == laser.laser) {
            Some(s) => s,
            None if sensor_of.len() <= u8::MAX as usize => {
                sensor_of.push(laser.laser);
                out.origins.push(to_sensor.transform_point(laser.origin));
                sensor_of.len() - 1
            }
            None => {
                return Err(Error::Invalid(format!(
                    "{}: record {}: more than {} LiDARs",
                    record.segment.path().display(),
                    record.frame,
                    u8::MAX as usize + 1
                )));
            }
        };
        out.points.extend(points_of(&laser.returns, sensor_to_ego));
        out.sensors.extend(std::iter::repeat_n(
            sensor as u8,
            laser.returns.points.len(),
        ));
        if let Some(labels) = &mut out.labels {
            if laser.laser == TOP {
                labels.extend(labels_of(record, laser)?);
            } else {
                labels.extend(std::iter::repeat_n(
                    NO_POINT_LABEL,
                    laser.returns.points.len(),
                ));
            }
        }
    }
    if out.sensors.iter().all(|&s| s == 0) {
        out.sensors.clear();
    }
    Ok(out)
}

/// The segmentation type of each point of a Waymo sweep of `n_points` points.
pub fn sweep_labels(
    record: &WaymoRecord,
    sensor_to_ego: &Pose,
    n_points: usize,
) -> Result<Vec<u8>> {
    let labels = sweep_points(record, sensor_to_ego, true)?
        .labels
        .expect("asked for");
    if labels.len() != n_points {
        return Err(Error::Invalid(format!(
            "{}: record {}: {} returns for {n_points} points",
            record.segment.path().display(),
            record.frame,
            labels.len()
        )));
    }
    Ok(labels)
}

/// `returns` in the sensor frame `sensor_to_ego`, each with its range image row as its ring.
fn points_of(returns: &Returns, sensor_to_ego: &Pose) -> Vec<LidarPoint> {
    let to_sensor = sensor_to_ego.inverse();
    returns
        .points
        .iter()
        .zip(&returns.pixels)
        .map(|(p, (row, _))| {
            let s = to_sensor.transform_point(*p);
            LidarPoint {
                xyz: [s.x as f32, s.y as f32, s.z as f32],
                intensity: 0.0,
                ring: *row as f32,
            }
        })
        .collect()
}

/// The segmentation type of each of the TOP LiDAR's `laser` returns, from the labels of its
/// range image; [`NO_POINT_LABEL`] for all when that image has none (a second return of a frame
/// whose first is labelled).
fn labels_of(record: &WaymoRecord, laser: &LaserReturns) -> Result<Vec<u8>> {
    let path = record.segment.path();
    let at = |field: &str| format!("{}: record {}: {field}", path.display(), record.frame);
    let Some(bytes) = &laser.segmentation else {
        return Ok(vec![NO_POINT_LABEL; laser.returns.points.len()]);
    };
    let seg = decode_int_matrix(bytes, 2, &at("TOP segmentation_label_compressed"))?;
    laser
        .returns
        .pixels
        .iter()
        .map(|&(r, c)| {
            let (r, c) = (r as usize, c as usize);
            if r >= seg.dims[0] || c >= seg.dims[1] {
                return Err(Error::Invalid(at(&format!(
                    "segmentation labels are {:?}, smaller than the range image",
                    seg.dims
                ))));
            }
            let value = seg.data[(r * seg.dims[1] + c) * 2 + 1];
            u8::try_from(value)
                .ok()
                .filter(|&v| (v as usize) < super::classes::SEGMENTATION_TYPES.len())
                .ok_or_else(|| {
                    Error::Invalid(at(&format!(
                        "segmentation type {value} at pixel ({r}, {c}) is not one of the 23"
                    )))
                })
        })
        .collect()
}
