//! Stage 4c, ground surfaces: TSDF fails on the ground (rays graze it), so the ground classes are
//! fitted instead. A uniform virtual xy grid (`ground.cell_size`) covers the target range; each
//! cell fits a plane `z = a + b x + c y` by least squares to the ground points within
//! `ground.radius` of its centre (where fewer than `ground.min_points` lie within it, the
//! smallest of the doubled radii up to `ground.max_radius` that holds enough, with points in
//! all four quadrants around the centre), rejects fits with too few points or an RMS residual
//! above `ground.max_rms`, and samples the plane over its own square at `mesh.sample_spacing`.

use glam::{DMat3, DVec3, Vec3};
use rayon::prelude::*;

use super::config::GroundConfig;
use super::knn::majority;
use crate::taxonomy::{FLAT_CLASSES, Taxonomy};

/// Which class ids of a taxonomy are ground (its [`FLAT_CLASSES`]: driveable surface, other
/// flat, sidewalk and terrain in Occ3D-nuScenes; road and walkable in Occ3D-Waymo).
#[derive(Clone, Copy, Debug)]
pub struct GroundClasses([bool; 256]);

impl GroundClasses {
    /// The ground classes of `taxonomy`.
    pub fn of(taxonomy: &Taxonomy) -> GroundClasses {
        let mut set = [false; 256];
        for id in FLAT_CLASSES.iter().filter_map(|n| taxonomy.id_of(n)) {
            set[id as usize] = true;
        }
        GroundClasses(set)
    }

    /// Whether `class` is a ground class.
    pub fn contains(&self, class: u8) -> bool {
        self.0[class as usize]
    }
}

/// A least-squares plane `z = a + b (x - cx) + c (y - cy)` through `points` around `(cx, cy)`,
/// with its RMS residual; `None` when the points do not fix a plane.
pub fn fit_plane(points: &[Vec3], cx: f64, cy: f64) -> Option<([f64; 3], f64)> {
    if points.len() < 3 {
        return None;
    }
    let mut ata = DMat3::ZERO;
    let mut atb = DVec3::ZERO;
    for p in points {
        let r = DVec3::new(1.0, p.x as f64 - cx, p.y as f64 - cy);
        ata += DMat3::from_cols(r * r.x, r * r.y, r * r.z);
        atb += r * p.z as f64;
    }
    if ata.determinant().abs() < 1e-9 * (points.len() as f64).powi(3) {
        return None;
    }
    let coef = ata.inverse() * atb;
    let sse: f64 = points
        .iter()
        .map(|p| {
            let z = coef.x + coef.y * (p.x as f64 - cx) + coef.z * (p.y as f64 - cy);
            (p.z as f64 - z).powi(2)
        })
        .sum();
    Some((coef.to_array(), (sse / points.len() as f64).sqrt()))
}

/// The radii a cell's fit tries in turn: `radius`, doubled while below `max_radius`, and
/// `max_radius` last.
fn fit_radii(config: &GroundConfig) -> Vec<f64> {
    let mut radius = config.radius;
    let mut radii = vec![radius];
    while radius < config.max_radius {
        radius = (2.0 * radius).min(config.max_radius);
        radii.push(radius);
    }
    radii
}

/// The ground points' indices binned by the xy cell of the fitting grid they fall in (a
/// counting sort, index order kept in each bin), with a summed-area table of the bins' counts.
struct Bins {
    x0: f64,
    y0: f64,
    cell: f64,
    nx: usize,
    ny: usize,
    /// Bin `b`'s indices are `order[start[b]..start[b + 1]]`.
    start: Vec<u32>,
    order: Vec<u32>,
    /// `sat[i * (ny + 1) + j]`: the points of the bins below `i` in x and `j` in y.
    sat: Vec<u32>,
}

