//! RayIoU's rays as SparseOcc casts them (`loaders/ray_metrics.py` and the CUDA kernel
//! `render_forward` of `lib/dvr/dvr.cu`, MCG-NJU/SparseOcc at `af4d9df`), the definition behind
//! published RayIoU figures. Its conventions, each followed here:
//!
//! - Origins and ray end points (origin + unit direction, in metres) are taken to voxel units,
//!   `(p - range_min) / voxel_size` with both constants in float32, and rounded to float32;
//!   the directions themselves are float32 (`generate_lidar_rays`).
//! - The start voxel is the truncation toward zero of the origin in voxel units (`int(xo)`),
//!   so an origin on a voxel face starts in the voxel above it, and one just outside the grid
//!   may start inside it.
//! - The walk is Amanatides-Woo in float64 on the unit direction in voxel units. The first
//!   voxel counts even when the ray leaves it at once: a ray towards `-y` from `y = 100.0`
//!   leaves voxel 100 after length 0, and hits it at depth 0 when it is occupied.
//! - Ties between the axes' next crossings go to the later axis (`x < y` strictly for x, then
//!   `y < z` strictly for y, else z).
//! - A voxel's depth is where the ray leaves it; the walk stops once it has left the grid, or
//!   after 1001 steps (`MAX_STEP`), outside voxels included.
//! - The first occupied voxel (class not free) gives the class and depth; with none, the last
//!   voxel inside the grid does (free, the grid-exit depth). A ray that never enters the grid
//!   keeps the kernel's initial values: the class of voxel `(0, 0, 0)` and depth `-1`.
//! - Depths are float32: the kernel's float64 depth rounded, times the float32 voxel size; the
//!   depth error `|d_pred - d_gt|` is a float32 difference, compared with each threshold.
//!
//! The kernel scales depths by one voxel size, which only makes sense for cubic voxels; on
//! other grids each ray's depth is scaled by its direction's length in metres per voxel unit.

use glam::DVec3;

use crate::grid::GridSpec;

/// The kernel's `MAX_STEP`: a walk ends after this many steps and one more.
const MAX_STEP: u32 = 1000;

/// One ray, set up as the kernel sets it up.
#[derive(Clone, Copy, Debug)]
struct KernelRay {
    voxel: [i64; 3],
    step: [i64; 3],
    t_max: [f64; 3],
    t_delta: [f64; 3],
    /// Metres per voxel unit along the ray, as float32.
    scale: f32,
}

/// `(p - min) / size` per axis with float32 constants, rounded to float32 (the Python side).
fn to_voxel_units(p: DVec3, min: [f32; 3], size: [f32; 3]) -> [f64; 3] {
    let p = p.to_array();
    std::array::from_fn(|k| ((p[k] - min[k] as f64) / size[k] as f64) as f32 as f64)
}

/// A grid's constants as the reference holds them.
#[derive(Clone, Copy, Debug)]
pub struct KernelGrid {
    min: [f32; 3],
    size: [f32; 3],
    dims: [i64; 3],
    cubic: bool,
}

impl KernelGrid {
    /// The float32 constants of `grid`.
    pub fn new(grid: &GridSpec) -> KernelGrid {
        let size = grid.voxel_size.map(|s| s as f32);
        KernelGrid {
            min: grid.min.map(|m| m as f32),
            size,
            dims: grid.dims.map(|n| n as i64),
            cubic: size[0] == size[1] && size[1] == size[2],
        }
    }

