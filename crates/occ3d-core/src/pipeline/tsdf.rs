//! Stage 4a, TSDF integration in the spirit of VDBFusion: every ray (sensor origin -> point)
//! updates the voxels within `mesh.truncation` of its end with the projective signed distance
//! `depth(point) - depth(voxel)` along the ray, clamped to the truncation, averaged with constant
//! weights. With `mesh.space_carving` the whole free part of the ray is integrated too.
//! Voxels live in a sparse map of 8^3 bricks: memory follows the surface, not the volume.
//!
//! Determinism: updates are gathered per fixed-size chunk of rays, stably sorted by voxel (a
//! least-significant-digit radix sort) and summed in ray order, so the floating-point sums do
//! not depend on the thread count.

use rustc_hash::FxHashMap;

use glam::{DVec3, Vec3};
use rayon::prelude::*;

use crate::grid::GridSpec;
use crate::raycast::VoxelRay;

/// Brick edge in voxels.
pub const BRICK: usize = 8;
const BRICK_VOXELS: usize = BRICK * BRICK * BRICK;
/// Rays per work chunk (fixed, so chunking does not follow the thread count).
const CHUNK: usize = 4096;

/// One 8^3 brick: mean signed distance and integration count per voxel (count 0 = never seen).
#[derive(Clone, Debug, PartialEq)]
pub struct Brick {
    /// Signed distance, metres.
    pub sdf: [f32; BRICK_VOXELS],
    /// How many rays updated the voxel.
    pub weight: [u32; BRICK_VOXELS],
}

/// A sparse truncated signed distance field.
#[derive(Clone, Debug, PartialEq)]
pub struct Tsdf {
    /// Voxel lattice (its range bounds the field).
    pub grid: GridSpec,
    /// Truncation distance, metres.
    pub truncation: f32,
    bricks: FxHashMap<[u32; 3], Box<Brick>>,
}

/// A ray to integrate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TsdfRay {
    /// Sensor origin.
    pub origin: Vec3,
    /// Measured point.
    pub point: Vec3,
    /// Integrate the free part of the ray too.
    pub carve: bool,
}

impl Tsdf {
    /// Integrates `rays` into an empty field on `grid`.
    pub fn integrate(grid: GridSpec, truncation: f64, rays: &[TsdfRay]) -> Tsdf {
        let trunc = truncation;
        let updates: Vec<(u32, f32)> = rays
            .par_chunks(CHUNK)
            .flat_map_iter(|chunk| {
                let mut out = Vec::with_capacity(chunk.len() * 8);
                for r in chunk {
                    ray_updates(&grid, trunc, r, &mut out);
                }
                out
            })
            .collect();
        let updates = sorted_by_voxel(updates);
        let mut tsdf = Tsdf {
            grid,
            truncation: trunc as f32,
            bricks: FxHashMap::default(),
        };
        for run in updates.chunk_by(|a, b| a.0 == b.0) {
            let sum: f32 = run.iter().map(|u| u.1).sum();
            let ijk = grid.unflat(run[0].0 as usize);
            let (brick, at) = tsdf.slot(ijk);
            brick.sdf[at] = sum / run.len() as f32;
            brick.weight[at] = run.len() as u32;
        }
        tsdf
    }

    fn slot(&mut self, ijk: [usize; 3]) -> (&mut Brick, usize) {
        let key = ijk.map(|v| (v / BRICK) as u32);
        let brick = self.bricks.entry(key).or_insert_with(|| {
            Box::new(Brick {
                sdf: [0.0; BRICK_VOXELS],
                weight: [0; BRICK_VOXELS],
            })
        });
        (brick, local_index(ijk))
    }

    /// Signed distance and weight of voxel `ijk` (weight 0: never integrated).
    pub fn get(&self, ijk: [usize; 3]) -> (f32, u32) {
        let key = ijk.map(|v| (v / BRICK) as u32);
        match self.bricks.get(&key) {
            Some(b) => {
                let at = local_index(ijk);
                (b.sdf[at], b.weight[at])
            }
            None => (0.0, 0),
        }
    }

    /// Number of allocated bricks.
    pub fn num_bricks(&self) -> usize {
        self.bricks.len()
    }

    /// Every integrated voxel, in brick-key then voxel order (deterministic).
    pub fn voxels(&self) -> Vec<[usize; 3]> {
        let mut keys: Vec<&[u32; 3]> = self.bricks.keys().collect();
        keys.sort();
        let mut out = Vec::new();
        for key in keys {
            let b = &self.bricks[key];
            for at in 0..BRICK_VOXELS {
                if b.weight[at] > 0 {
                    let (i, j, k) = (at / (BRICK * BRICK), at / BRICK % BRICK, at % BRICK);
                    let ijk = [
                        key[0] as usize * BRICK + i,
                        key[1] as usize * BRICK + j,
                        key[2] as usize * BRICK + k,
                    ];
                    out.push(ijk);
                }
            }
        }
        out
    }
}