impl Bins {
    /// Bins `points` over `area` grown by `margin`; points outside are left out (no cell centre
    /// of the area is within `margin` of them).
    fn new(points: &[Vec3], area: [f64; 4], margin: f64, cell: f64) -> Bins {
        let (x0, y0) = (area[0] - margin, area[1] - margin);
        let nx = ((area[2] + margin - x0) / cell).ceil() as usize + 1;
        let ny = ((area[3] + margin - y0) / cell).ceil() as usize + 1;
        let bin_of = |p: &Vec3| {
            let i = ((p.x as f64 - x0) / cell).floor();
            let j = ((p.y as f64 - y0) / cell).floor();
            let inside = i >= 0.0 && j >= 0.0 && (i as usize) < nx && (j as usize) < ny;
            inside.then(|| i as usize * ny + j as usize)
        };
        let mut start = vec![0u32; nx * ny + 1];
        for b in points.iter().filter_map(bin_of) {
            start[b + 1] += 1;
        }
        let mut sat = vec![0u32; (nx + 1) * (ny + 1)];
        for i in 0..nx {
            for j in 0..ny {
                sat[(i + 1) * (ny + 1) + j + 1] =
                    start[i * ny + j + 1] + sat[i * (ny + 1) + j + 1] + sat[(i + 1) * (ny + 1) + j]
                        - sat[i * (ny + 1) + j];
            }
        }
        for b in 0..nx * ny {
            start[b + 1] += start[b];
        }
        let mut next = start.clone();
        let mut order = vec![0u32; start[nx * ny] as usize];
        for (i, b) in points
            .iter()
            .enumerate()
            .filter_map(|(i, p)| Some((i, bin_of(p)?)))
        {
            order[next[b] as usize] = i as u32;
            next[b] += 1;
        }
        Bins {
            x0,
            y0,
            cell,
            nx,
            ny,
            start,
            order,
            sat,
        }
    }

    /// The bin of `(x, y)`.
    fn bin(&self, x: f64, y: f64) -> (i64, i64) {
        (
            ((x - self.x0) / self.cell).floor() as i64,
            ((y - self.y0) / self.cell).floor() as i64,
        )
    }

    /// Points in the bins `i0..=i1` x `j0..=j1` (clipped to the bins).
    fn count(&self, (i0, i1): (i64, i64), (j0, j1): (i64, i64)) -> u32 {
        let clip = |v: i64, n: usize| v.clamp(0, n as i64) as usize;
        let (i0, i1) = (clip(i0, self.nx), clip(i1 + 1, self.nx));
        let (j0, j1) = (clip(j0, self.ny), clip(j1 + 1, self.ny));
        if i0 >= i1 || j0 >= j1 {
            return 0;
        }
        let at = |i: usize, j: usize| self.sat[i * (self.ny + 1) + j];
        at(i1, j1) + at(i0, j0) - at(i0, j1) - at(i1, j0)
    }

    /// Whether each of the four blocks of bins that touch the centre's bin at a corner, `n`
    /// bins a side for `radius`, holds a point: a grown radius then fills a gap between LiDAR
    /// rings, with ground on every side, and does not extend the ground past its edge.
    fn surround(&self, cx: f64, cy: f64, radius: f64) -> bool {
        let (ci, cj) = self.bin(cx, cy);
        let n = (radius / self.cell).ceil() as i64;
        let (west, east) = ((ci - n, ci - 1), (ci + 1, ci + n));
        let (south, north) = ((cj - n, cj - 1), (cj + 1, cj + n));
        [(west, south), (west, north), (east, south), (east, north)]
            .into_iter()
            .all(|(i, j)| self.count(i, j) > 0)
    }

    /// The points in the square of bins that [`Bins::within`] searches: at least as many as
    /// lie within `radius`.
    fn around(&self, cx: f64, cy: f64, radius: f64) -> u32 {
        let (ci, cj) = self.bin(cx, cy);
        let n = (radius / self.cell).ceil() as i64;
        self.count((ci - n, ci + n), (cj - n, cj + n))
    }

