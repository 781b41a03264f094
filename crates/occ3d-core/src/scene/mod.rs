//! Driving sequences: keyframes and LiDAR sweeps with poses, calibrations, point labels,
//! annotated boxes and cameras, as read from the nuScenes v1.0 layout ([`nuscenes`]: 2 Hz
//! keyframes, 20 Hz sweeps, six cameras) or from Waymo Open Dataset segments
//! ([`crate::waymo::sequence`]: every 10 Hz frame a keyframe, five cameras). Points load lazily.
//! [`source`] opens either kind of root as a set of named scenes.

pub mod describe;
pub mod nuscenes;
pub mod points;
pub mod source;
pub mod tables;

use std::path::PathBuf;
use std::sync::Arc;

use glam::{DQuat, DVec3};

use crate::error::Result;
use crate::geometry::{PinholeCamera, Pose};
use crate::label::Flavour;
use crate::taxonomy::{lidarseg_index_to_occ3d, lidarseg_name_to_occ3d};
use crate::waymo::segment::WaymoSegment;
use points::LidarPoint;

/// Where a Waymo sweep's points are: a frame of a segment file.
#[derive(Clone)]
pub struct WaymoRecord {
    /// The open segment (its file is the sweep's `points_path`).
    pub segment: Arc<WaymoSegment>,
    /// The frame index.
    pub frame: usize,
}

impl PartialEq for WaymoRecord {
    fn eq(&self, other: &Self) -> bool {
        self.segment.path() == other.segment.path() && self.frame == other.frame
    }
}

impl std::fmt::Debug for WaymoRecord {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} frame {}", self.segment.path().display(), self.frame)
    }
}

/// One LiDAR sweep: where its points are and how to place them.
#[derive(Clone, Debug, PartialEq)]
pub struct Sweep {
    /// `sample_data` token.
    pub token: String,
    /// Microseconds.
    pub timestamp: u64,
    /// Whether this sweep is a keyframe's (and so has lidarseg labels).
    pub is_key_frame: bool,
    /// The file holding the points (a `.pcd.bin`, or a Waymo segment).
    pub points_path: PathBuf,
    /// The file holding the point labels, when the sweep has them (a lidarseg `.bin` of a
    /// keyframe, or the Waymo segment of a frame with 3D segmentation).
    pub lidarseg_path: Option<PathBuf>,
    /// Waymo: which frame of `points_path` holds the sweep.
    pub record: Option<WaymoRecord>,
    /// Sensor -> ego.
    pub sensor_to_ego: Pose,
    /// Ego -> global at the sweep timestamp.
    pub ego_to_global: Pose,
}

/// A raw point label meaning "this point has none" (a Waymo short-range LiDAR's point in a frame
/// whose TOP returns are labelled); outside both datasets' label sets.
pub const NO_POINT_LABEL: u8 = u8::MAX;

/// The points of a sweep with their labels and the sensors that measured them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SweepPoints {
    /// Points in the sweep's sensor frame.
    pub points: Vec<LidarPoint>,
    /// The raw label of each point (see [`Sweep::load_lidarseg`]), when the sweep has labels.
    pub labels: Option<Vec<u8>>,
    /// The sensors' origins in the sweep's sensor frame: `[0]` is the sweep's own sensor (the
    /// zero vector); a Waymo frame adds its short-range LiDARs.
    pub origins: Vec<DVec3>,
    /// Which of `origins` measured each point; empty when all come from `origins[0]`.
    pub sensors: Vec<u8>,
}

impl SweepPoints {
    /// Points all measured by the sweep's own sensor.
    pub fn single_sensor(points: Vec<LidarPoint>, labels: Option<Vec<u8>>) -> SweepPoints {
        SweepPoints {
            points,
            labels,
            origins: vec![DVec3::ZERO],
            sensors: Vec::new(),
        }
    }

    /// Which of [`SweepPoints::origins`] measured point `i`.
    pub fn sensor_of(&self, i: usize) -> usize {
        self.sensors.get(i).map_or(0, |&s| s as usize)
    }

    /// The sensor-frame origin of the sensor that measured point `i`.
    pub fn origin_of(&self, i: usize) -> DVec3 {
        self.origins[self.sensor_of(i)]
    }
}