    /// The kernel's set-up of the ray from `origin` along the unit `dir` (both in metres).
    fn ray(&self, origin: DVec3, dir: DVec3) -> KernelRay {
        let dir32 = DVec3::from(dir.to_array().map(|c| c as f32 as f64));
        let o = to_voxel_units(origin, self.min, self.size);
        let e = to_voxel_units(origin + dir32, self.min, self.size);
        let r = [e[0] - o[0], e[1] - o[1], e[2] - o[2]];
        let len = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
        let d = r.map(|c| c / len);
        let voxel = o.map(|c| c as i64);
        let step = d.map(|c| if c >= 0.0 { 1 } else { -1 });
        let t_max = std::array::from_fn(|k| {
            if d[k] != 0.0 {
                let boundary = (voxel[k] + i64::from(step[k] > 0)) as f64;
                (boundary - o[k]) / d[k]
            } else {
                f64::MAX
            }
        });
        let t_delta = std::array::from_fn(|k| {
            if d[k] != 0.0 {
                step[k] as f64 / d[k]
            } else {
                f64::MAX
            }
        });
        let scale = if self.cubic {
            self.size[0]
        } else {
            let m: [f64; 3] = std::array::from_fn(|k| d[k] * self.size[k] as f64);
            (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt() as f32
        };
        KernelRay {
            voxel,
            step,
            t_max,
            t_delta,
            scale,
        }
    }

    fn flat(&self, v: [i64; 3]) -> Option<usize> {
        let inside = (0..3).all(|k| 0 <= v[k] && v[k] < self.dims[k]);
        inside.then(|| ((v[0] * self.dims[1] + v[1]) * self.dims[2] + v[2]) as usize)
    }
}

/// Where one ray stops in one grid: the class it reports and its float32 depth in metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stop {
    /// The class of the first occupied voxel, or of the last voxel walked when none is.
    pub class: u8,
    /// Where the ray leaves that voxel, in metres (float32, as the reference keeps it).
    pub depth: f32,
    /// That voxel (flat index), where the reference reads other per-voxel values such as flow;
    /// `None` when the ray never enters the grid.
    pub voxel: Option<usize>,
}

/// Casts the ray from `origin` along the unit `dir` into each of `grids` (the same grid's
/// ground truth and prediction, say), walking once, and returns where it stops in each.
pub fn cast<const N: usize>(
    grid: &KernelGrid,
    grids: [&[u8]; N],
    free: u8,
    origin: DVec3,
    dir: DVec3,
) -> [Stop; N] {
    let mut ray = grid.ray(origin, dir);
    let mut hit: [Option<(usize, f64)>; N] = [None; N];
    let mut last: Option<(usize, f64)> = None;
    let mut steps = 0;
    loop {
        let inside = grid.flat(ray.voxel);
        if inside.is_none() && last.is_some() {
            break;
        }
        let axis = if ray.t_max[0] < ray.t_max[1] {
            if ray.t_max[0] < ray.t_max[2] { 0 } else { 2 }
        } else if ray.t_max[1] < ray.t_max[2] {
            1
        } else {
            2
        };
        let exit = ray.t_max[axis];
        ray.voxel[axis] += ray.step[axis];
        ray.t_max[axis] += ray.t_delta[axis];
        if let Some(flat) = inside {
            last = Some((flat, exit));
            for (h, g) in hit.iter_mut().zip(grids) {
                if h.is_none() && g[flat] != free {
                    *h = Some((flat, exit));
                }
            }
            if hit.iter().all(Option::is_some) {
                break;
            }
        }
        steps += 1;
        if steps > MAX_STEP {
            break;
        }
    }
    std::array::from_fn(|i| {
        let (flat, depth) = match (hit[i], last) {
            (Some(h), _) | (None, Some(h)) => (Some(h.0), h.1 as f32),
            (None, None) => (None, -1.0),
        };
        Stop {
            class: grids[i][flat.unwrap_or(0)],
            depth: depth * ray.scale,
            voxel: flat,
        }
    })
}

