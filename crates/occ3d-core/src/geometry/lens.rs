//! Lens distortion of a camera: the OpenCV model that Waymo calibrations use (radial k1, k2, k3
//! and tangential p1, p2 on normalised image coordinates). [`Lens`] applies it, inverts it, and
//! knows the radius beyond which the polynomial folds back (`d(r * radial)/dr <= 0`), where
//! distorting a point would wrongly land it inside the image again.

use glam::{DMat3, DQuat, DVec3};

/// The coefficients of the distortion.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Distortion {
    pub k1: f64,
    pub k2: f64,
    pub p1: f64,
    pub p2: f64,
    pub k3: f64,
}

impl Distortion {
    /// Distorts normalised coordinates `(x, y)`.
    pub fn apply(&self, x: f64, y: f64) -> (f64, f64) {
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3));
        (
            x * radial + 2.0 * self.p1 * x * y + self.p2 * (r2 + 2.0 * x * x),
            y * radial + self.p1 * (r2 + 2.0 * y * y) + 2.0 * self.p2 * x * y,
        )
    }

    /// Undistorts by Newton's method on the 2x2 system (a few rounds reach 1e-15 inside the
    /// image; at most 30).
    pub fn invert(&self, xd: f64, yd: f64) -> (f64, f64) {
        let (mut x, mut y) = (xd, yd);
        for _ in 0..30 {
            let (fx, fy) = self.apply(x, y);
            let [[a, b], [c, d]] = self.jacobian(x, y);
            let det = a * d - b * c;
            if det == 0.0 || !det.is_finite() {
                break;
            }
            let (ex, ey) = (xd - fx, yd - fy);
            let (dx, dy) = ((d * ex - b * ey) / det, (a * ey - c * ex) / det);
            x += dx;
            y += dy;
            if dx.abs().max(dy.abs()) < 1e-15 {
                break;
            }
        }
        (x, y)
    }

    /// `[[dfx/dx, dfx/dy], [dfy/dx, dfy/dy]]` of [`Distortion::apply`].
    fn jacobian(&self, x: f64, y: f64) -> [[f64; 2]; 2] {
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3));
        let slope = self.k1 + r2 * (2.0 * self.k2 + r2 * 3.0 * self.k3);
        let cross = 2.0 * x * y * slope + 2.0 * self.p1 * x + 2.0 * self.p2 * y;
        [
            [
                radial + 2.0 * x * x * slope + 2.0 * self.p1 * y + 6.0 * self.p2 * x,
                cross,
            ],
            [
                cross,
                radial + 2.0 * y * y * slope + 6.0 * self.p1 * y + 2.0 * self.p2 * x,
            ],
        ]
    }

    /// Whether it is the identity.
    pub fn is_zero(&self) -> bool {
        *self == Distortion::default()
    }

    /// The squared radius where the radial mapping `r -> r (1 + k1 r^2 + k2 r^4 + k3 r^6)`
    /// first stops growing (searched up to r^2 = 16, which no camera's view reaches).
    fn fold_radius2(&self) -> f64 {
        let slope = |s: f64| 1.0 + s * (3.0 * self.k1 + s * (5.0 * self.k2 + s * 7.0 * self.k3));
        const LIMIT: f64 = 16.0;
        const STEPS: u32 = 4096;
        let mut lo = 0.0;
        for i in 1..=STEPS {
            let s = LIMIT * f64::from(i) / f64::from(STEPS);
            if slope(s) <= 0.0 {
                let mut hi = s;
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if slope(mid) > 0.0 {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                return lo;
            }
            lo = s;
        }
        LIMIT
    }
}

/// A non-zero [`Distortion`] with the radius inside which it is one-to-one (stored as its
/// coefficients alone).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(from = "Distortion", into = "Distortion")]
pub struct Lens {
    distortion: Distortion,
    fold_r2: f64,
}

impl From<Distortion> for Lens {
    fn from(distortion: Distortion) -> Lens {
        Lens {
            distortion,
            fold_r2: distortion.fold_radius2(),
        }
    }
}

impl From<Lens> for Distortion {
    fn from(lens: Lens) -> Distortion {
        lens.distortion
    }
}

impl Lens {
    /// `None` for the identity, so that pinhole cameras keep their exact pinhole arithmetic.
    pub fn new(distortion: Distortion) -> Option<Lens> {
        (!distortion.is_zero()).then(|| Lens::from(distortion))
    }

    /// The coefficients.
    pub fn distortion(&self) -> Distortion {
        self.distortion
    }

    /// Distorts `(x, y)`; `None` beyond the fold radius, where no pixel of the image looks.
    pub fn distort(&self, x: f64, y: f64) -> Option<(f64, f64)> {
        (x * x + y * y <= self.fold_r2).then(|| self.distortion.apply(x, y))
    }

    /// The undistorted normalised coordinates of distorted ones.
    pub fn undistort(&self, xd: f64, yd: f64) -> (f64, f64) {
        self.distortion.invert(xd, yd)
    }

    /// The direction, unit depth along the optical axis, of the ray through pixel `(u, v)` of a
    /// camera with inverse intrinsics `k_inv` and camera -> ego `rotation`:
    /// `R (undistort(K^-1 (u, v, 1)), 1)`.
    pub fn ray(&self, k_inv: &DMat3, rotation: DQuat, u: f64, v: f64) -> DVec3 {
        let n = *k_inv * DVec3::new(u, v, 1.0);
        let (x, y) = self.undistort(n.x, n.y);
        rotation * DVec3::new(x, y, 1.0)
    }

    /// Checks that the coefficients are finite.
    pub fn validate(&self) -> Result<(), String> {
        let d = self.distortion;
        if [d.k1, d.k2, d.p1, d.p2, d.k3].iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err("distortion coefficients must be finite".into())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The FRONT camera of the real Waymo frame in `../shared`.
    const WAYMO_FRONT: Distortion = Distortion {
        k1: 0.0404,
        k2: -0.33,
        p1: 0.001,
        p2: -0.0016,
        k3: 0.0,
    };

    #[test]
    fn the_fold_radius_is_where_the_radial_slope_vanishes() {
        // 1 + 3 k1 s + 5 k2 s^2 = 0, solved by hand for s > 0.
        let (k1, k2) = (WAYMO_FRONT.k1, WAYMO_FRONT.k2);
        let want = (-3.0 * k1 - ((3.0 * k1).powi(2) - 20.0 * k2).sqrt()) / (10.0 * k2);
        let got = WAYMO_FRONT.fold_radius2();
        assert!((got - want).abs() < 1e-9, "{got} vs {want}");
        let lens = Lens::new(WAYMO_FRONT).unwrap();
        assert!(lens.distort(0.5, 0.3).is_some());
        assert!(lens.distort(1.2, 0.0).is_none());
    }

    #[test]
    fn undistortion_inverts_distortion_over_the_image() {
        let lens = Lens::new(WAYMO_FRONT).unwrap();
        // The corners of a 1920x1280 image with f = 2044 reach r = 0.56.
        for &(x, y) in &[
            (0.47, 0.31),
            (-0.62, -0.35),
            (0.0, 0.0),
            (0.2, -0.1),
            (0.8, 0.1),
        ] {
            let (xd, yd) = lens.distort(x, y).unwrap();
            let (bx, by) = lens.undistort(xd, yd);
            assert!((bx - x).abs() < 1e-14 && (by - y).abs() < 1e-14, "{x} {y}");
        }
    }

    #[test]
    fn the_identity_is_no_lens() {
        assert!(Lens::new(Distortion::default()).is_none());
        assert!(Lens::new(WAYMO_FRONT).is_some());
    }
}