fn local_index(ijk: [usize; 3]) -> usize {
    (ijk[0] % BRICK) * BRICK * BRICK + (ijk[1] % BRICK) * BRICK + ijk[2] % BRICK
}

fn ray_updates(grid: &GridSpec, trunc: f64, r: &TsdfRay, out: &mut Vec<(u32, f32)>) {
    let (o, p) = (r.origin.as_dvec3(), r.point.as_dvec3());
    let depth = (p - o).length();
    if depth < 1e-3 || !depth.is_finite() {
        return;
    }
    let dir = (p - o) / depth;
    let start = if r.carve {
        o
    } else {
        p - dir * trunc.min(depth)
    };
    VoxelRay::new(grid, start, p + dir * trunc).for_each_flat(|f| {
        let c: DVec3 = grid.voxel_center(grid.unflat(f));
        let sdf = depth - (c - o).dot(dir);
        if sdf >= -trunc {
            out.push((f as u32, sdf.min(trunc) as f32));
        }
        true
    });
}

/// Bits per radix digit.
const DIGIT: u32 = 11;

/// `updates` stably sorted by voxel: one counting pass per `DIGIT` bits of the largest key.
fn sorted_by_voxel(mut updates: Vec<(u32, f32)>) -> Vec<(u32, f32)> {
    let top = updates.iter().map(|u| u.0).max().unwrap_or(0);
    let bits = u32::BITS - top.leading_zeros();
    let mut spare = vec![(0u32, 0f32); updates.len()];
    for shift in (0..bits).step_by(DIGIT as usize) {
        let digit = |u: &(u32, f32)| (u.0 >> shift & ((1 << DIGIT) - 1)) as usize;
        let mut start = vec![0usize; 1 << DIGIT];
        for u in &updates {
            start[digit(u)] += 1;
        }
        let mut at = 0;
        for s in &mut start {
            (*s, at) = (at, at + *s);
        }
        for u in &updates {
            let d = digit(u);
            spare[start[d]] = *u;
            start[d] += 1;
        }
        std::mem::swap(&mut updates, &mut spare);
    }
    updates
}

/// Rays from the origin to an `n` x `n` lattice of points, `spacing` apart, on the wall
/// x = `x` (centred on the x axis): a test scan.
#[cfg(test)]
pub(crate) fn wall_rays(x: f32, n: usize, spacing: f32) -> Vec<TsdfRay> {
    let half = n as f32 * spacing / 2.0;
    (0..n)
        .flat_map(|a| (0..n).map(move |b| (a, b)))
        .map(|(a, b)| TsdfRay {
            origin: Vec3::ZERO,
            point: Vec3::new(x, a as f32 * spacing - half, b as f32 * spacing - half),
            carve: false,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_radix_sort_is_the_stable_sort() {
        let mut r = crate::rng::Rng::new(5);
        for (n, range) in [
            (0, 1),
            (1, 1),
            (5000, 40),
            (20000, 1 << 30),
            (3000, u32::MAX),
        ] {
            let updates: Vec<(u32, f32)> = (0..n)
                .map(|i| ((r.f64() * range as f64) as u32, i as f32))
                .collect();
            let mut want = updates.clone();
            want.sort_by_key(|u| u.0);
            assert_eq!(sorted_by_voxel(updates), want, "{n} keys below {range}");
        }
    }

    #[test]
    fn a_wall_scanned_head_on_has_its_zero_crossing_at_the_wall() {
        let grid = GridSpec::from_range([-1.0, -2.0, -2.0, 6.0, 2.0, 2.0], [0.1; 3]).unwrap();
        let rays = wall_rays(4.0, 40, 0.05);
        let tsdf = Tsdf::integrate(grid, 0.3, &rays);
        // Along the x axis: voxel centres 3.85 (in front, +0.15) and 4.15 (behind, -0.15); the
        // projective distance of near-axis rays is close to the x difference.
        let front = tsdf.get(grid.voxel_of(DVec3::new(3.85, 0.02, 0.02)).unwrap());
        let back = tsdf.get(grid.voxel_of(DVec3::new(4.15, 0.02, 0.02)).unwrap());
        assert!(front.1 > 0 && back.1 > 0);
        assert!((front.0 - 0.15).abs() < 0.01, "{front:?}");
        assert!((back.0 + 0.15).abs() < 0.01, "{back:?}");
        // Far in front of the truncation band nothing is integrated without space carving.
        assert_eq!(
            tsdf.get(grid.voxel_of(DVec3::new(2.0, 0.0, 0.0)).unwrap())
                .1,
            0
        );
        let carved = Tsdf::integrate(
            grid,
            0.3,
            &[TsdfRay {
                carve: true,
                ..rays[820]
            }],
        );
        let free = carved.get(grid.voxel_of(DVec3::new(2.05, 0.0, 0.0)).unwrap());
        assert_eq!(free, (0.3, 1), "carved voxels hold +truncation");
    }
}
