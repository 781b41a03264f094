//! Stage 4b, surface extraction by surface nets: one vertex per TSDF cell (8 integrated voxel
//! centres) whose corners change sign, at the mean of the edge zero crossings; one quad per
//! voxel edge with a sign change, joining the four cells around it. The quads are then sampled
//! on a regular bilinear lattice no coarser than `mesh.sample_spacing`.

use rustc_hash::FxHashMap;

use glam::{DVec3, Vec3};
use rayon::prelude::*;

use super::tsdf::Tsdf;

/// A quad mesh.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct QuadMesh {
    /// Vertex positions.
    pub vertices: Vec<Vec3>,
    /// Vertex indices, in cyclic order.
    pub quads: Vec<[u32; 4]>,
}

const CORNERS: [[usize; 3]; 8] = [
    [0, 0, 0],
    [1, 0, 0],
    [0, 1, 0],
    [1, 1, 0],
    [0, 0, 1],
    [1, 0, 1],
    [0, 1, 1],
    [1, 1, 1],
];

/// Extracts the zero level set of `tsdf` where every cell corner has weight >= `min_weight`.
pub fn surface_nets(tsdf: &Tsdf, min_weight: u32) -> QuadMesh {
    let grid = tsdf.grid;
    let sample = |ijk: [usize; 3]| -> Option<f32> {
        if ijk.iter().zip(grid.dims).any(|(&v, d)| v >= d) {
            return None;
        }
        let (s, w) = tsdf.get(ijk);
        (w >= min_weight.max(1)).then_some(s)
    };
    let voxels = tsdf.voxels();
    let cells: Vec<([usize; 3], Vec3)> = voxels
        .par_iter()
        .filter_map(|&c| {
            let mut s = [0f32; 8];
            for (n, off) in CORNERS.iter().enumerate() {
                s[n] = sample([c[0] + off[0], c[1] + off[1], c[2] + off[2]])?;
            }
            let negative = s.iter().filter(|v| **v < 0.0).count();
            if negative == 0 || negative == 8 {
                return None;
            }
            let mut sum = DVec3::ZERO;
            let mut n = 0;
            for a in 0..8 {
                for b in a + 1..8 {
                    let d: usize = (0..3).map(|k| CORNERS[a][k] ^ CORNERS[b][k]).sum();
                    if d != 1 || (s[a] < 0.0) == (s[b] < 0.0) {
                        continue;
                    }
                    let t = (s[a] / (s[a] - s[b])) as f64;
                    let pa = DVec3::from(CORNERS[a].map(|v| v as f64));
                    let pb = DVec3::from(CORNERS[b].map(|v| v as f64));
                    sum += pa + (pb - pa) * t;
                    n += 1;
                }
            }
            let local = sum / n as f64;
            let origin = grid.voxel_center(c);
            let p = origin + local * DVec3::from(grid.voxel_size);
            Some((c, p.as_vec3()))
        })
        .collect();
    let index: FxHashMap<[usize; 3], u32> = cells
        .iter()
        .enumerate()
        .map(|(i, (c, _))| (*c, i as u32))
        .collect();
    let mut quads = Vec::new();
    for &v in &voxels {
        let Some(s0) = sample(v) else { continue };
        for axis in 0..3 {
            let mut n = v;
            n[axis] += 1;
            let Some(s1) = sample(n) else { continue };
            if (s0 < 0.0) == (s1 < 0.0) {
                continue;
            }
            let (b, c) = ((axis + 1) % 3, (axis + 2) % 3);
            if v[b] == 0 || v[c] == 0 {
                continue;
            }
            let cell = |db: usize, dc: usize| {
                let mut m = v;
                m[b] -= db;
                m[c] -= dc;
                index.get(&m).copied()
            };
            if let (Some(a), Some(bq), Some(cq), Some(d)) =
                (cell(0, 0), cell(1, 0), cell(1, 1), cell(0, 1))
            {
                quads.push([a, bq, cq, d]);
            }
        }
    }
    QuadMesh {
        vertices: cells.into_iter().map(|(_, p)| p).collect(),
        quads,
    }
}

/// Points on every quad on a bilinear lattice with spacing at most `spacing`.
pub fn sample_quads(mesh: &QuadMesh, spacing: f64) -> Vec<Vec3> {
    mesh.quads
        .par_iter()
        .flat_map_iter(|q| {
            let [a, b, c, d] = q.map(|i| mesh.vertices[i as usize]);
            let longest = [a.distance(b), b.distance(c), c.distance(d), d.distance(a)]
                .into_iter()
                .fold(0f32, f32::max);
            let n = ((longest as f64 / spacing).ceil() as usize).max(1);
            (0..=n).flat_map(move |i| {
                (0..=n).map(move |j| {
                    let (s, t) = (i as f32 / n as f32, j as f32 / n as f32);
                    a.lerp(b, s).lerp(d.lerp(c, s), t)
                })
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::super::tsdf::wall_rays;
    use super::*;
    use crate::grid::GridSpec;

    #[test]
    fn a_scanned_wall_becomes_a_flat_sheet_of_quads_at_the_wall() {
        let grid = GridSpec::from_range([-1.0, -2.0, -2.0, 6.0, 2.0, 2.0], [0.1; 3]).unwrap();
        let rays = wall_rays(4.03, 60, 0.03);
        let tsdf = Tsdf::integrate(grid, 0.3, &rays);
        let mesh = surface_nets(&tsdf, 1);
        assert!(mesh.quads.len() > 100, "{} quads", mesh.quads.len());
        for v in &mesh.vertices {
            assert!(
                (v.x - 4.03).abs() < 0.03,
                "vertex {v} off the wall at x = 4.03"
            );
        }
        let samples = sample_quads(&mesh, 0.05);
        assert!(samples.len() > mesh.quads.len() * 4);
        // The sheet covers the scanned patch without holes: every 0.1 m cell of the inner
        // patch holds a sample.
        for a in -7..7 {
            for b in -7..7 {
                let (y, z) = (a as f32 * 0.1 + 0.05, b as f32 * 0.1 + 0.05);
                assert!(
                    samples
                        .iter()
                        .any(|s| (s.y - y).abs() <= 0.05 && (s.z - z).abs() <= 0.05),
                    "hole at y {y} z {z}"
                );
            }
        }
    }
}
