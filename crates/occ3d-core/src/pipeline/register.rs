//! Stage 2a, sweep registration: before a keyframe's window is aggregated, each sweep's static
//! points are aligned to the keyframe's own sweep by point-to-plane ICP in the ground plane
//! (x, y and yaw, the degrees of freedom in which recorded ego poses drift). Misregistered sweeps
//! otherwise thicken every wall and vehicle by their pose error, which no later stage can undo.
//!
//! The target is the keyframe sweep's points on vertical structure: a point counts when its
//! neighbours within `register.neighbour_radius` span at least `register.min_height_span` in z
//! (so ground rings, which look like lines from above, are left out) and lie along a line in xy;
//! its normal is that line's horizontal normal. Both clouds are first thinned to one point per
//! `register.voxel_size` cube (the first in input order), as KISS-ICP does. Each iteration pairs
//! every source point with its nearest target point within the current correspondence distance (which
//! shrinks from `register.max_correspondence` to a third of it), weights the pair by
//! Geman-McClure on the point-to-line distance, and solves the 3 x 3 normal equations. A
//! correction larger than `register.max_translation` / `register.max_yaw_deg`, or with fewer
//! than `register.min_pairs` pairs, is rejected and the recorded pose kept. Sums run in point
//! order, so the result does not depend on the thread count.

use glam::{DQuat, DVec2, DVec3, Vec3};
use rustc_hash::{FxHashMap, FxHashSet};

use super::config::RegisterConfig;
use crate::geometry::Pose;

/// A rigid correction in the ground plane: `p -> R(yaw) p + t`, z unchanged.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlanarCorrection {
    /// Radians.
    pub yaw: f64,
    /// Metres.
    pub translation: DVec2,
}

impl PlanarCorrection {
    /// The correction as a function of points (the rotation computed once).
    pub fn transform(&self) -> impl Fn(Vec3) -> Vec3 + use<> {
        let (rotation, t) = (DVec2::from_angle(self.yaw), self.translation);
        move |p| {
            let q = rotation.rotate(DVec2::new(p.x as f64, p.y as f64)) + t;
            Vec3::new(q.x as f32, q.y as f32, p.z)
        }
    }

    /// The correction as a pose of the frame it corrects.
    pub fn pose(&self) -> Pose {
        Pose {
            rotation: DQuat::from_rotation_z(self.yaw),
            translation: DVec3::new(self.translation.x, self.translation.y, 0.0),
        }
    }

    /// The mean of `corrections` (yaw and translation averaged, exact to first order for the
    /// small corrections registration accepts); `None` when there are none.
    pub fn mean<'a>(
        corrections: impl IntoIterator<Item = &'a PlanarCorrection>,
    ) -> Option<PlanarCorrection> {
        let (mut sum, mut n) = (PlanarCorrection::default(), 0usize);
        for c in corrections {
            sum.yaw += c.yaw;
            sum.translation += c.translation;
            n += 1;
        }
        (n > 0).then(|| PlanarCorrection {
            yaw: sum.yaw / n as f64,
            translation: sum.translation / n as f64,
        })
    }

    /// `self` after `first`.
    fn after(&self, first: &PlanarCorrection) -> PlanarCorrection {
        PlanarCorrection {
            yaw: self.yaw + first.yaw,
            translation: DVec2::from_angle(self.yaw).rotate(first.translation) + self.translation,
        }
    }
}

/// Points bucketed in cubes of one search radius: a query visits the 27 cubes around it.
struct Buckets {
    cell: f32,
    cells: FxHashMap<(i32, i32, i32), Vec<u32>>,
    /// The cubes with a non-empty cube among their 27: a query elsewhere has no point near.
    reachable: FxHashSet<(i32, i32, i32)>,
}

impl Buckets {
    fn new(points: &[Vec3], radius: f32) -> Buckets {
        let mut cells: FxHashMap<(i32, i32, i32), Vec<u32>> = FxHashMap::default();
        for (i, &p) in points.iter().enumerate() {
            cells.entry(cube(p, radius)).or_default().push(i as u32);
        }
        let reachable = cells
            .keys()
            .flat_map(|&(x, y, z)| AROUND.map(|(dx, dy, dz)| (x + dx, y + dy, z + dz)))
            .collect();
        Buckets {
            cell: radius,
            cells,
            reachable,
        }
    }

