//! Rigid poses and pinhole cameras with optional lens distortion: the sensor geometry shared by
//! visibility, the pipeline and the renderer. Rotations follow nuScenes (quaternion
//! `[w, x, y, z]`, sensor -> parent frame).

pub mod lens;

use glam::{DMat3, DQuat, DVec2, DVec3};

pub use lens::{Distortion, Lens};

/// A rigid transform `child -> parent`: `p_parent = rotation * p_child + translation`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Pose {
    /// Rotation child -> parent.
    pub rotation: DQuat,
    /// Position of the child origin in the parent frame.
    pub translation: DVec3,
}

impl Pose {
    /// The identity.
    pub const IDENTITY: Pose = Pose {
        rotation: DQuat::IDENTITY,
        translation: DVec3::ZERO,
    };

    /// From nuScenes fields: `translation [x, y, z]`, `rotation [w, x, y, z]`.
    pub fn from_nuscenes(translation: [f64; 3], rotation_wxyz: [f64; 4]) -> Pose {
        let [w, x, y, z] = rotation_wxyz;
        Pose {
            rotation: DQuat::from_xyzw(x, y, z, w).normalize(),
            translation: DVec3::from(translation),
        }
    }

    /// The rotation as nuScenes writes it, `[w, x, y, z]`.
    pub fn rotation_wxyz(&self) -> [f64; 4] {
        let q = self.rotation;
        [q.w, q.x, q.y, q.z]
    }

    /// Maps a point from the child frame to the parent frame.
    #[inline]
    pub fn transform_point(&self, p: DVec3) -> DVec3 {
        self.rotation * p + self.translation
    }

    /// Rotates a direction from the child frame to the parent frame.
    #[inline]
    pub fn transform_vector(&self, v: DVec3) -> DVec3 {
        self.rotation * v
    }

    /// `parent -> child`.
    pub fn inverse(&self) -> Pose {
        let r = self.rotation.inverse();
        Pose {
            rotation: r,
            translation: -(r * self.translation),
        }
    }

    /// `self ∘ inner`: first `inner`, then `self` (`a->b` ∘ `c->a` = `c->b`).
    pub fn compose(&self, inner: &Pose) -> Pose {
        Pose {
            rotation: self.rotation * inner.rotation,
            translation: self.transform_point(inner.translation),
        }
    }

    /// The row-major 4x4 matrix.
    pub fn to_matrix(&self) -> [[f64; 4]; 4] {
        let m = DMat3::from_quat(self.rotation);
        let t = self.translation;
        [
            [m.x_axis.x, m.y_axis.x, m.z_axis.x, t.x],
            [m.x_axis.y, m.y_axis.y, m.z_axis.y, t.y],
            [m.x_axis.z, m.y_axis.z, m.z_axis.z, t.z],
            [0.0, 0.0, 0.0, 1.0],
        ]
    }
}

/// A pinhole camera: intrinsics, image size and its pose in the ego frame (camera frame: x right,
/// y down, z forward, as nuScenes).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PinholeCamera {
    /// Channel name (`CAM_FRONT`).
    pub name: String,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Row-major intrinsic matrix `K`.
    pub intrinsics: [[f64; 3]; 3],
    /// Camera -> ego.
    pub cam_to_ego: Pose,
    /// Lens distortion between the pinhole projection and the pixels (`None`: none, as
    /// nuScenes' rectified images).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lens: Option<Lens>,
}

impl PinholeCamera {
    /// A level camera (no roll, no pitch, no lens) at `position` in the ego frame, turned
    /// `yaw_deg` from the ego's x axis, with square pixels of focal length `focal_px` and the
    /// principal point at the image centre: the synthetic rigs' cameras and the tests' fixture.
    pub fn level(
        name: &str,
        [width, height]: [u32; 2],
        position: DVec3,
        yaw_deg: f64,
        focal_px: f64,
    ) -> PinholeCamera {
        // Camera axes in the ego frame for yaw 0: x right (-y), y down (-z), z forward (+x).
        let base = DMat3::from_cols(DVec3::NEG_Y, DVec3::NEG_Z, DVec3::X);
        let rot = DMat3::from_rotation_z(yaw_deg.to_radians()) * base;
        PinholeCamera {
            name: name.to_string(),
            width,
            height,
            intrinsics: [
                [focal_px, 0.0, width as f64 / 2.0],
                [0.0, focal_px, height as f64 / 2.0],
                [0.0, 0.0, 1.0],
            ],
            cam_to_ego: Pose {
                rotation: DQuat::from_mat3(&rot),
                translation: position,
            },
            lens: None,
        }
    }

    /// Camera centre in the ego frame.
    pub fn center(&self) -> DVec3 {
        self.cam_to_ego.translation
    }

    fn k(&self) -> DMat3 {
        DMat3::from_cols_array_2d(&self.intrinsics).transpose()
    }