    /// The indices of the points within `radius` of `(cx, cy)` in xy, bin by bin.
    fn within(&self, points: &[Vec3], cx: f64, cy: f64, radius: f64, out: &mut Vec<u32>) {
        out.clear();
        let (q, r2) = (
            Vec3::new(cx as f32, cy as f32, 0.0),
            (radius * radius) as f32,
        );
        let (ci, cj) = self.bin(cx, cy);
        let n = (radius / self.cell).ceil() as i64;
        for i in (ci - n).max(0)..=(ci + n).min(self.nx as i64 - 1) {
            for j in (cj - n).max(0)..=(cj + n).min(self.ny as i64 - 1) {
                let b = i as usize * self.ny + j as usize;
                let run = &self.order[self.start[b] as usize..self.start[b + 1] as usize];
                out.extend(run.iter().copied().filter(|&p| {
                    let p = points[p as usize];
                    Vec3::new(p.x, p.y, 0.0).distance_squared(q) <= r2
                }));
            }
        }
    }
}

/// The most points a grown fit keeps.
const GROWN_FIT_POINTS: usize = 128;

/// A sample of a fitted ground plane, with its label where its fit chose it.
pub struct GroundSample {
    /// Where it lies.
    pub position: Vec3,
    /// `None` for a fit within `ground.radius`, whose samples are labelled by KNN over all the
    /// ground points; a grown fit's samples take the majority label of their `k` nearest
    /// (ties by index) among the fit's points, the only ground points in reach.
    pub label: Option<u8>,
}

/// Samples of fitted ground planes over `[xmin, ymin, xmax, ymax]`; `labels` are the ground
/// points' and `k` the vote's size.
pub fn fit_ground(
    ground: &[Vec3],
    labels: &[u8],
    area: [f64; 4],
    config: &GroundConfig,
    spacing: f64,
    k: usize,
) -> Vec<GroundSample> {
    let cell = config.cell_size;
    let radii = fit_radii(config);
    let bins = Bins::new(ground, area, config.max_radius, cell);
    let nx = ((area[2] - area[0]) / cell).round().max(0.0) as usize;
    let ny = ((area[3] - area[1]) / cell).round().max(0.0) as usize;
    let per = ((cell / spacing).ceil() as usize).max(1);
    (0..nx * ny)
        .into_par_iter()
        .map_init(Vec::new, |near, c| {
            let (cx, cy) = (
                area[0] + (c / ny) as f64 * cell + cell / 2.0,
                area[1] + (c % ny) as f64 * cell + cell / 2.0,
            );
            let fit_at = radii.iter().enumerate().position(|(i, &radius)| {
                // Most cells that find too few points find them in bins with too few (under
                // buildings, beyond the scan): counted from the table, not gathered.
                if (bins.around(cx, cy, radius) as usize) < config.min_points
                    || (i > 0 && !bins.surround(cx, cy, radius))
                {
                    return false;
                }
                bins.within(ground, cx, cy, radius, near);
                near.len() >= config.min_points
            });
            let Some(fit_at) = fit_at else {
                return Vec::new();
            };
            if fit_at > 0 && near.len() > GROWN_FIT_POINTS {
                // A grown fit is for sparse ground; in a dense hole (under a car) an even
                // thinning of its points fixes the same plane.
                let stride = near.len().div_ceil(GROWN_FIT_POINTS);
                let kept: Vec<u32> = near.iter().copied().step_by(stride).collect();
                *near = kept;
            }
            let points: Vec<Vec3> = near.iter().map(|&i| ground[i as usize]).collect();
            let Some((coef, rms)) = fit_plane(&points, cx, cy) else {
                return Vec::new();
            };
            if rms > config.max_rms {
                return Vec::new();
            }
            let mut out = Vec::with_capacity(per * per);
            let mut by_distance = Vec::new();
            for i in 0..per {
                for j in 0..per {
                    let dx = (i as f64 + 0.5) / per as f64 * cell - cell / 2.0;
                    let dy = (j as f64 + 0.5) / per as f64 * cell - cell / 2.0;
                    let z = coef[0] + coef[1] * dx + coef[2] * dy;
                    let position = DVec3::new(cx + dx, cy + dy, z).as_vec3();
                    let label = (fit_at > 0)
                        .then(|| nearest_vote(position, near, ground, labels, k, &mut by_distance));
                    out.push(GroundSample { position, label });
                }
            }
            out
        })
        .flatten()
        .collect()
}

