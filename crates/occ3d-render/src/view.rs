//! Views: an orbit (perspective) camera, a bird's-eye orthographic view, and a dataset camera.
//! Each becomes a [`RayBasis`]: the ray through pixel `(px, py)` (continuous pixel coordinates,
//! `(0.5, 0.5)` the centre of the top-left pixel) is `origin + px * ox + py * oy` along
//! `dir0 + px * dx + py * dy`; a dataset camera with lens distortion bends that direction
//! through its [`LensRays`] instead. The GPU shader and CPU picking use the same basis, so both
//! cast the same ray for a pixel.

use std::f64::consts::FRAC_PI_2;

use glam::{DMat3, DMat4, DQuat, DVec3, DVec4};

use occ3d_core::geometry::{Lens, PinholeCamera, Pose};
use occ3d_core::grid::{Dense3, GridSpec};
use occ3d_core::raycast::VoxelRay;

/// How the scene is looked at (ego frame: x forward, y left, z up).
#[derive(Clone, Debug, PartialEq)]
pub enum View {
    /// Perspective camera orbiting `target`.
    Orbit {
        /// Point looked at.
        target: DVec3,
        /// Direction from the target to the eye around z, degrees (180 = behind the ego).
        yaw_deg: f64,
        /// Elevation of the eye, degrees (90 = straight down).
        pitch_deg: f64,
        /// Eye distance, metres.
        distance: f64,
        /// Vertical field of view, degrees.
        fov_y_deg: f64,
    },
    /// Orthographic top-down view: x up the image, y to the left.
    Bev {
        /// Centre of the view.
        center: DVec3,
        /// Metres covered by the image height.
        height_m: f64,
    },
    /// A dataset camera: its intrinsics and pose define the rays; render at its image size.
    Camera(PinholeCamera),
}

impl View {
    /// The orbit view of the official figures: from behind and above, looking at the ego.
    pub fn official_orbit() -> View {
        View::Orbit {
            target: DVec3::ZERO,
            yaw_deg: 180.0,
            pitch_deg: 80.0,
            distance: 100.0,
            fov_y_deg: 50.0,
        }
    }

    /// The ray basis for an image of `width` x `height` pixels.
    pub fn rays(&self, width: u32, height: u32) -> RayBasis {
        let (w, h) = (width as f64, height as f64);
        match self {
            View::Orbit {
                target,
                yaw_deg,
                pitch_deg,
                distance,
                fov_y_deg,
            } => {
                let (yaw, pitch) = (
                    yaw_deg.to_radians(),
                    pitch_deg
                        .to_radians()
                        .clamp(-FRAC_PI_2 + 1e-4, FRAC_PI_2 - 1e-4),
                );
                let eye = *target
                    + DVec3::new(
                        pitch.cos() * yaw.cos(),
                        pitch.cos() * yaw.sin(),
                        pitch.sin(),
                    ) * *distance;
                let forward = (*target - eye).normalize();
                // Looking straight down, "up" in the image is the yaw direction reversed.
                let up_hint = if pitch.abs() > 1.5 {
                    -DVec3::new(yaw.cos(), yaw.sin(), 0.0)
                } else {
                    DVec3::Z
                };
                let right = forward.cross(up_hint).normalize();
                let down = forward.cross(right);
                let f = (h / 2.0) / (fov_y_deg.to_radians() / 2.0).tan();
                let cam = PinholeCamera {
                    name: "orbit".into(),
                    width,
                    height,
                    intrinsics: [[f, 0.0, w / 2.0], [0.0, f, h / 2.0], [0.0, 0.0, 1.0]],
                    cam_to_ego: Pose {
                        rotation: DQuat::from_mat3(&DMat3::from_cols(right, down, forward)),
                        translation: eye,
                    },
                    lens: None,
                };
                RayBasis::pinhole(&cam)
            }
            View::Bev { center, height_m } => {
                let s = height_m / h;
                // Pixel x grows to the right = -y; pixel y grows downward = -x.
                let top = 100.0;
                RayBasis {
                    origin: *center + DVec3::new(h / 2.0 * s, w / 2.0 * s, top),
                    ox: DVec3::new(0.0, -s, 0.0),
                    oy: DVec3::new(-s, 0.0, 0.0),
                    dir0: DVec3::NEG_Z,
                    dx: DVec3::ZERO,
                    dy: DVec3::ZERO,
                    lens: None,
                }
            }
            View::Camera(cam) => RayBasis::pinhole(cam),
        }
    }
}

/// The affine map from pixel coordinates to rays (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayBasis {
    /// Ray origin at pixel (0, 0).
    pub origin: DVec3,
    /// Origin change per pixel in x.
    pub ox: DVec3,
    /// Origin change per pixel in y.
    pub oy: DVec3,
    /// Direction at pixel (0, 0).
    pub dir0: DVec3,
    /// Direction change per pixel in x.
    pub dx: DVec3,
    /// Direction change per pixel in y.
    pub dy: DVec3,
    /// The lens of a distorted dataset camera, which replaces the affine direction.
    pub lens: Option<LensRays>,
}

