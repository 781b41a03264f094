//! Exact occupancy of a keyframe from the true geometry: every voxel is sampled at 12 x 12 x 12
//! points; a voxel is occupied when any sample lies inside a solid, and takes the Occ3D class
//! held by most of its inside samples (ties: lowest id). Only slivers thinner than half a sample
//! spacing (1.7 cm on the 0.4 m grid, under the LiDAR's range noise) are missed, so a voxel the
//! surface of a solid passes through is occupied, as a LiDAR return there makes it in the
//! release. Every solid is convex, so a voxel whose 8 corners are inside is wholly inside and
//! skips the sampling. The ego body is left out, as the release
//! leaves the ego's own voxels free.

use super::bvh::Part;
use super::solid::Shape;
use occ3d_core::grid::{Dense3, GridSpec};
use occ3d_core::taxonomy::{OCC3D_NUSCENES, Taxonomy, lidarseg_index_to_occ3d};

/// Samples per voxel edge.
pub const SAMPLES: usize = 12;

/// Samples per voxel.
const VOXEL_SAMPLES: u16 = (SAMPLES * SAMPLES * SAMPLES) as u16;

/// The Occ3D-nuScenes class of a part (its lidarseg class mapped as the devkit maps it).
pub fn nuscenes_class(part: &Part) -> u8 {
    lidarseg_index_to_occ3d(part.class).unwrap_or(0)
}

/// Occ3D-nuScenes semantics of `parts` on `grid` (see [`voxelize`]).
pub fn voxelize_nuscenes(grid: &GridSpec, parts: &[Part], skip_object: u32) -> Dense3<u8> {
    voxelize(grid, parts, skip_object, &OCC3D_NUSCENES, &nuscenes_class)
}

/// Semantics of `taxonomy` for `parts` (given in the grid's frame) on `grid`, each part of the
/// class `class_of` gives it; parts of object `skip_object` (the ego) are ignored.
pub fn voxelize(
    grid: &GridSpec,
    parts: &[Part],
    skip_object: u32,
    taxonomy: &Taxonomy,
    class_of: &dyn Fn(&Part) -> u8,
) -> Dense3<u8> {
    let scored = taxonomy.num_scored();
    let mut counts = vec![0u16; grid.len() * scored];
    for part in parts.iter().filter(|p| p.object != skip_object) {
        let id = class_of(part) as usize;
        let (lo, hi) = part.shape.aabb();
        let range: Option<[(usize, usize); 3]> = (0..3)
            .map(|k| {
                let a = ((lo[k] - grid.min[k]) / grid.voxel_size[k])
                    .floor()
                    .max(0.0);
                let b = ((hi[k] - grid.min[k]) / grid.voxel_size[k])
                    .floor()
                    .min(grid.dims[k] as f64 - 1.0);
                (a <= b).then_some((a as usize, b as usize))
            })
            .collect::<Option<Vec<_>>>()
            .map(|v| [v[0], v[1], v[2]]);
        let Some([(i0, i1), (j0, j1), (k0, k1)]) = range else {
            continue;
        };
        for i in i0..=i1 {
            for j in j0..=j1 {
                for k in k0..=k1 {
                    let inside = inside_samples(grid, [i, j, k], part);
                    if inside > 0 {
                        let c = &mut counts[grid.flat([i, j, k]) * scored + id];
                        *c = c.saturating_add(inside);
                    }
                }
            }
        }
    }
    let free = taxonomy.free_id();
    let data = counts
        .chunks_exact(scored)
        .map(|c| {
            let (best, n) =
                c.iter().enumerate().fold(
                    (free as usize, 0u16),
                    |b, (i, &n)| if n > b.1 { (i, n) } else { b },
                );
            if n == 0 { free } else { best as u8 }
        })
        .collect();
    Dense3::from_vec(grid.dims, data).expect("grid-sized")
}

fn inside_samples(grid: &GridSpec, ijk: [usize; 3], part: &Part) -> u16 {
    let corner = |c: usize| {
        let f = |k: usize| grid.min[k] + (ijk[k] + (c >> k & 1)) as f64 * grid.voxel_size[k];
        glam::DVec3::new(f(0), f(1), f(2))
    };
    if (0..8).all(|c| part.shape.contains(corner(c))) {
        return VOXEL_SAMPLES;
    }
    sampled_inside(grid, ijk, &part.shape)
}

