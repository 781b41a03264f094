//! The sensor rig of the synthetic car laid out like the Waymo Open Dataset's: the TOP LiDAR (64
//! beams at uniform inclinations from -17.6 to +2.4 degrees, 2650 columns per turn, 75 m, yawed
//! on its mount) and five cameras (FRONT, FRONT_LEFT and FRONT_RIGHT at +-45 degrees with 3:2
//! images, SIDE_LEFT and SIDE_RIGHT at +-90 degrees with 1920:886 images, about 50 degrees of
//! horizontal field of view). Rays are fired exactly where the dataset's range image convention
//! puts each pixel, so a reader reconstructs the simulated points.

use glam::{DMat4, DQuat, DVec3};

use super::lidar::ScanPattern;
use super::rig::mounted_camera;
use crate::geometry::{Distortion, Lens, PinholeCamera, Pose};
use crate::waymo::camera::{calibration_of, transform_of};
use crate::waymo::proto::{CameraCalibration, LaserCalibration};
use crate::waymo::range_image::{column_azimuth, ray_direction, row_inclinations};

/// Range image rows (beams) of the TOP LiDAR.
pub const ROWS: usize = 64;
/// Range image columns of the TOP LiDAR.
pub const COLUMNS: usize = 2650;
/// Its range, m.
pub const MAX_RANGE: f64 = 75.0;
/// `LaserName.TOP`.
pub const TOP: i32 = 1;

/// TOP LiDAR -> vehicle: on the roof, turned 0.3 rad so that readers must apply the yaw.
pub fn lidar_to_vehicle() -> Pose {
    Pose {
        rotation: DQuat::from_rotation_z(0.3),
        translation: DVec3::new(1.43, 0.0, 2.184),
    }
}

/// The TOP LiDAR's calibration, uniform inclinations given by their range.
pub fn laser_calibration() -> LaserCalibration {
    LaserCalibration {
        name: Some(TOP),
        beam_inclinations: Vec::new(),
        beam_inclination_min: Some((-17.6f64).to_radians()),
        beam_inclination_max: Some(2.4f64.to_radians()),
        extrinsic: Some(transform_of(&lidar_to_vehicle())),
    }
}

/// The TOP LiDAR's firing pattern: beam `b` is range image row `b`, column `c` its column.
pub struct TopLidar {
    inclinations: Vec<f64>,
    yaw: f64,
}

impl TopLidar {
    /// The pattern of [`laser_calibration`].
    pub fn new() -> TopLidar {
        let calibration = laser_calibration();
        let extrinsic = lidar_to_vehicle();
        let m = DMat4::from_rotation_translation(extrinsic.rotation, extrinsic.translation);
        TopLidar {
            inclinations: row_inclinations(&calibration, ROWS).expect("uniform inclinations"),
            yaw: crate::waymo::range_image::extrinsic_yaw(&m),
        }
    }
}

impl Default for TopLidar {
    fn default() -> Self {
        TopLidar::new()
    }
}

impl ScanPattern for TopLidar {
    fn columns(&self) -> usize {
        COLUMNS
    }
    fn beams(&self) -> usize {
        ROWS
    }
    fn direction(&self, b: usize, c: usize) -> DVec3 {
        ray_direction(column_azimuth(c, COLUMNS, self.yaw), self.inclinations[b])
    }
    fn max_range(&self) -> f64 {
        MAX_RANGE
    }
}

/// `CameraName` value, name, position in the vehicle frame, yaw (degrees) and whether it is a
/// side camera (1920:886 image).
const CAMERAS: [(i32, &str, [f64; 3], f64, bool); 5] = [
    (1, "FRONT", [1.54, -0.02, 2.12], 0.0, false),
    (2, "FRONT_LEFT", [1.50, 0.10, 2.11], 45.0, false),
    (3, "FRONT_RIGHT", [1.50, -0.10, 2.11], -45.0, false),
    (4, "SIDE_LEFT", [1.27, 0.11, 2.10], 90.0, true),
    (5, "SIDE_RIGHT", [1.27, -0.11, 2.10], -90.0, true),
];

/// The lens of the rig's cameras: about the distortion of the dataset's (k1 = 0.04, k2 = -0.33
/// and a small tangential part in the real frame of `../shared`), about 24 pixels at the
/// corners of a 1920 px image, so that readers must apply it.
const LENS: Distortion = Distortion {
    k1: 0.04,
    k2: -0.33,
    p1: 0.001,
    p2: -0.0015,
    k3: 0.0,
};

/// The five cameras with front images `width` pixels wide, and their `CameraName` values.
pub fn cameras(width: u32) -> Vec<(i32, PinholeCamera)> {
    CAMERAS
        .iter()
        .map(|&(id, name, t, yaw, side)| {
            let height = if side {
                (width as u64 * 886 / 1920) as u32
            } else {
                width * 2 / 3
            };
            // About 2060 px of focal length at 1920 px, as the dataset's cameras.
            let camera = PinholeCamera {
                lens: Lens::new(LENS),
                ..mounted_camera(name, [width, height], t, yaw, 1.073)
            };
            (id, camera)
        })
        .collect()
}

/// The calibrations of [`cameras`].
pub fn camera_calibrations(cameras: &[(i32, PinholeCamera)]) -> Vec<CameraCalibration> {
    cameras
        .iter()
        .map(|(id, cam)| calibration_of(cam, *id))
        .collect()
}