    /// The nearest of `points` (the ones bucketed) within `reach` of `q`, ties by index. Of the
    /// 27 cubes around `q`'s, those farther from `q` than the nearest point found so far (or
    /// than `reach`) are not visited; `q`'s own cube is visited first.
    fn nearest(&self, points: &[Vec3], q: Vec3, reach: f32) -> Option<usize> {
        let (x, y, z) = cube(q, self.cell);
        if !self.reachable.contains(&(x, y, z)) {
            return None;
        }
        // How far `q` lies from its cube's lower and upper faces, less a slack far above the
        // rounding of `cube` (which may put a point a few ulps across a face).
        let slack = 1e-3 * self.cell;
        let lower = q - Vec3::new(x as f32, y as f32, z as f32) * self.cell;
        let gap = |d: i32, axis: usize| match d {
            -1 => (lower[axis] - slack).max(0.0),
            1 => (self.cell - lower[axis] - slack).max(0.0),
            _ => 0.0,
        };
        let mut best: Option<(f32, u32)> = None;
        let others = AROUND.into_iter().filter(|&o| o != (0, 0, 0));
        for (dx, dy, dz) in std::iter::once((0, 0, 0)).chain(others) {
            let limit = best.map_or(reach * reach, |b| b.0);
            let near2 = gap(dx, 0).powi(2) + gap(dy, 1).powi(2) + gap(dz, 2).powi(2);
            if near2 > limit {
                continue;
            }
            let Some(ids) = self.cells.get(&(x + dx, y + dy, z + dz)) else {
                continue;
            };
            for &i in ids {
                let d2 = points[i as usize].distance_squared(q);
                if d2 <= reach * reach && best.is_none_or(|b| (d2, i) < b) {
                    best = Some((d2, i));
                }
            }
        }
        best.map(|(_, i)| i as usize)
    }

    /// Calls `visit` with every point index in the 27 cubes around `q`.
    fn around(&self, q: Vec3, mut visit: impl FnMut(u32)) {
        let (x, y, z) = cube(q, self.cell);
        for (dx, dy, dz) in AROUND {
            if let Some(ids) = self.cells.get(&(x + dx, y + dy, z + dz)) {
                ids.iter().for_each(|&i| visit(i));
            }
        }
    }
}

/// A cube and the 26 around it, as offsets, x then y then z ascending.
pub(super) const AROUND: [(i32, i32, i32); 27] = {
    let mut out = [(0, 0, 0); 27];
    let mut c = 0;
    while c < 27 {
        out[c] = (c as i32 / 9 - 1, c as i32 / 3 % 3 - 1, c as i32 % 3 - 1);
        c += 1;
    }
    out
};

fn cube(p: Vec3, size: f32) -> (i32, i32, i32) {
    let c = (p / size).floor();
    (c.x as i32, c.y as i32, c.z as i32)
}

/// The keyframe's vertical structure: points with horizontal normals, bucketed.
pub struct RegistrationTarget {
    points: Vec<Vec3>,
    normals: Vec<DVec2>,
    buckets: Buckets,
}