    /// Ego-frame direction of the ray through image point `(u, v)` (pixel units, `(0.5, 0.5)` is
    /// the centre of the top-left pixel), scaled so that its depth along the optical axis is 1.
    pub fn pixel_ray(&self, u: f64, v: f64) -> DVec3 {
        self.pixel_ray_with(&self.pixel_to_ray_matrix(), u, v)
    }

    /// [`PinholeCamera::pixel_ray`] with `m` = [`PinholeCamera::pixel_to_ray_matrix`] hoisted by
    /// the caller.
    pub fn pixel_ray_with(&self, m: &DMat3, u: f64, v: f64) -> DVec3 {
        match &self.lens {
            None => *m * DVec3::new(u, v, 1.0),
            Some(lens) => lens.ray(&self.k_inverse(), self.cam_to_ego.rotation, u, v),
        }
    }

    /// `K^-1`.
    pub fn k_inverse(&self) -> DMat3 {
        self.k().inverse()
    }

    /// The matrix `R * K^-1` that maps a homogeneous pixel `(u, v, 1)` to its ego-frame ray
    /// direction when the camera has no lens distortion (see [`PinholeCamera::pixel_ray`]);
    /// hoist it out of per-pixel loops.
    pub fn pixel_to_ray_matrix(&self) -> DMat3 {
        DMat3::from_quat(self.cam_to_ego.rotation) * self.k_inverse()
    }

    /// Calls `ray(u, direction)` for every `stride`-th pixel centre of image row `v`, directions
    /// as [`PinholeCamera::pixel_ray`] gives them; `m` is [`PinholeCamera::pixel_to_ray_matrix`],
    /// hoisted by the caller. Without a lens each direction is one multiply-add from the row's.
    pub fn for_each_row_ray(
        &self,
        m: &DMat3,
        v: u32,
        (start, end, stride): (u32, u32, u32),
        mut ray: impl FnMut(u32, DVec3),
    ) {
        let vc = v as f64 + 0.5;
        let row = m.y_axis * vc + m.z_axis;
        let k_inv = self.k_inverse();
        for u in (start..end).step_by(stride.max(1) as usize) {
            let uc = u as f64 + 0.5;
            match &self.lens {
                None => ray(u, row + m.x_axis * uc),
                Some(lens) => ray(u, lens.ray(&k_inv, self.cam_to_ego.rotation, uc, vc)),
            }
        }
    }

    /// Projects an ego-frame point: `(u, v, depth)`, depth along the optical axis (may be <= 0
    /// for points behind the camera). With a lens, a point ahead beyond the lens's fold radius
    /// (far outside the image) projects a million focal lengths out, so it falls outside.
    pub fn project(&self, p_ego: DVec3) -> DVec3 {
        let pc = self.cam_to_ego.inverse().transform_point(p_ego);
        match &self.lens {
            Some(lens) if pc.z > 0.0 => {
                let (x, y) = (pc.x / pc.z, pc.y / pc.z);
                let (xd, yd) = lens.distort(x, y).unwrap_or_else(|| {
                    let s = 1e6 / (x * x + y * y).sqrt();
                    (x * s, y * s)
                });
                let k = &self.intrinsics;
                DVec3::new(
                    k[0][0] * xd + k[0][1] * yd + k[0][2],
                    k[1][1] * yd + k[1][2],
                    pc.z,
                )
            }
            _ => {
                let uvw = self.k() * pc;
                DVec3::new(uvw.x / uvw.z, uvw.y / uvw.z, pc.z)
            }
        }
    }

    /// The segment from `a` to `b` (ego frame) in pixels, as `pieces` + 1 points along it, each
    /// projected (a lens bends the line); the part closer to the camera than `near` metres (or
    /// behind it) is cut off. Empty when none of it is that far in front.
    pub fn project_polyline(&self, a: DVec3, b: DVec3, pieces: usize, near: f64) -> Vec<DVec2> {
        let to_camera = self.cam_to_ego.inverse();
        let (ca, cb) = (to_camera.transform_point(a), to_camera.transform_point(b));
        if ca.z < near && cb.z < near {
            return Vec::new();
        }
        let cut = |inside: DVec3, outside: DVec3| {
            let t = (near - inside.z) / (outside.z - inside.z);
            inside + (outside - inside) * t
        };
        let (ca, cb) = match (ca.z < near, cb.z < near) {
            (true, _) => (cut(cb, ca), cb),
            (_, true) => (ca, cut(ca, cb)),
            _ => (ca, cb),
        };
        let pieces = pieces.max(1);
        (0..=pieces)
            .map(|i| {
                let c = ca.lerp(cb, i as f64 / pieces as f64);
                self.project(self.cam_to_ego.transform_point(c)).truncate()
            })
            .collect()
    }

    /// The same camera for an image scaled to `width` x `height` pixels.
    pub fn scaled(&self, width: u32, height: u32) -> PinholeCamera {
        let (sx, sy) = (
            width as f64 / self.width as f64,
            height as f64 / self.height as f64,
        );
        let k = &self.intrinsics;
        PinholeCamera {
            width,
            height,
            intrinsics: [
                [k[0][0] * sx, k[0][1] * sx, k[0][2] * sx],
                [k[1][0] * sy, k[1][1] * sy, k[1][2] * sy],
                k[2],
            ],
            ..self.clone()
        }
    }

