//! The sensor rig of the synthetic car laid out like the Waymo Open Dataset's: the TOP LiDAR (64
//! beams at uniform inclinations from -17.6 to +2.4 degrees, 2650 columns per turn, 75 m, yawed
//! on its mount), four short-range LiDARs on the bumpers and sides (200 beams at explicit,
//! non-uniform inclinations from -90 to +30 degrees, 600 columns, 20 m, each looking outward over
//! the half turn in front of it), and five cameras (FRONT, FRONT_LEFT and FRONT_RIGHT at +-45 degrees with 3:2
//! images, SIDE_LEFT and SIDE_RIGHT at +-90 degrees with 1920:886 images, about 50 degrees of
//! horizontal field of view). Rays are fired exactly where the dataset's range image convention
//! puts each pixel, so a reader reconstructs the simulated points.

use glam::{DMat4, DQuat, DVec3};

use super::lidar::ScanPattern;
use super::rig::mounted_camera;
use occ3d_core::datasets::waymo::camera::{calibration_of, transform_of};
use occ3d_core::datasets::waymo::proto::{CameraCalibration, LaserCalibration};
use occ3d_core::datasets::waymo::range_image::{column_azimuth, ray_direction, row_inclinations};
use occ3d_core::geometry::{Distortion, Lens, PinholeCamera, Pose};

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

/// Range image rows and columns of a short-range LiDAR, and its range (m).
pub const SHORT_RANGE_SIZE: (usize, usize) = (200, 600);
const SHORT_RANGE_MAX: f64 = 20.0;
/// The short-range LiDARs' minimum range, m.
const SHORT_RANGE_MIN: f32 = 0.2;

/// The short-range LiDARs: `LaserName` value, position in the vehicle frame, yaw (degrees).
const SHORT_RANGE: [(i32, [f64; 3], f64); 4] = [
    (2, [4.07, 0.0, 0.69], 0.0),
    (3, [3.25, 1.02, 0.97], 90.0),
    (4, [3.25, -1.02, 0.97], -90.0),
    (5, [-1.16, 0.0, 0.84], 180.0),
];

/// A LiDAR of the rig and its firing pattern: beam `b` is range image row `b`, column `c` its
/// column.
pub struct RigLidar {
    /// Its calibration, as the segment records it.
    pub calibration: LaserCalibration,
    /// LiDAR -> vehicle.
    pub mount: Pose,
    rows: usize,
    columns: usize,
    inclinations: Vec<f64>,
    yaw: f64,
    max_range: f64,
}

impl RigLidar {
    fn new(calibration: LaserCalibration, mount: Pose, (rows, columns): (usize, usize)) -> Self {
        let m = DMat4::from_rotation_translation(mount.rotation, mount.translation);
        let short = calibration.name != Some(TOP);
        RigLidar {
            inclinations: row_inclinations(&calibration, rows).expect("valid inclinations"),
            calibration,
            mount,
            rows,
            columns,
            yaw: occ3d_core::datasets::waymo::range_image::extrinsic_yaw(&m),
            max_range: if short { SHORT_RANGE_MAX } else { MAX_RANGE },
        }
    }

    /// The TOP LiDAR.
    pub fn top() -> RigLidar {
        RigLidar::new(laser_calibration(), lidar_to_vehicle(), (ROWS, COLUMNS))
    }

    /// The four short-range LiDARs.
    pub fn short_range() -> Vec<RigLidar> {
        let (rows, columns) = SHORT_RANGE_SIZE;
        // Bottom first, as calibrations list them: denser towards the horizon.
        let inclinations: Vec<f64> = (0..rows)
            .map(|i| {
                let f = i as f64 / (rows - 1) as f64;
                (-90.0 + 120.0 * f.powf(0.7)).to_radians()
            })
            .collect();
        SHORT_RANGE
            .iter()
            .map(|&(name, t, yaw)| {
                let mount = Pose {
                    rotation: DQuat::from_rotation_z(yaw.to_radians()),
                    translation: DVec3::from(t),
                };
                let calibration = LaserCalibration {
                    name: Some(name),
                    beam_inclinations: inclinations.clone(),
                    beam_inclination_min: Some(inclinations[0]),
                    beam_inclination_max: Some(inclinations[rows - 1]),
                    extrinsic: Some(transform_of(&mount)),
                };
                RigLidar::new(calibration, mount, (rows, columns))
            })
            .collect()
    }

    /// `LaserName` value.
    pub fn name(&self) -> i32 {
        self.calibration.name.unwrap_or_default()
    }

    /// Range image `[rows, columns]`.
    pub fn size(&self) -> (usize, usize) {
        (self.rows, self.columns)
    }

    /// Whether the TOP LiDAR (whose range image carries per-pixel poses and labels).
    pub fn is_top(&self) -> bool {
        self.name() == TOP
    }

    /// Whether a sensor-frame return is one the LiDAR can see: the TOP LiDAR sees all round, a
    /// short-range one the half turn in front of it (the car's body hides the rest) from
    /// `SHORT_RANGE_MIN` on (which also drops returns whose range noise crossed zero).
    pub fn sees(&self, sensor_point: [f32; 3]) -> bool {
        let [x, y, z] = sensor_point;
        self.is_top() || (x > 0.0 && x * x + y * y + z * z > SHORT_RANGE_MIN * SHORT_RANGE_MIN)
    }
}

impl ScanPattern for RigLidar {
    fn columns(&self) -> usize {
        self.columns
    }
    fn beams(&self) -> usize {
        self.rows
    }
    fn direction(&self, b: usize, c: usize) -> DVec3 {
        ray_direction(
            column_azimuth(c, self.columns, self.yaw),
            self.inclinations[b],
        )
    }
    fn max_range(&self) -> f64 {
        self.max_range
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