impl RegistrationTarget {
    /// Picks the points of `cloud` on vertical structure.
    pub fn new(cloud: &[Vec3], config: &RegisterConfig) -> RegistrationTarget {
        let cloud = &downsample(cloud, config.voxel_size as f32);
        let radius = config.neighbour_radius as f32;
        let buckets = Buckets::new(cloud, radius);
        let mut near = Vec::new();
        let (mut points, mut normals) = (Vec::new(), Vec::new());
        for &p in cloud {
            near.clear();
            buckets.around(p, |i| {
                if cloud[i as usize].distance_squared(p) <= radius * radius {
                    near.push(i);
                }
            });
            if near.len() < 5 {
                continue;
            }
            let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
            let mut mean = DVec2::ZERO;
            for &i in &near {
                let q = cloud[i as usize];
                lo = lo.min(q.z);
                hi = hi.max(q.z);
                mean += DVec2::new(q.x as f64, q.y as f64);
            }
            if ((hi - lo) as f64) < config.min_height_span {
                continue;
            }
            mean /= near.len() as f64;
            let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
            for &i in &near {
                let q = cloud[i as usize];
                let d = DVec2::new(q.x as f64, q.y as f64) - mean;
                sxx += d.x * d.x;
                sxy += d.x * d.y;
                syy += d.y * d.y;
            }
            // Eigenvalues of the 2 x 2 covariance; the normal is the smaller one's vector.
            let half_trace = (sxx + syy) / 2.0;
            let root = (((sxx - syy) / 2.0).powi(2) + sxy * sxy).sqrt();
            let (big, small) = (half_trace + root, half_trace - root);
            if big <= 0.0 || small > 0.1 * big {
                continue;
            }
            let along = if sxy.abs() > 1e-12 {
                DVec2::new(big - syy, sxy)
            } else if sxx >= syy {
                DVec2::X
            } else {
                DVec2::Y
            };
            points.push(p);
            normals.push(along.normalize().perp());
        }
        let buckets = Buckets::new(&points, config.max_correspondence as f32);
        RegistrationTarget {
            points,
            normals,
            buckets,
        }
    }

    /// Whether no point qualified.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The correction that aligns `source` to the target, or `None` when registration is not
    /// trustworthy (too few pairs, or a correction beyond the configured bounds).
    pub fn align(&self, source: &[Vec3], config: &RegisterConfig) -> Option<PlanarCorrection> {
        if self.is_empty() {
            return None;
        }
        let sample = downsample(source, config.voxel_size as f32);
        let mut total = PlanarCorrection::default();
        let iterations = config.iterations.max(1);
        for it in 0..iterations {
            let shrink = 1.0 - (2.0 / 3.0) * it as f64 / (iterations - 1).max(1) as f64;
            let reach = config.max_correspondence * shrink;
            let scale2 = (reach / 3.0).powi(2);
            let mut ata = [[0.0f64; 3]; 3];
            let mut atb = [0.0f64; 3];
            let mut pairs = 0usize;
            let moved = total.transform();
            for &p0 in &sample {
                let p = moved(p0);
                let Some(j) = self.buckets.nearest(&self.points, p, reach as f32) else {
                    continue;
                };
                let (q, n) = (self.points[j], self.normals[j]);
                let d = DVec2::new((p.x - q.x) as f64, (p.y - q.y) as f64);
                let r = n.dot(d);
                let w = scale2 / (scale2 + r * r).powi(2) * scale2;
                let (px, py) = (p.x as f64, p.y as f64);
                let jac = [n.x, n.y, n.y * px - n.x * py];
                for a in 0..3 {
                    for b in 0..3 {
                        ata[a][b] += w * jac[a] * jac[b];
                    }
                    atb[a] -= w * jac[a] * r;
                }
                pairs += 1;
            }
            if pairs < config.min_pairs {
                return None;
            }
            let [tx, ty, yaw] = solve3(ata, atb)?;
            let step = PlanarCorrection {
                yaw,
                translation: DVec2::new(tx, ty),
            };
            total = step.after(&total);
            if step.translation.length() < 1e-4 && yaw.abs() < 1e-6 {
                break;
            }
        }
        let ok = total.translation.length() <= config.max_translation
            && total.yaw.abs() <= config.max_yaw_deg.to_radians();
        ok.then_some(total)
    }
}

/// The first point of `points` in each `voxel`-sized cube, in input order.
fn downsample(points: &[Vec3], voxel: f32) -> Vec<Vec3> {
    let mut seen = FxHashSet::default();
    points
        .iter()
        .copied()
        .filter(|&p| seen.insert(cube(p, voxel)))
        .collect()
}