/// Pixel rays through a distorted lens ([`Lens::ray`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LensRays {
    /// The distortion.
    pub lens: Lens,
    /// The camera's intrinsics (the shader reads them).
    pub intrinsics: [[f64; 3]; 3],
    /// Their inverse.
    pub k_inv: DMat3,
    /// Camera -> ego rotation.
    pub rotation: DQuat,
}

impl LensRays {
    /// The direction through `(px, py)`, unit depth along the optical axis.
    pub fn direction(&self, px: f64, py: f64) -> DVec3 {
        self.lens.ray(&self.k_inv, self.rotation, px, py)
    }
}

impl RayBasis {
    /// The rays of a pinhole camera: one origin, `R K^-1 (px, py, 1)` directions, bent by its
    /// lens when it has one.
    pub fn pinhole(cam: &PinholeCamera) -> RayBasis {
        let m = cam.pixel_to_ray_matrix();
        RayBasis {
            origin: cam.center(),
            ox: DVec3::ZERO,
            oy: DVec3::ZERO,
            dir0: m.z_axis,
            dx: m.x_axis,
            dy: m.y_axis,
            lens: cam.lens.map(|lens| LensRays {
                lens,
                intrinsics: cam.intrinsics,
                k_inv: cam.k_inverse(),
                rotation: cam.cam_to_ego.rotation,
            }),
        }
    }

    /// The matrix taking a world point to clip space for an image of `width` x `height`, so
    /// that rasterising geometry covers exactly the pixels whose rays reach it: for a pinhole
    /// basis (one origin) the projection, for an orthographic one (one direction) the affine map.
    /// `None` for other bases, a distorted lens's included.
    pub fn world_to_clip(&self, width: u32, height: u32) -> Option<DMat4> {
        if self.lens.is_some() {
            return None;
        }
        let (w, h) = (width as f64, height as f64);
        // Maps (px, py, s) to clip space for either form below.
        let screen = DMat4::from_cols(
            DVec4::new(2.0 / w, 0.0, 0.0, 0.0),
            DVec4::new(0.0, -2.0 / h, 0.0, 0.0),
            DVec4::new(-1.0, 1.0, 0.5, 1.0),
            DVec4::ZERO,
        );
        if self.ox == DVec3::ZERO && self.oy == DVec3::ZERO {
            // d = [dx dy dir0] (px, py, 1) up to scale: (px w, py w, w) = M^-1 (p - o).
            let inv = DMat3::from_cols(self.dx, self.dy, self.dir0).inverse();
            let q = DMat4::from_mat3(inv) * DMat4::from_translation(-self.origin);
            Some(screen * q)
        } else if self.dx == DVec3::ZERO && self.dy == DVec3::ZERO {
            // p = o + px ox + py oy + t dir0: (px, py, t) = N^-1 (p - o); then w = 1.
            let inv = DMat3::from_cols(self.ox, self.oy, self.dir0).inverse();
            let q = DMat4::from_mat3(inv) * DMat4::from_translation(-self.origin);
            let ortho = DMat4::from_cols(
                DVec4::new(2.0 / w, 0.0, 0.0, 0.0),
                DVec4::new(0.0, -2.0 / h, 0.0, 0.0),
                DVec4::ZERO,
                DVec4::new(-1.0, 1.0, 0.5, 1.0),
            );
            Some(ortho * q)
        } else {
            None
        }
    }

    /// The part of the segment `a -> b` in front of the view, in pixel coordinates of a
    /// `width` x `height` image (for drawing 2D lines over a frame); `None` when all of it lies
    /// behind, or the basis has no projection.
    pub fn project_segment(
        &self,
        a: DVec3,
        b: DVec3,
        width: u32,
        height: u32,
    ) -> Option<(glam::DVec2, glam::DVec2)> {
        let m = self.world_to_clip(width, height)?;
        let clip = |p: DVec3| m * DVec4::new(p.x, p.y, p.z, 1.0);
        let (mut ca, mut cb) = (clip(a), clip(b));
        // Cut at a small positive w (just in front of the eye).
        const NEAR_W: f64 = 1e-3;
        if ca.w < NEAR_W && cb.w < NEAR_W {
            return None;
        }
        if ca.w < NEAR_W {
            ca = cb + (ca - cb) * ((cb.w - NEAR_W) / (cb.w - ca.w));
        } else if cb.w < NEAR_W {
            cb = ca + (cb - ca) * ((ca.w - NEAR_W) / (ca.w - cb.w));
        }
        let pixel = |c: DVec4| {
            glam::DVec2::new(
                (c.x / c.w + 1.0) * 0.5 * width as f64,
                (1.0 - c.y / c.w) * 0.5 * height as f64,
            )
        };
        Some((pixel(ca), pixel(cb)))
    }

