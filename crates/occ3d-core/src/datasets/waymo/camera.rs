//! Waymo cameras as the project's [`PinholeCamera`]s and back. A Waymo camera frame has x forward,
//! y left, z up, and projects `(-y / x, -z / x)` through the distortion of
//! `[f_u, f_v, c_u, c_v, k1, k2, p1, p2, k3]` (radial k1, k2, k3 and tangential p1, p2, the
//! OpenCV model); the project's camera frame has x right, y down, z forward. The distortion
//! becomes the camera's [`crate::geometry::Lens`], which projection and pixel rays apply.

use glam::{DMat3, DMat4, DQuat, DVec3};

use super::proto::{CameraCalibration, Transform};
use super::range_image::transform_matrix;
use crate::error::{Error, Result};
use crate::geometry::{Distortion, Lens, PinholeCamera, Pose};

/// The project's camera axes (x right, y down, z forward) in Waymo's camera frame.
fn project_axes_in_waymo() -> DMat3 {
    DMat3::from_cols(DVec3::NEG_Y, DVec3::NEG_Z, DVec3::X)
}

/// A rigid 4x4 matrix as a pose (rotation re-orthonormalised through the quaternion).
pub fn pose_of(m: &DMat4) -> Pose {
    let (_, rotation, translation) = m.to_scale_rotation_translation();
    Pose {
        rotation,
        translation,
    }
}

/// A pose as a row-major `Transform`.
pub fn transform_of(pose: &Pose) -> Transform {
    let m = DMat4::from_rotation_translation(pose.rotation, pose.translation);
    Transform {
        transform: m.transpose().to_cols_array().to_vec(),
    }
}

/// Reads `calibration`, named `name`.
pub fn camera_from_calibration(
    calibration: &CameraCalibration,
    name: &str,
) -> Result<PinholeCamera> {
    let bad = |m: String| Error::Invalid(format!("camera calibration {name}: {m}"));
    let k: [f64; 9] = calibration.intrinsic.as_slice().try_into().map_err(|_| {
        bad(format!(
            "{} intrinsics, expected 9",
            calibration.intrinsic.len()
        ))
    })?;
    let (Some(width), Some(height)) = (calibration.width, calibration.height) else {
        return Err(bad("no image width or height".into()));
    };
    let extrinsic = transform_matrix(
        calibration
            .extrinsic
            .as_ref()
            .ok_or_else(|| bad("no extrinsic".into()))?,
        &format!("camera calibration {name} extrinsic"),
    )?;
    let waymo_to_vehicle = pose_of(&extrinsic);
    let camera = PinholeCamera {
        name: name.to_string(),
        width: u32::try_from(width).map_err(|_| bad(format!("width {width}")))?,
        height: u32::try_from(height).map_err(|_| bad(format!("height {height}")))?,
        intrinsics: [[k[0], 0.0, k[2]], [0.0, k[1], k[3]], [0.0, 0.0, 1.0]],
        cam_to_ego: waymo_to_vehicle.compose(&Pose {
            rotation: DQuat::from_mat3(&project_axes_in_waymo()),
            translation: DVec3::ZERO,
        }),
        lens: Lens::new(Distortion {
            k1: k[4],
            k2: k[5],
            p1: k[6],
            p2: k[7],
            k3: k[8],
        }),
    };
    camera.validate().map_err(bad)?;
    Ok(camera)
}

