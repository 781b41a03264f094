//! Driving sequences, whatever dataset they come from: keyframes and LiDAR sweeps with poses,
//! calibrations, point labels, annotated boxes and cameras. The dataset readers
//! (`crate::datasets`) make them; each sweep's points and each camera's image are read on
//! demand through the [`SweepReader`] and [`ImageReader`] of the reader that made them.

pub mod points;

use std::path::PathBuf;
use std::sync::Arc;

use glam::{DQuat, DVec3};

use crate::error::Result;
use crate::geometry::{PinholeCamera, Pose};
use crate::label::Flavour;
use crate::taxonomy::{lidarseg_index_to_occ3d, lidarseg_name_to_occ3d};
use points::LidarPoint;

/// How a sweep's points are read; the dataset reader that made the sweep implements it.
pub trait SweepReader: Send + Sync {
    /// The points of `sweep` in its sensor frame, the sensor of each and, when `with_labels`
    /// and the sweep has labels, their raw labels (see [`Sweep::load_lidarseg`]).
    fn read(&self, sweep: &Sweep, with_labels: bool) -> Result<SweepPoints>;
    /// The raw label of each point of `sweep`, for a cloud of `n_points`.
    fn read_labels(&self, sweep: &Sweep, n_points: usize) -> Result<Vec<u8>>;
    /// Where the points are, for messages and comparisons (a file, or a file's frame).
    fn describe(&self, sweep: &Sweep) -> String;
}

/// How a camera's image is decoded; the dataset reader that made the camera implements it.
pub trait ImageReader: Send + Sync {
    /// The image of `camera`.
    fn decode(&self, camera: &CameraFrame) -> Result<image::DynamicImage>;
    /// Where the image is, for messages and comparisons.
    fn describe(&self, camera: &CameraFrame) -> String;
}

/// One LiDAR sweep: where its points are and how to place them.
#[derive(Clone)]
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
    /// Reads the points.
    pub reader: Arc<dyn SweepReader>,
    /// Sensor -> ego.
    pub sensor_to_ego: Pose,
    /// Ego -> global at the sweep timestamp.
    pub ego_to_global: Pose,
}

impl PartialEq for Sweep {
    fn eq(&self, other: &Self) -> bool {
        (
            &self.token,
            self.timestamp,
            self.is_key_frame,
            &self.points_path,
            &self.lidarseg_path,
            self.sensor_to_ego,
            self.ego_to_global,
        ) == (
            &other.token,
            other.timestamp,
            other.is_key_frame,
            &other.points_path,
            &other.lidarseg_path,
            other.sensor_to_ego,
            other.ego_to_global,
        ) && self.reader.describe(self) == other.reader.describe(other)
    }
}

impl std::fmt::Debug for Sweep {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Sweep")
            .field("token", &self.token)
            .field("timestamp", &self.timestamp)
            .field("is_key_frame", &self.is_key_frame)
            .field("points", &self.reader.describe(self))
            .field("lidarseg_path", &self.lidarseg_path)
            .field("sensor_to_ego", &self.sensor_to_ego)
            .field("ego_to_global", &self.ego_to_global)
            .finish()
    }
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
        Ok(self.reader.read(self, false)?.points)
    }

    /// Reads the raw label of each point (a lidarseg class index 0..31, or a Waymo segmentation
    /// type 0..22; [`NO_POINT_LABEL`] for a point without one), for a cloud of `n_points`.
    pub fn load_lidarseg(&self, n_points: usize) -> Result<Option<Vec<u8>>> {
        match self.lidarseg_path {
            Some(_) => self.reader.read_labels(self, n_points).map(Some),
            None => Ok(None),
        }
    }

    /// Reads the points, the sensor of each and, when `with_labels` and the sweep has them,
    /// their raw labels (see [`Sweep::load_lidarseg`]); a Waymo frame is read and decoded once
    /// for all.
    pub fn load_sweep_points(&self, with_labels: bool) -> Result<SweepPoints> {
        self.reader
            .read(self, with_labels && self.lidarseg_path.is_some())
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
#[derive(Clone)]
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
    /// Decodes the image.
    pub image: Arc<dyn ImageReader>,
    /// The 2D semantic mask (Occ3D ids, 255 = no label), when present.
    pub semantic_path: Option<PathBuf>,
}

impl PartialEq for CameraFrame {
    fn eq(&self, other: &Self) -> bool {
        (
            &self.token,
            self.timestamp,
            &self.camera,
            self.ego_to_global,
            &self.image_path,
            &self.semantic_path,
        ) == (
            &other.token,
            other.timestamp,
            &other.camera,
            other.ego_to_global,
            &other.image_path,
            &other.semantic_path,
        ) && self.image.describe(self) == other.image.describe(other)
    }
}

impl std::fmt::Debug for CameraFrame {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CameraFrame")
            .field("token", &self.token)
            .field("timestamp", &self.timestamp)
            .field("camera", &self.camera)
            .field("ego_to_global", &self.ego_to_global)
            .field("image", &self.image.describe(self))
            .field("semantic_path", &self.semantic_path)
            .finish()
    }
}

impl CameraFrame {
    /// Decodes the image, from its file or from the Waymo frame holding it.
    pub fn decode_image(&self) -> Result<image::DynamicImage> {
        self.image.decode(self)
    }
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
            Flavour::Waymo => crate::datasets::waymo::classes::segmentation_to_occ3d(raw as i32),
        }
    }

    /// The class id of a box category; `None` for a category the dataset does not have.
    pub fn box_class(&self, category: &str) -> Option<u8> {
        match self.flavour {
            Flavour::Nuscenes => lidarseg_name_to_occ3d(category),
            Flavour::Waymo => crate::datasets::waymo::classes::box_category_to_occ3d(category),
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
