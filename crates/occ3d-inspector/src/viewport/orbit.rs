//! The viewport's camera controller: orbit, pan, zoom and fly around a target, or a top-down
//! bird's-eye view, turned into a renderer [`View`]. Kept across frame switches.

use glam::DVec3;

use occ3d_render::View;

/// Where the viewport looks from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orbit {
    /// Point looked at (ego frame).
    pub target: DVec3,
    /// Direction from the target to the eye around z, degrees.
    pub yaw: f64,
    /// Elevation of the eye, degrees.
    pub pitch: f64,
    /// Eye distance, metres.
    pub distance: f64,
    /// Bird's-eye orthographic view instead of the perspective orbit.
    pub bev: bool,
}

impl Default for Orbit {
    /// From behind and above the ego, as the official figures.
    fn default() -> Self {
        Orbit {
            target: DVec3::ZERO,
            yaw: 180.0,
            pitch: 55.0,
            distance: 60.0,
            bev: false,
        }
    }
}

impl Orbit {
    /// The renderer view.
    pub fn view(&self) -> View {
        if self.bev {
            View::Bev {
                center: self.target,
                height_m: self.distance * 1.4,
            }
        } else {
            View::Orbit {
                target: self.target,
                yaw_deg: self.yaw,
                pitch_deg: self.pitch,
                distance: self.distance,
                fov_y_deg: 50.0,
            }
        }
    }

    /// Rotates by a pointer drag of `(dx, dy)` points.
    pub fn rotate(&mut self, dx: f64, dy: f64) {
        if self.bev {
            return;
        }
        self.yaw = (self.yaw - dx * 0.4).rem_euclid(360.0);
        self.pitch = (self.pitch + dy * 0.3).clamp(-5.0, 89.5);
    }

    /// Moves the target by a pointer drag of `(dx, dy)` points in a viewport `height` points
    /// tall, so that the scene follows the pointer.
    pub fn pan(&mut self, dx: f64, dy: f64, height: f64) {
        let metres_per_point = self.distance * if self.bev { 1.4 } else { 0.93 } / height.max(1.0);
        let (forward, right) = self.ground_axes();
        self.target += (right * -dx + forward * dy) * metres_per_point;
    }

    /// Zooms by `factor` (> 1 moves closer).
    pub fn zoom(&mut self, factor: f64) {
        self.distance = (self.distance / factor).clamp(2.0, 400.0);
    }

    /// Moves the target along the view's ground axes (fly keys), metres.
    pub fn fly(&mut self, forward: f64, right: f64, up: f64) {
        let (f, r) = self.ground_axes();
        self.target += f * forward + r * right + DVec3::Z * up;
    }

    /// Unit vectors on the ground: away from the eye, and to the right of that.
    fn ground_axes(&self) -> (DVec3, DVec3) {
        if self.bev {
            return (DVec3::X, DVec3::NEG_Y);
        }
        let yaw = self.yaw.to_radians();
        let forward = -DVec3::new(yaw.cos(), yaw.sin(), 0.0);
        (forward, DVec3::new(forward.y, -forward.x, 0.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flying_forward_from_behind_moves_along_plus_x() {
        let mut o = Orbit::default();
        o.fly(2.0, 1.0, 0.5);
        assert!(
            (o.target - DVec3::new(2.0, -1.0, 0.5)).length() < 1e-9,
            "{}",
            o.target
        );
        o.zoom(1000.0);
        assert_eq!(o.distance, 2.0, "zoom is clamped");
        o.rotate(0.0, 1000.0);
        assert_eq!(o.pitch, 89.5);
    }
}
