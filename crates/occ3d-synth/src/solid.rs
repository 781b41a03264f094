//! Solid primitives of the synthetic world, in the world frame: oriented boxes, vertical
//! cylinders and cone frusta, and ellipsoids, with exact ray intersection (distance and normal)
//! and point containment.

use glam::{DQuat, DVec3};

/// A solid shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// A box with half extents `half` along its local axes, rotated by `rotation`.
    Box {
        /// Centre.
        center: DVec3,
        /// Half extents.
        half: DVec3,
        /// Local -> world rotation.
        rotation: DQuat,
    },
    /// A vertical frustum: radius `r0` at `base.z`, `r1` at `base.z + height` (a cylinder when
    /// they are equal).
    Frustum {
        /// Centre of the bottom disc.
        base: DVec3,
        /// Bottom radius.
        r0: f64,
        /// Top radius.
        r1: f64,
        /// Height.
        height: f64,
    },
    /// An axis-aligned ellipsoid.
    Ellipsoid {
        /// Centre.
        center: DVec3,
        /// Semi-axes.
        radii: DVec3,
    },
}

/// A ray hit: distance along the (unit) ray and the outward surface normal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Distance from the ray origin.
    pub t: f64,
    /// Unit outward normal.
    pub normal: DVec3,
}

impl Shape {
    /// The shape moved by `pose`. Frusta stay vertical and ellipsoids axis-aligned, so poses
    /// must only yaw them (ellipsoids with equal x and y radii); boxes take any rotation.
    pub fn transformed(&self, pose: &occ3d_core::geometry::Pose) -> Shape {
        match *self {
            Shape::Box {
                center,
                half,
                rotation,
            } => Shape::Box {
                center: pose.transform_point(center),
                half,
                rotation: pose.rotation * rotation,
            },
            Shape::Frustum {
                base,
                r0,
                r1,
                height,
            } => Shape::Frustum {
                base: pose.transform_point(base),
                r0,
                r1,
                height,
            },
            Shape::Ellipsoid { center, radii } => Shape::Ellipsoid {
                center: pose.transform_point(center),
                radii,
            },
        }
    }

    /// Axis-aligned bounds `(min, max)`.
    pub fn aabb(&self) -> (DVec3, DVec3) {
        match *self {
            Shape::Box {
                center,
                half,
                rotation,
            } => {
                let m = glam::DMat3::from_quat(rotation);
                let ext =
                    m.x_axis.abs() * half.x + m.y_axis.abs() * half.y + m.z_axis.abs() * half.z;
                (center - ext, center + ext)
            }
            Shape::Frustum {
                base,
                r0,
                r1,
                height,
            } => {
                let r = r0.max(r1);
                (
                    base - DVec3::new(r, r, 0.0),
                    base + DVec3::new(r, r, height),
                )
            }
            Shape::Ellipsoid { center, radii } => (center - radii, center + radii),
        }
    }

    /// Whether `p` is inside (boundary included).
    pub fn contains(&self, p: DVec3) -> bool {
        match *self {
            Shape::Box {
                center,
                half,
                rotation,
            } => {
                let l = rotation.inverse() * (p - center);
                l.x.abs() <= half.x && l.y.abs() <= half.y && l.z.abs() <= half.z
            }
            Shape::Frustum {
                base,
                r0,
                r1,
                height,
            } => {
                let h = p.z - base.z;
                if !(0.0..=height).contains(&h) {
                    return false;
                }
                let r = r0 + (r1 - r0) * h / height;
                (p.x - base.x).powi(2) + (p.y - base.y).powi(2) <= r * r
            }
            Shape::Ellipsoid { center, radii } => ((p - center) / radii).length_squared() <= 1.0,
        }
    }