/// How many of voxel `ijk`'s samples lie inside `shape`, every sample tested.
fn sampled_inside(grid: &GridSpec, ijk: [usize; 3], shape: &Shape) -> u16 {
    let mut n = 0u16;
    for a in 0..SAMPLES {
        for b in 0..SAMPLES {
            for c in 0..SAMPLES {
                let f = |k: usize, s: usize| {
                    grid.min[k]
                        + (ijk[k] as f64 + (s as f64 + 0.5) / SAMPLES as f64) * grid.voxel_size[k]
                };
                let p = glam::DVec3::new(f(0, a), f(1, b), f(2, c));
                n += shape.contains(p) as u16;
            }
        }
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;

    use glam::{DQuat, DVec3};

    #[test]
    fn a_box_fills_exactly_its_voxels() {
        let grid = GridSpec {
            min: [0.0; 3],
            voxel_size: [1.0; 3],
            dims: [6, 6, 6],
        };
        // A car box from (1, 1, 0) to (3, 2, 1): voxels i in 1..3, j = 1, k = 0.
        let car = Part {
            shape: Shape::Box {
                center: DVec3::new(2.0, 1.5, 0.5),
                half: DVec3::new(1.0, 0.5, 0.5),
                rotation: DQuat::IDENTITY,
            },
            class: 17,
            object: 0,
            dark: false,
        };
        let ego = Part { object: 9, ..car };
        let s = voxelize_nuscenes(&grid, &[car, ego], 9);
        let occupied: Vec<[usize; 3]> = (0..grid.len())
            .filter(|&f| s.as_slice()[f] != 17)
            .map(|f| grid.unflat(f))
            .collect();
        assert_eq!(occupied, vec![[1, 1, 0], [2, 1, 0]]);
        assert_eq!(s.get([1, 1, 0]), 4, "vehicle.car is Occ3D car");
    }

    #[test]
    fn a_sliver_two_centimetres_thick_occupies_its_voxel() {
        let grid = GridSpec {
            min: [0.0; 3],
            voxel_size: [0.4; 3],
            dims: [3, 3, 3],
        };
        // A wall whose face lies 2 cm inside voxel i = 1 (x from 0.78 to 0.82).
        let wall = Part {
            shape: Shape::Box {
                center: DVec3::new(0.8, 0.6, 0.6),
                half: DVec3::new(0.02, 0.6, 0.6),
                rotation: DQuat::IDENTITY,
            },
            class: 24,
            object: 0,
            dark: false,
        };
        let s = voxelize_nuscenes(&grid, &[wall], 9);
        let occupied_x: Vec<usize> = (0..3).filter(|&i| s.get([i, 1, 1]) != 17).collect();
        assert_eq!(occupied_x, vec![1, 2]);
    }

    #[test]
    fn the_corner_shortcut_counts_what_sampling_counts() {
        let grid = GridSpec {
            min: [-2.0; 3],
            voxel_size: [0.4; 3],
            dims: [10, 10, 10],
        };
        let shapes = [
            Shape::Box {
                center: DVec3::new(0.1, -0.2, 0.3),
                half: DVec3::new(1.1, 0.7, 0.9),
                rotation: DQuat::from_rotation_z(0.6) * DQuat::from_rotation_x(0.2),
            },
            Shape::Frustum {
                base: DVec3::new(0.05, 0.1, -1.5),
                r0: 1.2,
                r1: 0.4,
                height: 2.9,
            },
            Shape::Ellipsoid {
                center: DVec3::new(0.2, 0.0, 0.1),
                radii: DVec3::new(1.5, 1.0, 0.8),
            },
        ];
        for shape in shapes {
            let part = Part {
                shape,
                class: 24,
                object: 0,
                dark: false,
            };
            for f in 0..grid.len() {
                let ijk = grid.unflat(f);
                assert_eq!(
                    inside_samples(&grid, ijk, &part),
                    sampled_inside(&grid, ijk, &shape),
                    "{shape:?} at {ijk:?}"
                );
            }
        }
    }
}