impl Sweep {
    /// Reads the points (sensor frame): every LiDAR and return of a Waymo frame.
    pub fn load_points(&self) -> Result<Vec<LidarPoint>> {
        match &self.record {
            Some(r) => {
                Ok(crate::waymo::sequence::sweep_points(r, &self.sensor_to_ego, false)?.points)
            }
            None => points::read_points(&self.points_path),
        }
    }

    /// Reads the raw label of each point (a lidarseg class index 0..31, or a Waymo segmentation
    /// type 0..22; [`NO_POINT_LABEL`] for a point without one), for a cloud of `n_points`.
    pub fn load_lidarseg(&self, n_points: usize) -> Result<Option<Vec<u8>>> {
        let Some(path) = &self.lidarseg_path else {
            return Ok(None);
        };
        match &self.record {
            Some(r) => {
                crate::waymo::sequence::sweep_labels(r, &self.sensor_to_ego, n_points).map(Some)
            }
            None => points::read_lidarseg(path, n_points).map(Some),
        }
    }

    /// Reads the points, the sensor of each and, when `with_labels` and the sweep has them,
    /// their raw labels (see [`Sweep::load_lidarseg`]); a Waymo frame is read and decoded once
    /// for all.
    pub fn load_sweep_points(&self, with_labels: bool) -> Result<SweepPoints> {
        let with_labels = with_labels && self.lidarseg_path.is_some();
        if let Some(r) = &self.record {
            return crate::waymo::sequence::sweep_points(r, &self.sensor_to_ego, with_labels);
        }
        let points = self.load_points()?;
        let labels = match with_labels {
            true => self.load_lidarseg(points.len())?,
            false => None,
        };
        Ok(SweepPoints::single_sensor(points, labels))
    }

    /// Sensor -> global.
    pub fn sensor_to_global(&self) -> Pose {
        self.ego_to_global.compose(&self.sensor_to_ego)
    }
}

/// An annotated 3D box in the global frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Box3 {
    /// `instance` token (the same object across keyframes).
    pub instance_token: String,
    /// nuScenes category name (`vehicle.car`).
    pub category: String,
    /// Box centre.
    pub center: DVec3,
    /// Width, length, height (nuScenes order: across, along, up).
    pub size: [f64; 3],
    /// Box -> global rotation.
    pub rotation: DQuat,
}

impl Box3 {
    /// Box -> global pose.
    pub fn pose(&self) -> Pose {
        Pose {
            rotation: self.rotation,
            translation: self.center,
        }
    }

    /// Whether a global point lies inside the box grown by `margin` metres on every side.
    pub fn contains(&self, p: DVec3, margin: f64) -> bool {
        let local = self.pose().inverse().transform_point(p);
        // Box frame: x along the length, y across the width, z up.
        local.x.abs() <= self.size[1] / 2.0 + margin
            && local.y.abs() <= self.size[0] / 2.0 + margin
            && local.z.abs() <= self.size[2] / 2.0 + margin
    }
}

/// One camera image of a keyframe.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraFrame {
    /// `sample_data` token.
    pub token: String,
    /// Microseconds.
    pub timestamp: u64,
    /// Intrinsics, size and camera -> ego.
    pub camera: PinholeCamera,
    /// Ego -> global at the image timestamp.
    pub ego_to_global: Pose,
    /// The image file (for Waymo, the segment holding it).
    pub image_path: PathBuf,
    /// Waymo: the frame holding the JPEG, and the camera's `CameraName` value.
    pub embedded_in: Option<(WaymoRecord, i32)>,
    /// The 2D semantic mask (Occ3D ids, 255 = no label), when present.
    pub semantic_path: Option<PathBuf>,
}

impl CameraFrame {
    /// Decodes the image, from its file or from the Waymo frame holding it.
    pub fn decode_image(&self) -> Result<image::DynamicImage> {
        let frame = match &self.embedded_in {
            Some((record, _)) => Some(record.segment.frame(record.frame)?),
            None => None,
        };
        self.decode_image_in(frame.as_ref())
    }

