//! Driving sequences: keyframes (2 Hz) and LiDAR sweeps (20 Hz) with poses, calibrations,
//! lidarseg labels, annotated boxes and the six cameras, as read from the nuScenes v1.0 layout.
//! Point files load lazily.

pub mod describe;
pub mod nuscenes;
pub mod points;
pub mod tables;

use std::path::PathBuf;

use glam::{DQuat, DVec3};

use crate::error::Result;
use crate::geometry::{PinholeCamera, Pose};
use points::LidarPoint;

/// One LiDAR sweep: where its points are and how to place them.
#[derive(Clone, Debug, PartialEq)]
pub struct Sweep {
    /// `sample_data` token.
    pub token: String,
    /// Microseconds.
    pub timestamp: u64,
    /// Whether this sweep is a keyframe's (and so has lidarseg labels).
    pub is_key_frame: bool,
    /// The `.pcd.bin` file.
    pub points_path: PathBuf,
    /// The lidarseg `.bin` file of a keyframe, when present.
    pub lidarseg_path: Option<PathBuf>,
    /// Sensor -> ego.
    pub sensor_to_ego: Pose,
    /// Ego -> global at the sweep timestamp.
    pub ego_to_global: Pose,
}

impl Sweep {
    /// Reads the points (sensor frame).
    pub fn load_points(&self) -> Result<Vec<LidarPoint>> {
        points::read_points(&self.points_path)
    }

    /// Reads the lidarseg class index (0..31) of each point, for a cloud of `n_points`.
    pub fn load_lidarseg(&self, n_points: usize) -> Result<Option<Vec<u8>>> {
        self.lidarseg_path
            .as_ref()
            .map(|p| points::read_lidarseg(p, n_points))
            .transpose()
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
    /// The image file.
    pub image_path: PathBuf,
    /// The 2D semantic mask (Occ3D ids, 255 = no label), when present.
    pub semantic_path: Option<PathBuf>,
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

/// A driving sequence (one nuScenes scene).
#[derive(Clone, Debug, PartialEq)]
pub struct Sequence {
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