    /// Origin and (unnormalised) direction of the ray through `(px, py)`.
    pub fn ray(&self, px: f64, py: f64) -> (DVec3, DVec3) {
        let direction = match &self.lens {
            Some(lens) => lens.direction(px, py),
            None => self.dir0 + self.dx * px + self.dy * py,
        };
        (self.origin + self.ox * px + self.oy * py, direction)
    }
}

/// Far end of picking rays, metres.
const PICK_REACH: f64 = 2000.0;

/// The voxel drawn at the centre of pixel `(x, y)`: the first voxel along its ray whose display
/// code is not empty (CPU ray cast; the same answer as the GPU's id buffer).
pub fn pick(
    grid: &GridSpec,
    codes: &Dense3<u8>,
    basis: &RayBasis,
    x: u32,
    y: u32,
) -> Option<[usize; 3]> {
    let (o, d) = basis.ray(x as f64 + 0.5, y as f64 + 0.5);
    pick_ray(grid, codes, o, d)
}

/// The first voxel whose display code is not empty on the ray from `origin` along `direction`
/// (any length), within [`PICK_REACH`] metres.
pub fn pick_ray(
    grid: &GridSpec,
    codes: &Dense3<u8>,
    origin: DVec3,
    direction: DVec3,
) -> Option<[usize; 3]> {
    let c = codes.as_slice();
    VoxelRay::new(grid, origin, origin + direction.normalize() * PICK_REACH)
        .find(|v| c[v.flat] != 0)
        .map(|v| v.ijk)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bev_orientation_x_up_y_left() {
        let b = View::Bev {
            center: DVec3::ZERO,
            height_m: 80.0,
        }
        .rays(100, 100);
        let (top, _) = b.ray(50.0, 0.0);
        let (left, _) = b.ray(0.0, 50.0);
        assert!((top.x - 40.0).abs() < 1e-9, "top of the image is +x");
        assert!((left.y - 40.0).abs() < 1e-9, "left of the image is +y");
    }

    #[test]
    fn world_to_clip_lands_on_the_pixel_whose_ray_passes() {
        for view in [
            View::official_orbit(),
            View::Bev {
                center: DVec3::new(3.0, 1.0, 0.0),
                height_m: 60.0,
            },
        ] {
            let b = view.rays(320, 200);
            let m = b.world_to_clip(320, 200).unwrap();
            let (o, d) = b.ray(101.5, 37.5);
            let p = o + d * 3.7;
            let c = m * DVec4::new(p.x, p.y, p.z, 1.0);
            let (px, py) = ((c.x / c.w + 1.0) * 160.0, (1.0 - c.y / c.w) * 100.0);
            assert!(
                (px - 101.5).abs() < 1e-6 && (py - 37.5).abs() < 1e-6,
                "{view:?}: {px}, {py}"
            );
            assert!(c.w > 0.0 && (0.0..=c.w).contains(&c.z));
        }
    }

    #[test]
    fn a_projected_segment_runs_between_the_pixels_of_its_ends_and_is_cut_behind_the_eye() {
        let b = View::official_orbit().rays(320, 200);
        let (o, d1) = b.ray(40.5, 150.5);
        let (_, d2) = b.ray(250.5, 20.5);
        let (p, q) = b
            .project_segment(o + d1 * 5.0, o + d2 * 9.0, 320, 200)
            .unwrap();
        assert!((p - glam::DVec2::new(40.5, 150.5)).length() < 1e-6, "{p}");
        assert!((q - glam::DVec2::new(250.5, 20.5)).length() < 1e-6, "{q}");
        // From behind the eye to a point in view: the visible part ends on that point's pixel
        // and starts on the line through both ends, beyond the image.
        let behind = o - d1 * 3.0;
        let (a, e) = b.project_segment(behind, o + d2 * 9.0, 320, 200).unwrap();
        assert!((e - glam::DVec2::new(250.5, 20.5)).length() < 1e-6);
        assert!(a.x.abs() > 320.0 || a.y.abs() > 200.0, "{a}");
        assert!(b.project_segment(behind, o - d2 * 2.0, 320, 200).is_none());
    }

    #[test]
    fn orbit_looks_at_its_target() {
        let b = View::official_orbit().rays(200, 100);
        let (o, d) = b.ray(100.0, 50.0);
        let t = -o.z / d.z;
        let hit = o + d * t;
        assert!(
            hit.length() < 1e-6,
            "the centre pixel sees the target, got {hit}"
        );
        // From behind the ego, the top of the image is further ahead (+x).
        let (ot, dt) = b.ray(100.0, 0.0);
        assert!((ot + dt * (-ot.z / dt.z)).x > 0.0);
    }
}