    /// Decodes the image; `frame` is the decoded Waymo frame holding it, when it is embedded.
    fn decode_image_in(
        &self,
        frame: Option<&crate::waymo::proto::Frame>,
    ) -> Result<image::DynamicImage> {
        let (Some((record, camera)), Some(frame)) = (&self.embedded_in, frame) else {
            return crate::io::image::decode_image(&self.image_path, "camera image");
        };
        let origin = format!("{}: record {}", self.image_path.display(), record.frame);
        let jpeg = frame
            .images
            .iter()
            .find(|im| im.name == Some(*camera))
            .and_then(|im| im.image.clone())
            .ok_or_else(|| {
                crate::error::Error::Invalid(format!(
                    "{origin}: no image of camera {}",
                    self.camera.name
                ))
            })?;
        crate::io::image::decode_image_bytes(&jpeg, &origin, "camera image")
    }
}

/// Decodes the images of `cameras` (one keyframe's), reading and decoding a Waymo frame that
/// holds several of them only once.
pub fn decode_images(cameras: &[CameraFrame]) -> Result<Vec<image::DynamicImage>> {
    let mut held: Option<((usize, usize), crate::waymo::proto::Frame)> = None;
    cameras
        .iter()
        .map(|c| {
            let Some((record, _)) = &c.embedded_in else {
                return c.decode_image_in(None);
            };
            let key = (Arc::as_ptr(&record.segment) as usize, record.frame);
            if held.as_ref().is_none_or(|(k, _)| *k != key) {
                held = Some((key, record.segment.frame(record.frame)?));
            }
            c.decode_image_in(held.as_ref().map(|(_, f)| f))
        })
        .collect()
}

/// A keyframe: the annotated sample.
#[derive(Clone, Debug, PartialEq)]
pub struct Keyframe {
    /// `sample` token.
    pub token: String,
    /// Microseconds.
    pub timestamp: u64,
    /// Index of its LiDAR sweep in [`Sequence::sweeps`].
    pub lidar: usize,
    /// Annotated boxes.
    pub boxes: Vec<Box3>,
    /// Camera images, in the order the sensors are listed.
    pub cameras: Vec<CameraFrame>,
}

impl Sequence {
    /// The class id (of the flavour's taxonomy) of a raw point label of this sequence's sweeps;
    /// `None` for a value outside the dataset's label set.
    pub fn point_class(&self, raw: u8) -> Option<u8> {
        match self.flavour {
            Flavour::Nuscenes => lidarseg_index_to_occ3d(raw),
            Flavour::Waymo => crate::waymo::classes::segmentation_to_occ3d(raw as i32),
        }
    }

    /// The class id of a box category; `None` for a category the dataset does not have.
    pub fn box_class(&self, category: &str) -> Option<u8> {
        match self.flavour {
            Flavour::Nuscenes => lidarseg_name_to_occ3d(category),
            Flavour::Waymo => crate::waymo::classes::box_category_to_occ3d(category),
        }
    }

    /// Camera `cam` of keyframe `kf` expressed in the keyframe's ego frame (the frame its labels
    /// live in): the image was taken at its own ego pose, a few milliseconds off the LiDAR's.
    pub fn camera_in_keyframe(&self, kf: &Keyframe, cam: &CameraFrame) -> PinholeCamera {
        let ego_kf = self.sweeps[kf.lidar].ego_to_global;
        let cam_to_ego = ego_kf
            .inverse()
            .compose(&cam.ego_to_global)
            .compose(&cam.camera.cam_to_ego);
        PinholeCamera {
            cam_to_ego,
            ..cam.camera.clone()
        }
    }
}

/// A driving sequence (one nuScenes scene or Waymo segment).
#[derive(Clone, Debug, PartialEq)]
pub struct Sequence {
    /// The dataset it comes from, and so the label set its labels are made in.
    pub flavour: Flavour,
    /// Scene name (`scene-0061`).
    pub name: String,
    /// `scene` token.
    pub token: String,
    /// Keyframes in time order.
    pub keyframes: Vec<Keyframe>,
    /// Every LiDAR sweep (keyframes' included) in time order.
    pub sweeps: Vec<Sweep>,
    /// LIDAR_TOP sample_data rows of the scene, including those whose point files are absent
    /// (and so not in `sweeps`).
    pub sweeps_listed: usize,
    /// What the reader did about gaps in the data (one line each), for the user to see.
    pub notes: Vec<String>,
}