/// Solves `a x = b` for a symmetric 3 x 3 `a` by Cramer's rule; `None` when singular.
fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    let scale = a.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    if scale == 0.0 || d.abs() < 1e-12 * scale.powi(3) {
        return None;
    }
    let mut x = [0.0; 3];
    for (k, xk) in x.iter_mut().enumerate() {
        let mut m = a;
        for r in 0..3 {
            m[r][k] = b[r];
        }
        *xk = det(m) / d;
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    #[test]
    fn nearest_matches_brute_force() {
        let mut r = Rng::new(3);
        let mut at = |span: f64| (r.f64() * span - span / 2.0) as f32;
        let mut points: Vec<Vec3> = (0..3000)
            .map(|_| Vec3::new(at(8.0), at(8.0), at(2.0)))
            .collect();
        // Duplicates (ties go to the lower index) and points on the cubes' faces.
        points.extend_from_within(..50);
        points.extend(
            (0..40).map(|i| Vec3::new(0.6 * (i % 5) as f32, 0.6 * (i / 5) as f32 - 2.4, 0.0)),
        );
        let buckets = Buckets::new(&points, 0.6);
        let queries: Vec<Vec3> = (0..4000)
            .map(|_| Vec3::new(at(9.0), at(9.0), at(3.0)))
            .collect();
        let faces =
            (0..40).map(|i| Vec3::new(0.6 * (i % 5) as f32 + 0.3, 0.6 * (i / 5) as f32 - 2.4, 0.0));
        for q in queries.into_iter().chain(faces) {
            for reach in [0.6f32, 0.35, 0.2] {
                let want = (0..points.len())
                    .map(|i| (points[i].distance_squared(q), i))
                    .filter(|&(d2, _)| d2 <= reach * reach)
                    .min_by(|a, b| a.partial_cmp(b).unwrap())
                    .map(|(_, i)| i);
                assert_eq!(
                    buckets.nearest(&points, q, reach),
                    want,
                    "{q} reach {reach}"
                );
            }
        }
    }

    /// Two walls meeting at a corner and a flat ground, sampled densely; `shift` moves them.
    fn street(shift: &PlanarCorrection, offset: f32) -> Vec<Vec3> {
        let mut pts = Vec::new();
        for a in 0..200 {
            for h in 0..10 {
                let (s, z) = (a as f32 * 0.1 + offset, h as f32 * 0.25);
                pts.push(Vec3::new(s - 5.0, 8.0, z));
                pts.push(Vec3::new(-6.0, s - 6.0, z));
                pts.push(Vec3::new(7.0 + 0.3 * s, s - 9.0, z));
            }
            for g in 0..20 {
                pts.push(Vec3::new(a as f32 * 0.1 - 5.0, g as f32 * 0.4 - 4.0, 0.0));
            }
        }
        pts.into_iter().map(shift.transform()).collect()
    }

    #[test]
    fn recovers_a_planar_pose_error_and_ignores_the_ground() {
        let config = RegisterConfig::default();
        let target = RegistrationTarget::new(&street(&PlanarCorrection::default(), 0.0), &config);
        assert!(!target.is_empty());
        let error = PlanarCorrection {
            yaw: 0.4f64.to_radians(),
            translation: DVec2::new(0.15, -0.1),
        };
        // The source samples the walls at other places along them, as another sweep would.
        let source = street(&error, 0.05);
        let c = target.align(&source, &config).expect("registers");
        let fixed = c.after(&error);
        assert!(
            fixed.yaw.abs() < 0.02f64.to_radians(),
            "yaw left {}",
            fixed.yaw
        );
        assert!(fixed.translation.length() < 0.01, "{:?}", fixed.translation);
    }

    #[test]
    fn a_correction_beyond_the_bounds_is_rejected() {
        let config = RegisterConfig::default();
        let target = RegistrationTarget::new(&street(&PlanarCorrection::default(), 0.0), &config);
        let far = PlanarCorrection {
            yaw: 0.0,
            translation: DVec2::new(20.0, 20.0),
        };
        assert_eq!(
            target.align(&street(&far, 0.0), &config),
            None,
            "no overlap"
        );
        let small = PlanarCorrection {
            yaw: 0.0,
            translation: DVec2::new(0.15, -0.1),
        };
        let strict = RegisterConfig {
            max_translation: 0.05,
            ..config
        };
        assert!(target.align(&street(&small, 0.05), &config).is_some());
        assert_eq!(
            target.align(&street(&small, 0.05), &strict),
            None,
            "too large"
        );
        assert_eq!(
            RegistrationTarget::new(&[], &config).align(&street(&far, 0.0), &config),
            None
        );
    }
}