/// The calibration of `camera` as Waymo writes it, for `CameraName` value `name`.
pub fn calibration_of(camera: &PinholeCamera, name: i32) -> CameraCalibration {
    let p = camera;
    let d = camera.lens.map(|l| l.distortion()).unwrap_or_default();
    let waymo_to_vehicle = p.cam_to_ego.compose(&Pose {
        rotation: DQuat::from_mat3(&project_axes_in_waymo()).inverse(),
        translation: DVec3::ZERO,
    });
    CameraCalibration {
        name: Some(name),
        intrinsic: vec![
            p.intrinsics[0][0],
            p.intrinsics[1][1],
            p.intrinsics[0][2],
            p.intrinsics[1][2],
            d.k1,
            d.k2,
            d.p1,
            d.p2,
            d.k3,
        ],
        extrinsic: Some(transform_of(&waymo_to_vehicle)),
        width: Some(p.width as i32),
        height: Some(p.height as i32),
        // GLOBAL_SHUTTER.
        rolling_shutter_direction: Some(5),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn calibration(distortion: [f64; 5]) -> CameraCalibration {
        // Looking 90 degrees left of the vehicle's x axis, 1.5 m up.
        let m = DMat4::from_rotation_translation(
            DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2),
            DVec3::new(1.0, 0.5, 1.5),
        );
        let mut intrinsic = vec![2000.0, 2010.0, 960.0, 640.0];
        intrinsic.extend(distortion);
        CameraCalibration {
            name: Some(4),
            intrinsic,
            extrinsic: Some(Transform {
                transform: m.transpose().to_cols_array().to_vec(),
            }),
            width: Some(1920),
            height: Some(1280),
            rolling_shutter_direction: Some(1),
        }
    }

    #[test]
    fn a_point_projects_as_waymos_formula_says() {
        let (k1, k2, p1, p2, k3) = (0.04, -0.33, 0.001, -0.0016, 0.002);
        let cam = camera_from_calibration(&calibration([k1, k2, p1, p2, k3]), "SIDE_LEFT").unwrap();
        // 10 m to the vehicle's left of the camera, 1 m further forward and 0.5 m lower: in the
        // Waymo camera frame x = 10, y = -1 (the camera's right), z = -0.5, so the normalised
        // point is (-y / x, -z / x) = (0.1, 0.05).
        let p = DVec3::new(2.0, 10.5, 1.0);
        let (x, y) = (0.1, 0.05);
        let r2: f64 = x * x + y * y;
        let radial = 1.0 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2;
        let xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
        let yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
        let want = [2000.0 * xd + 960.0, 2010.0 * yd + 640.0];
        let uvd = cam.project(p);
        assert!((uvd.x - want[0]).abs() < 1e-9 && (uvd.y - want[1]).abs() < 1e-9);
        assert!((uvd.z - 10.0).abs() < 1e-12);
        // The ray through that pixel goes back through the point.
        let ray = cam.pixel_ray(uvd.x, uvd.y);
        let back = cam.center() + ray * uvd.z;
        assert!((back - p).length() < 1e-9, "{back:?}");
        // Without distortion it is the pinhole projection.
        let pinhole = camera_from_calibration(&calibration([0.0; 5]), "SIDE_LEFT").unwrap();
        assert!(pinhole.lens.is_none());
        let uvd = pinhole.project(p);
        assert!((uvd.x - (2000.0 * x + 960.0)).abs() < 1e-9);
        assert!((uvd.y - (2010.0 * y + 640.0)).abs() < 1e-9);
    }

    #[test]
    fn calibrations_round_trip() {
        let cal = calibration([-0.3, 0.1, 0.001, -0.0005, -0.01]);
        let cam = camera_from_calibration(&cal, "SIDE_LEFT").unwrap();
        let back = calibration_of(&cam, 4);
        for (a, b) in back.intrinsic.iter().zip(&cal.intrinsic) {
            assert_eq!(a, b);
        }
        let (a, b) = (
            back.extrinsic.unwrap().transform,
            cal.extrinsic.unwrap().transform,
        );
        assert!(a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-12));
    }

    #[test]
    fn incomplete_calibrations_are_named() {
        let mut cal = calibration([0.0; 5]);
        cal.intrinsic.pop();
        let e = camera_from_calibration(&cal, "FRONT")
            .unwrap_err()
            .to_string();
        assert!(e.contains("FRONT") && e.contains("8 intrinsics"), "{e}");
        let mut cal = calibration([0.0; 5]);
        cal.extrinsic = None;
        let e = camera_from_calibration(&cal, "FRONT")
            .unwrap_err()
            .to_string();
        assert!(e.contains("no extrinsic"), "{e}");
    }
}