    /// Checks that the intrinsics are finite with a positive focal length and the size non-zero.
    pub fn validate(&self) -> Result<(), String> {
        let k = &self.intrinsics;
        let finite = k.iter().flatten().all(|v| v.is_finite())
            && self.cam_to_ego.translation.is_finite()
            && self.cam_to_ego.rotation.is_finite();
        if !finite || k[0][0] <= 0.0 || k[1][1] <= 0.0 || k[2] != [0.0, 0.0, 1.0] {
            return Err(format!(
                "camera {}: intrinsics must be finite, fx, fy > 0, last row [0, 0, 1]",
                self.name
            ));
        }
        if self.width == 0 || self.height == 0 {
            return Err(format!("camera {}: empty image size", self.name));
        }
        if let Some(lens) = &self.lens {
            lens.validate()
                .map_err(|e| format!("camera {}: {e}", self.name))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_segment_is_projected_point_by_point_and_cut_in_front_of_the_camera() {
        // Looking along +x from 1.5 m up: camera x right = ego -y, camera y down = ego -z.
        let rot = DMat3::from_cols(DVec3::NEG_Y, DVec3::NEG_Z, DVec3::X);
        let cam = PinholeCamera {
            name: "F".into(),
            width: 100,
            height: 80,
            intrinsics: [[50.0, 0.0, 50.0], [0.0, 50.0, 40.0], [0.0, 0.0, 1.0]],
            cam_to_ego: Pose {
                rotation: DQuat::from_mat3(&rot),
                translation: DVec3::new(0.0, 0.0, 1.5),
            },
            lens: None,
        };
        let (a, b) = (DVec3::new(2.0, 1.0, 0.0), DVec3::new(10.0, -1.0, 0.0));
        let line = cam.project_polyline(a, b, 4, 0.1);
        assert_eq!(line.len(), 5);
        assert!((line[0] - cam.project(a).truncate()).length() < 1e-9);
        assert!((line[4] - cam.project(b).truncate()).length() < 1e-9);
        // The midpoint of a pinhole projection lies on the straight image line.
        let mid = cam.project(a.lerp(b, 0.5)).truncate();
        assert!((line[2] - mid).length() < 1e-9);
        // From behind the camera: cut where it is 0.5 m in front.
        let behind = cam.project_polyline(
            DVec3::new(-3.0, 0.0, 1.5),
            DVec3::new(4.0, 0.0, 1.5),
            1,
            0.5,
        );
        let first = cam.project(DVec3::new(0.5, 0.0, 1.5)).truncate();
        assert!((behind[0] - first).length() < 1e-9, "{behind:?}");
        assert!(
            cam.project_polyline(
                DVec3::new(-3.0, 0.0, 0.0),
                DVec3::new(-1.0, 0.0, 0.0),
                2,
                0.1
            )
            .is_empty()
        );
    }

    #[test]
    fn pose_inverse_and_compose() {
        let a = Pose::from_nuscenes([1.0, 2.0, 3.0], [0.9, 0.1, -0.3, 0.2]);
        let b = Pose::from_nuscenes([-4.0, 0.5, 1.0], [0.5, 0.5, 0.5, 0.5]);
        let p = DVec3::new(0.3, -7.0, 2.0);
        let q = a.inverse().transform_point(a.transform_point(p));
        assert!((p - q).length() < 1e-12);
        let ab = a.compose(&b);
        assert!((ab.transform_point(p) - a.transform_point(b.transform_point(p))).length() < 1e-12);
    }

    #[test]
    fn front_camera_projects_forward_points() {
        // nuScenes-like front camera: camera z (forward) = ego x, camera x (right) = -ego y.
        let rot = DQuat::from_mat3(&DMat3::from_cols(
            DVec3::new(0.0, -1.0, 0.0),
            DVec3::new(0.0, 0.0, -1.0),
            DVec3::new(1.0, 0.0, 0.0),
        ));
        let cam = PinholeCamera {
            name: "CAM_FRONT".into(),
            width: 1600,
            height: 900,
            intrinsics: [[1266.0, 0.0, 816.0], [0.0, 1266.0, 491.0], [0.0, 0.0, 1.0]],
            cam_to_ego: Pose {
                rotation: rot,
                translation: DVec3::new(1.7, 0.0, 1.5),
            },
            lens: None,
        };
        let uvd = cam.project(DVec3::new(11.7, 0.0, 1.5));
        assert!((uvd.x - 816.0).abs() < 1e-9 && (uvd.y - 491.0).abs() < 1e-9);
        assert!((uvd.z - 10.0).abs() < 1e-9);
        let r = cam.pixel_ray(816.0, 491.0);
        assert!((r - DVec3::X).length() < 1e-12);
        let left = cam.project(DVec3::new(11.7, 1.0, 1.5));
        assert!(
            left.x < 816.0,
            "a point to the left (ego +y) appears left in the image"
        );
    }
}
