//! The LiDAR and camera visibility passes exactly as they were before they were sped up (issue
//! 15), frozen here as the baseline the benchmark runs in the same invocation and checks the
//! current passes against, bit for bit. Not used by the library; do not edit.

use glam::{DVec3, Vec3};
use rayon::prelude::*;

use occ3d_core::GridSpec;
use occ3d_core::geometry::PinholeCamera;
use occ3d_core::raycast::EPS;
use occ3d_core::visibility::DEPTH_MAX;

/// The voxel traversal as it was (`occ3d_core::raycast::ReferenceRay` before the speed-ups).
struct ReferenceRay {
    flat: usize,
    stride: [isize; 3],
    t_max: [f64; 3],
    t_delta: [f64; 3],
    remaining: [usize; 3],
    done: bool,
}

impl ReferenceRay {
    /// The traversal of the segment `start -> end` (metric, in the grid's frame).
    /// Non-finite input gives an empty traversal.
    fn new(grid: &GridSpec, start: DVec3, end: DVec3) -> ReferenceRay {
        let dims = grid.dims;
        let s: [f64; 3] = std::array::from_fn(|k| (start[k] - grid.min[k]) / grid.voxel_size[k]);
        let e: [f64; 3] = std::array::from_fn(|k| (end[k] - grid.min[k]) / grid.voxel_size[k]);
        let d: [f64; 3] = std::array::from_fn(|k| e[k] - s[k]);
        let empty = ReferenceRay {
            flat: 0,
            stride: [0; 3],
            t_max: [f64::INFINITY; 3],
            t_delta: [f64::INFINITY; 3],
            remaining: [0; 3],
            done: true,
        };
        if s.iter().chain(&e).any(|v| !v.is_finite()) || grid.is_empty() {
            return empty;
        }
        // Clip to the box [0, dims] (Liang-Barsky); a ray parallel to an axis must lie in the
        // half-open slab [0, dims) of that axis.
        let inv_d: [f64; 3] = std::array::from_fn(|k| 1.0 / d[k]);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for k in 0..3 {
            let n = dims[k] as f64;
            if d[k] == 0.0 {
                if s[k] < 0.0 || s[k] >= n {
                    return empty;
                }
            } else {
                let ta = -s[k] * inv_d[k];
                let tb = (n - s[k]) * inv_d[k];
                t0 = t0.max(ta.min(tb));
                t1 = t1.min(ta.max(tb));
            }
        }
        if t0 > t1 {
            return empty;
        }
        let step: [isize; 3] = std::array::from_fn(|k| if d[k] >= 0.0 { 1 } else { -1 });
        let mut cur = [0usize; 3];
        let mut remaining = [0usize; 3];
        let mut t_max = [f64::INFINITY; 3];
        let mut t_delta = [f64::INFINITY; 3];
        // The in-grid part is nudged inwards by EPS voxel lengths along the ray, at both ends.
        // Nudging each axis by EPS instead would invert an axis that the ray crosses by less
        // than 2 EPS (a direction component of 1e-12, or the 6e-17 of cos 90 deg) and lose a
        // ray that crosses hundreds of voxels along another axis.
        let length = d.iter().map(|v| v * v).sum::<f64>().sqrt();
        if length > 0.0 {
            let nudge = EPS / length;
            if t1 - t0 < 2.0 * nudge {
                // Less than 2 EPS of the segment inside the grid: it only touches a face.
                return empty;
            }
            t0 += nudge;
            t1 -= nudge;
        }
        let ends: [(f64, f64); 3] = std::array::from_fn(|k| (s[k] + t0 * d[k], s[k] + t1 * d[k]));
        for k in 0..3 {
            let hi = dims[k] as f64 - 1.0;
            let (a, b) = ends[k];
            let first = a.floor().clamp(0.0, hi);
            let last = b.floor().clamp(0.0, hi);
            cur[k] = first as usize;
            let span = (last - first) * step[k] as f64;
            remaining[k] = if span > 0.0 { span as usize } else { 0 };
            if remaining[k] > 0 {
                t_delta[k] = inv_d[k].abs();
                let boundary = if step[k] > 0 { first + 1.0 } else { first };
                t_max[k] = (boundary - s[k]) * inv_d[k];
            }
        }
        let stride = [(dims[1] * dims[2]) as isize, dims[2] as isize, 1];
        ReferenceRay {
            flat: grid.flat(cur),
            stride: std::array::from_fn(|k| stride[k] * step[k]),
            t_max,
            t_delta,
            remaining,
            done: false,
        }
    }
}

