//! The sensor rig of the synthetic car, laid out like nuScenes': LIDAR_TOP on the roof and six
//! cameras (front, front-left/right at +-55 degrees, back-left/right at +-110, back).

use glam::{DQuat, DVec3};

use occ3d_core::geometry::{PinholeCamera, Pose};

/// LIDAR_TOP -> ego: on the roof, its x axis pointing to the ego's right (yaw -90 degrees) as in
/// nuScenes.
pub fn lidar_to_ego() -> Pose {
    Pose {
        rotation: DQuat::from_rotation_z(-std::f64::consts::FRAC_PI_2),
        translation: DVec3::new(0.943713, 0.0, 1.84023),
    }
}

/// Channel, position in the ego frame, yaw (degrees) and focal length as a fraction of the image
/// width (nuScenes: 1266 px at 1600 for the five, 809 px for the back camera).
const CAMERAS: [(&str, [f64; 3], f64, f64); 6] = [
    ("CAM_FRONT", [1.70, 0.02, 1.51], 0.0, 0.791),
    ("CAM_FRONT_RIGHT", [1.55, -0.49, 1.50], -55.0, 0.791),
    ("CAM_BACK_RIGHT", [1.03, -0.48, 1.56], -110.0, 0.791),
    ("CAM_BACK", [0.03, 0.00, 1.57], 180.0, 0.506),
    ("CAM_BACK_LEFT", [1.04, 0.48, 1.56], 110.0, 0.791),
    ("CAM_FRONT_LEFT", [1.52, 0.49, 1.51], 55.0, 0.791),
];

/// The six cameras at `width` x `height`.
pub fn cameras(width: u32, height: u32) -> Vec<PinholeCamera> {
    CAMERAS
        .iter()
        .map(|&(name, t, yaw, f)| mounted_camera(name, [width, height], t, yaw, f))
        .collect()
}

/// A level camera at `position` in the ego frame, turned `yaw_deg` from the ego's x axis, with
/// square pixels, a focal length of `focal` image widths and the principal point at the centre.
pub fn mounted_camera(
    name: &str,
    size: [u32; 2],
    position: [f64; 3],
    yaw_deg: f64,
    focal: f64,
) -> PinholeCamera {
    PinholeCamera::level(name, size, position.into(), yaw_deg, focal * size[0] as f64)
}