/// The majority label of the `k` points of `candidates` nearest to `q` (ties by index).
fn nearest_vote(
    q: Vec3,
    candidates: &[u32],
    points: &[Vec3],
    labels: &[u8],
    k: usize,
    by_distance: &mut Vec<(u32, u32)>,
) -> u8 {
    by_distance.clear();
    // Squared distances are not negative, so their bits order as they do.
    by_distance.extend(
        candidates
            .iter()
            .map(|&i| (points[i as usize].distance_squared(q).to_bits(), i)),
    );
    let k = k.min(by_distance.len());
    if k < by_distance.len() {
        by_distance.select_nth_unstable(k);
    }
    majority(by_distance[..k].iter().map(|&(_, i)| labels[i as usize]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tilted_plane_is_recovered_exactly() {
        let points: Vec<Vec3> = (0..50)
            .map(|i| {
                let (x, y) = ((i % 7) as f32 * 0.1, (i / 7) as f32 * 0.1);
                Vec3::new(x, y, 0.2 + 0.05 * x - 0.1 * y)
            })
            .collect();
        let (coef, rms) = fit_plane(&points, 0.0, 0.0).unwrap();
        assert!((coef[0] - 0.2).abs() < 1e-6 && (coef[1] - 0.05).abs() < 1e-6);
        assert!((coef[2] + 0.1).abs() < 1e-6 && rms < 1e-6);
        let line: Vec<Vec3> = (0..5).map(|i| Vec3::new(i as f32, 0.0, 0.0)).collect();
        assert!(
            fit_plane(&line, 0.0, 0.0).is_none(),
            "collinear points fix no plane"
        );
    }

    use crate::rng::Rng;

    fn config(radius: f64, max_radius: f64) -> GroundConfig {
        GroundConfig {
            radius,
            max_radius,
            ..GroundConfig::default()
        }
    }

    #[test]
    fn the_radii_double_up_to_the_largest() {
        assert_eq!(fit_radii(&config(0.8, 6.4)), vec![0.8, 1.6, 3.2, 6.4]);
        assert_eq!(fit_radii(&config(0.8, 5.0)), vec![0.8, 1.6, 3.2, 5.0]);
        assert_eq!(fit_radii(&config(0.8, 0.8)), vec![0.8]);
    }

    #[test]
    fn bins_find_what_a_brute_force_search_finds() {
        let mut r = Rng::new(5);
        let area = [-4.0, -4.0, 4.0, 4.0];
        // Points beyond the area and its margin too, and on bin edges.
        let mut points: Vec<Vec3> = (0..3000)
            .map(|_| Vec3::new(r.range(-9.0, 9.0) as f32, r.range(-9.0, 9.0) as f32, 0.1))
            .collect();
        points.extend((0..40).map(|i| Vec3::new(-4.0 + 0.4 * (i % 20) as f32, 0.4, 0.0)));
        let bins = Bins::new(&points, area, 2.0, 0.4);
        let mut near = Vec::new();
        for _ in 0..300 {
            let (cx, cy) = (r.range(-4.0, 4.0), r.range(-4.0, 4.0));
            let radius = r.range(0.1, 2.0);
            bins.within(&points, cx, cy, radius, &mut near);
            near.sort_unstable();
            let q = Vec3::new(cx as f32, cy as f32, 0.0);
            let r2 = (radius * radius) as f32;
            let brute: Vec<u32> = (0..points.len() as u32)
                .filter(|&i| {
                    let p = points[i as usize];
                    Vec3::new(p.x, p.y, 0.0).distance_squared(q) <= r2
                })
                .collect();
            assert_eq!(near, brute);
            assert!(bins.around(cx, cy, radius) as usize >= near.len());
            // Each quadrant block, counted one by one.
            let (ci, cj) = bins.bin(cx, cy);
            let n = (radius / 0.4).ceil() as i64;
            let block = |di: i64, dj: i64| {
                points.iter().any(|p| {
                    let (i, j) = bins.bin(p.x as f64, p.y as f64);
                    let inside =
                        (0..bins.nx as i64).contains(&i) && (0..bins.ny as i64).contains(&j);
                    let side = |d: i64, c: i64, v: i64| match d {
                        1 => (c + 1..=c + n).contains(&v),
                        _ => (c - n..c).contains(&v),
                    };
                    inside && side(di, ci, i) && side(dj, cj, j)
                })
            };
            let all = block(1, 1) && block(1, -1) && block(-1, 1) && block(-1, -1);
            assert_eq!(bins.surround(cx, cy, radius), all);
        }
    }

    /// Ground rings at z = 0.1, bands of three lines 0.1 m apart centred every `gap` metres in
    /// x from -3 to 3, over |y| <= 2; no ground beyond.
    fn rings(gap: f32) -> (Vec<Vec3>, Vec<u8>) {
        let mut points = Vec::new();
        let mut x = -3.0f32;
        while x <= 3.0 {
            for line in [-0.1, 0.0, 0.1] {
                for j in 0..=80 {
                    points.push(Vec3::new(x + line, -2.0 + 0.05 * j as f32, 0.1));
                }
            }
            x += gap;
        }
        let labels = vec![24; points.len()];
        (points, labels)
    }

    #[test]
    fn a_grown_fit_fills_the_gap_between_rings_and_stops_at_the_edge() {
        let (points, labels) = rings(3.0);
        let area = [-2.8, -1.2, 5.2, 1.2];
        let samples = |max_radius| {
            let c = config(0.8, max_radius);
            fit_ground(&points, &labels, area, &c, 0.1, 5)
        };
        // The cells (0.4 m wide in x) that got samples, by index of their x.
        let covered = |s: &[GroundSample]| {
            let mut xs: Vec<i32> = s
                .iter()
                .map(|s| (s.position.x / 0.4).floor() as i32)
                .collect();
            xs.sort_unstable();
            xs.dedup();
            xs
        };
        let near_only = samples(0.8);
        let grown = samples(3.2);
        assert!(near_only.iter().all(|s| s.label.is_none()));
        // Rings at -3, 0 and 3: the cells centred at +-1.4 are out of the near fits' reach ...
        for x in [-1.4f32, 1.4] {
            let cell = (x / 0.4).floor() as i32;
            assert!(!covered(&near_only).contains(&cell), "{x}");
        }
        // ... and the grown fit fills every cell between the first ring and the last, on the
        // rings' plane and with their label, ...
        assert_eq!(covered(&grown)[..15], (-7..8).collect::<Vec<i32>>()[..]);
        assert!(grown.iter().any(|s| s.label.is_some()));
        for s in grown.iter().filter(|s| s.label.is_some()) {
            assert!((s.position.z - 0.1).abs() < 1e-5 && s.label == Some(24));
            assert!(s.position.x.abs() < 3.0);
        }
        // ... but adds nothing past the last ring, where there is ground on one side only.
        let beyond = |s: &[GroundSample]| s.iter().filter(|s| s.position.x > 3.0).count();
        assert_eq!(beyond(&grown), beyond(&near_only));
    }
}