    /// The nearest hit of the ray `o + t d` (`d` unit) with `t` in `(t_min, t_max)`.
    pub fn intersect(&self, o: DVec3, d: DVec3, t_min: f64, t_max: f64) -> Option<Hit> {
        match *self {
            Shape::Box {
                center,
                half,
                rotation,
            } => {
                let inv = rotation.inverse();
                let lo = inv * (o - center);
                let ld = inv * d;
                let (mut t0, mut t1) = (t_min, t_max);
                let mut axis = 0usize;
                let mut sign = 1.0;
                for k in 0..3 {
                    if ld[k].abs() < 1e-300 {
                        if lo[k].abs() > half[k] {
                            return None;
                        }
                        continue;
                    }
                    let ta = (-half[k] - lo[k]) / ld[k];
                    let tb = (half[k] - lo[k]) / ld[k];
                    let (near, far) = if ta < tb { (ta, tb) } else { (tb, ta) };
                    if near > t0 {
                        t0 = near;
                        axis = k;
                        sign = if ld[k] > 0.0 { -1.0 } else { 1.0 };
                    }
                    t1 = t1.min(far);
                    if t0 > t1 {
                        return None;
                    }
                }
                if t0 <= t_min {
                    return None;
                }
                let mut n = DVec3::ZERO;
                n[axis] = sign;
                Some(Hit {
                    t: t0,
                    normal: rotation * n,
                })
            }
            Shape::Frustum {
                base,
                r0,
                r1,
                height,
            } => frustum_hit(base, r0, r1, height, o, d, t_min, t_max),
            Shape::Ellipsoid { center, radii } => {
                let lo = (o - center) / radii;
                let ld = d / radii;
                let a = ld.length_squared();
                let b = lo.dot(ld);
                let c = lo.length_squared() - 1.0;
                let disc = b * b - a * c;
                if disc < 0.0 {
                    return None;
                }
                let s = disc.sqrt();
                let t = [(-b - s) / a, (-b + s) / a]
                    .into_iter()
                    .find(|&t| t > t_min && t < t_max)?;
                let p = o + d * t;
                Some(Hit {
                    t,
                    normal: ((p - center) / (radii * radii)).normalize(),
                })
            }
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn frustum_hit(
    base: DVec3,
    r0: f64,
    r1: f64,
    h: f64,
    o: DVec3,
    d: DVec3,
    t_min: f64,
    t_max: f64,
) -> Option<Hit> {
    // Side: (x^2 + y^2) = (r0 + k z)^2 with k = (r1 - r0) / h, in coordinates relative to base.
    let p = o - base;
    let k = (r1 - r0) / h;
    let mut best: Option<Hit> = None;
    let mut consider = |t: f64, n: DVec3| {
        if t > t_min && t < t_max && best.is_none_or(|b| t < b.t) {
            best = Some(Hit { t, normal: n });
        }
    };
    let rz = |z: f64| r0 + k * z;
    let a = d.x * d.x + d.y * d.y - k * k * d.z * d.z;
    let b = p.x * d.x + p.y * d.y - k * rz(p.z) * d.z;
    let c = p.x * p.x + p.y * p.y - rz(p.z).powi(2);
    if a.abs() > 1e-12 {
        let disc = b * b - a * c;
        if disc >= 0.0 {
            let s = disc.sqrt();
            for t in [(-b - s) / a, (-b + s) / a] {
                let q = p + d * t;
                if (0.0..=h).contains(&q.z) && rz(q.z) >= 0.0 {
                    let radial = DVec3::new(q.x, q.y, 0.0).normalize_or_zero();
                    let n = (radial - DVec3::Z * k).normalize_or_zero();
                    consider(t, n);
                }
            }
        }
    }
    for (z, r, n) in [(0.0, r0, -DVec3::Z), (h, r1, DVec3::Z)] {
        if d.z.abs() > 1e-12 {
            let t = (z - p.z) / d.z;
            let q = p + d * t;
            if q.x * q.x + q.y * q.y <= r * r {
                consider(t, n);
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shapes() -> Vec<Shape> {
        vec![
            Shape::Box {
                center: DVec3::new(1.0, 2.0, 0.5),
                half: DVec3::new(0.7, 0.3, 0.5),
                rotation: DQuat::from_rotation_z(0.6) * DQuat::from_rotation_y(0.3),
            },
            Shape::Frustum {
                base: DVec3::new(-1.0, 0.5, 0.0),
                r0: 0.4,
                r1: 0.1,
                height: 1.2,
            },
            Shape::Frustum {
                base: DVec3::new(0.0, -1.0, 0.0),
                r0: 0.3,
                r1: 0.3,
                height: 2.0,
            },
            Shape::Ellipsoid {
                center: DVec3::new(0.5, 0.0, 2.0),
                radii: DVec3::new(1.0, 0.6, 0.8),
            },
        ]
    }

    /// The analytic hit agrees with marching the ray in small steps and testing containment.
    #[test]
    fn intersection_matches_containment_march() {
        let mut r = occ3d_core::rng::Rng::new(3);
        for s in shapes() {
            for _ in 0..400 {
                let o = DVec3::new(r.range(-4.0, 4.0), r.range(-4.0, 4.0), r.range(-1.0, 4.0));
                let target =
                    s.aabb().0 + (s.aabb().1 - s.aabb().0) * DVec3::new(r.f64(), r.f64(), r.f64());
                let d = (target - o).normalize();
                if s.contains(o) {
                    continue;
                }
                let step = 1e-3;
                let march = (1..12_000)
                    .map(|i| i as f64 * step)
                    .find(|&t| s.contains(o + d * t));
                let hit = s.intersect(o, d, 0.0, 100.0);
                match (march, hit) {
                    (Some(t), Some(h)) => {
                        assert!(
                            (t - h.t).abs() < 2.0 * step,
                            "{s:?}: march {t} analytic {}",
                            h.t
                        );
                        assert!((h.normal.length() - 1.0).abs() < 1e-9);
                        assert!(h.normal.dot(d) <= 1e-9, "normal faces the ray");
                    }
                    (None, None) => {}
                    (m, h) => {
                        // Only a grazing chord shorter than a few march steps may disagree.
                        let inside = (1..12_000)
                            .filter(|&i| s.contains(o + d * (i as f64 * step)))
                            .count();
                        assert!(
                            inside <= 3,
                            "{s:?}: march {m:?} analytic {h:?} ({inside} steps inside)"
                        );
                    }
                }
            }
        }
    }
}