impl ReferenceRay {
    /// Calls `visit` with the flat index of each voxel in order, stopping early when it returns
    /// `false`. The same voxels as the iterator, without the entry/exit parameters; this is the
    /// hot loop of the visibility passes.
    #[inline]
    fn for_each_flat(self, mut visit: impl FnMut(usize) -> bool) {
        if self.done {
            return;
        }
        // Scalars in registers and plain branches: a ray's step pattern is regular enough for
        // the branch predictor, which measured 4x faster here than a branch-free select.
        let [mut tx, mut ty, mut tz] = self.t_max;
        let [dx, dy, dz] = self.t_delta;
        let [sx, sy, sz] = self.stride;
        let [mut rx, mut ry, mut rz] = self.remaining;
        let mut flat = self.flat as isize;
        if !visit(flat as usize) {
            return;
        }
        for _ in 0..rx + ry + rz {
            if tx < ty && tx < tz {
                flat += sx;
                rx -= 1;
                tx = if rx == 0 { f64::INFINITY } else { tx + dx };
            } else if ty < tz {
                flat += sy;
                ry -= 1;
                ty = if ry == 0 { f64::INFINITY } else { ty + dy };
            } else {
                flat += sz;
                rz -= 1;
                tz = if rz == 0 { f64::INFINITY } else { tz + dz };
            }
            if !visit(flat as usize) {
                return;
            }
        }
    }
}

/// One contiguous block of items per thread, each with its own zeroed byte map, ORed together.
fn blocks_with_or_map<R: Send>(
    n_items: usize,
    n_voxels: usize,
    work: impl Fn(std::ops::Range<usize>, &mut [u8]) -> R + Sync,
) -> (Vec<u8>, Vec<R>) {
    let threads = rayon::current_num_threads().max(1);
    let per = n_items.div_ceil(threads).max(1);
    let ranges: Vec<_> = (0..threads)
        .map(|t| (t * per).min(n_items)..((t + 1) * per).min(n_items))
        .filter(|r| !r.is_empty())
        .collect();
    let (maps, results): (Vec<Vec<u8>>, Vec<R>) = ranges
        .into_par_iter()
        .map(|r| {
            let mut map = vec![0u8; n_voxels];
            let out = work(r, &mut map);
            (map, out)
        })
        .unzip();
    let mut maps = maps.into_iter();
    let mut map = maps.next().unwrap_or_else(|| vec![0; n_voxels]);
    let others: Vec<Vec<u8>> = maps.collect();
    const CHUNK: usize = 1 << 16;
    map.par_chunks_mut(CHUNK).enumerate().for_each(|(c, out)| {
        for m in &others {
            for (o, v) in out.iter_mut().zip(&m[c * CHUNK..]) {
                *o |= v;
            }
        }
    });
    (map, results)
}

/// LiDAR visibility as it was: `(state, label)` per voxel (free id `free_id`).
pub fn lidar(
    grid: &GridSpec,
    free_id: u8,
    points: &[Vec3],
    origins: &[Vec3],
    labels: &[u8],
) -> (Vec<u8>, Vec<u8>) {
    let (free, hit_blocks) = blocks_with_or_map(points.len(), grid.len(), |range, free| {
        let mut hits: Vec<u64> = Vec::with_capacity(range.len());
        for i in range {
            let p = points[i].as_dvec3();
            let Some(ijk) = grid.voxel_of(p) else {
                continue;
            };
            hits.push(((grid.flat(ijk) as u64) << 8) | labels[i] as u64);
            ReferenceRay::new(grid, p, origins[i].as_dvec3()).for_each_flat(|f| {
                free[f] = 1;
                true
            });
        }
        hits
    });
    let mut hits: Vec<u64> = hit_blocks.into_iter().flatten().collect();
    hits.par_sort_unstable();
    let mut state = free;
    let mut label = vec![free_id; grid.len()];
    for run in hits.chunk_by(|a, b| a >> 8 == b >> 8) {
        let flat = (run[0] >> 8) as usize;
        state[flat] = 2;
        let mut best = (0usize, 0u8);
        for same in run.chunk_by(|a, b| a == b) {
            if same.len() > best.0 {
                best = (same.len(), (same[0] & 0xff) as u8);
            }
        }
        label[flat] = best.1;
    }
    (state, label)
}

/// Camera visibility as it was: 1 where a pixel ray observed the voxel.
pub fn camera(grid: &GridSpec, occ: &[u8], cameras: &[PinholeCamera]) -> Vec<u8> {
    let rows: Vec<(usize, u32)> = cameras
        .iter()
        .enumerate()
        .flat_map(|(c, cam)| (0..cam.height).map(move |v| (c, v)))
        .collect();
    let (seen, _) = blocks_with_or_map(rows.len(), grid.len(), |range, seen| {
        for &(c, v) in &rows[range] {
            let cam = &cameras[c];
            let origin = cam.center();
            let m = cam.pixel_to_ray_matrix();
            let row = m.y_axis * (v as f64 + 0.5) + m.z_axis;
            for u in 0..cam.width {
                let dir: DVec3 = row + m.x_axis * (u as f64 + 0.5);
                ReferenceRay::new(grid, origin, origin + dir * DEPTH_MAX).for_each_flat(|f| {
                    seen[f] = 1;
                    occ[f] == 0
                });
            }
        }
    });
    seen
}