/// Whether two depths agree within `threshold` metres, as the reference compares them: a
/// float32 difference, strictly below.
pub fn within(a: f32, b: f32, threshold: f64) -> bool {
    ((a - b).abs() as f64) < threshold
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line_grid(n: usize) -> GridSpec {
        GridSpec {
            min: [0.0, 0.0, 0.0],
            voxel_size: [0.4; 3],
            dims: [n, n, 4],
        }
    }

    #[test]
    fn an_origin_on_a_face_starts_in_the_voxel_above_and_counts_it_at_depth_zero() {
        // The origin's y is exactly 2.0 voxels (0.8 m); voxel (2, 2, 1) holds it.
        let g = line_grid(5);
        let kg = KernelGrid::new(&g);
        let free = 9;
        let mut sem = vec![free; g.len()];
        sem[g.flat([2, 2, 1])] = 4;
        let o = DVec3::new(1.0, 0.8, 0.6);
        // Towards -y the ray leaves voxel 2 after zero length: a hit at depth 0.
        let [s] = cast(&kg, [&sem], free, o, -DVec3::Y);
        assert_eq!(
            s,
            Stop {
                class: 4,
                depth: 0.0,
                voxel: Some(g.flat([2, 2, 1])),
            }
        );
        // Towards +y it leaves the same voxel one voxel later, at 0.4 m.
        let [s] = cast(&kg, [&sem], free, o, DVec3::Y);
        assert_eq!((s.class, s.depth), (4, 0.4));
    }

    #[test]
    fn no_hit_reports_free_at_the_grid_exit() {
        let g = line_grid(5);
        let kg = KernelGrid::new(&g);
        let sem = vec![9u8; g.len()];
        let [s] = cast(&kg, [&sem], 9, DVec3::new(1.0, 1.0, 0.6), DVec3::X);
        assert_eq!(s.class, 9);
        assert!((s.depth - 1.0).abs() < 1e-6, "{}", s.depth);
    }

    #[test]
    fn a_ray_that_never_enters_keeps_the_kernels_initial_values() {
        let g = line_grid(5);
        let kg = KernelGrid::new(&g);
        let mut sem = vec![9u8; g.len()];
        sem[0] = 3;
        // Above the grid, pointing up: never inside.
        let [s] = cast(&kg, [&sem], 9, DVec3::new(1.0, 1.0, 3.0), DVec3::Z);
        assert_eq!(s.class, 3);
        assert_eq!(s.depth, -0.4);
    }

    #[test]
    fn truncation_puts_an_origin_just_below_zero_into_voxel_zero() {
        // x = -0.1 voxel units truncates to 0: the ray starts inside the grid.
        let g = line_grid(5);
        let kg = KernelGrid::new(&g);
        let mut sem = vec![9u8; g.len()];
        sem[g.flat([0, 1, 1])] = 2;
        let [s] = cast(&kg, [&sem], 9, DVec3::new(-0.04, 0.6, 0.6), DVec3::Y);
        assert_eq!(s.class, 2);
    }

    #[test]
    fn a_tie_between_axes_goes_to_the_later_axis() {
        // From a voxel centre along the xy diagonal both crossings tie; the kernel steps y
        // first, so the ray passes through (1, 2) and not (2, 1).
        let g = line_grid(5);
        let kg = KernelGrid::new(&g);
        let mut via_y = vec![9u8; g.len()];
        via_y[g.flat([1, 2, 1])] = 5;
        let mut via_x = vec![9u8; g.len()];
        via_x[g.flat([2, 1, 1])] = 6;
        // Centre of voxel (1, 1, 1), in metres: 0.6; a diagonal exactly representable.
        let d = DVec3::new(1.0, 1.0, 0.0).normalize();
        let o = DVec3::new(0.6, 0.6, 0.6);
        let [a, b] = cast(&kg, [&via_y, &via_x], 9, o, d);
        // Rounding the diagonal to float32 may tip the tie; both outcomes come from the
        // kernel's own arithmetic, so check the exact tie with a direction whose float32 is
        // symmetric: x and y are rounded alike, so the tie stays.
        assert_eq!(d.x as f32, d.y as f32);
        assert_eq!(a.class, 5, "the tie goes to y");
        assert_eq!(b.class, 9, "(2, 1) is never walked");
    }

    #[test]
    fn depths_compare_in_float32() {
        // 1 - 2^-30 is below 1 in float64, but its float32 difference rounds to 1.0, which is
        // not below a 1 m threshold.
        let tiny = 2f32.powi(-30);
        assert!(1.0 - (tiny as f64) < 1.0);
        assert!(!within(1.0, tiny, 1.0));
        assert!(within(0.999_9, 0.0, 1.0));
    }
}
