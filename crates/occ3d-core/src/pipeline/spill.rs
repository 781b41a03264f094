//! Stage 5a, surface spill: a surface's returns scatter by their range noise (and the residual
//! pose error of aggregated sweeps) to both sides of it. Where the surface lies near a face
//! between two voxels, a few of its points cross that face, and the voxel they fall in would be
//! occupied though nothing of the surface is in it. A voxel is a spill of its face neighbour
//! when all its measured points lie within `voxelize.spill_tolerance` of their common face, the
//! neighbour has the same class and holds more of the surface's points, and the two voxels'
//! points form a layer along the face (their extent along it, both ways, at least 1.5 times
//! their extent across it): the surface is then parallel to the face and more likely on the
//! neighbour's side of it. A surface crossing the face, or a LiDAR ring on the ground running
//! along it, is no layer: its part in the voxel is real. Spills are left free (the rays that
//! reach the neighbour's points cross them). Judged on the points' original counts, so the
//! outcome does not depend on the order voxels are visited in.

use glam::{DVec3, Vec3};
use rustc_hash::FxHashMap;

use crate::grid::GridSpec;

/// How many times longer than thick, along the face both ways, the two voxels' points must be.
const THINNER: f64 = 1.5;

/// What a voxel's measured points span: their count, and the lowest and highest offsets from the
/// voxel's low corner along each axis (metres).
#[derive(Clone, Copy)]
struct Span {
    count: u32,
    lo: DVec3,
    hi: DVec3,
}

/// The flat indices of the voxels of `grid` that are spills of a face neighbour of the same
/// `label` (the voxels' majority classes), for `points` and `tolerance` in metres; sorted.
pub fn spilled_voxels(
    grid: &GridSpec,
    points: &[Vec3],
    label: &[u8],
    tolerance: f64,
) -> Vec<usize> {
    let mut spans: FxHashMap<usize, Span> = FxHashMap::default();
    for p in points {
        let p = p.as_dvec3();
        let Some(ijk) = grid.voxel_of(p) else {
            continue;
        };
        let corner = grid.voxel_center(ijk) - DVec3::from(grid.voxel_size) * 0.5;
        let offset = p - corner;
        spans
            .entry(grid.flat(ijk))
            .and_modify(|s| {
                s.count += 1;
                s.lo = s.lo.min(offset);
                s.hi = s.hi.max(offset);
            })
            .or_insert(Span {
                count: 1,
                lo: offset,
                hi: offset,
            });
    }
    let mut out: Vec<usize> = spans
        .iter()
        .filter(|&(&v, w)| is_spill(grid, &spans, label, tolerance, v, w))
        .map(|(&v, _)| v)
        .collect();
    out.sort_unstable();
    out
}

/// Whether voxel `v`, whose points span `w`, is a spill of one of its six face neighbours.
fn is_spill(
    grid: &GridSpec,
    spans: &FxHashMap<usize, Span>,
    label: &[u8],
    tolerance: f64,
    v: usize,
    w: &Span,
) -> bool {
    let ijk = grid.unflat(v);
    (0..3).any(|k| {
        [false, true].into_iter().any(|up| {
            let near_face = match up {
                true => w.lo[k] >= grid.voxel_size[k] - tolerance,
                false => w.hi[k] <= tolerance,
            };
            if !near_face {
                return false;
            }
            let mut n = ijk.map(|c| c as i64);
            n[k] += if up { 1 } else { -1 };
            if !grid.contains(n) {
                return false;
            }
            let n = grid.flat(n.map(|c| c as usize));
            // The two voxels' points form a layer along the face: thinner across it than along
            // it both ways. A surface parallel to the face, not one crossing it (whose part in
            // this voxel is real), nor a ring line on the ground running along it.
            let layer = |s: &Span| {
                let size = grid.voxel_size[k];
                let across = match up {
                    true => size - w.lo[k] + s.hi[k],
                    false => w.hi[k] + size - s.lo[k],
                };
                (0..3).filter(|&j| j != k).all(|j| {
                    let along = w.hi[j].max(s.hi[j]) - w.lo[j].min(s.lo[j]);
                    along >= THINNER * across
                })
            };
            label[n] == label[v] && spans.get(&n).is_some_and(|s| s.count > w.count && layer(s))
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> GridSpec {
        GridSpec::from_range([0.0, 0.0, 0.0, 2.0, 2.0, 2.0], [0.4; 3]).unwrap()
    }

    /// A wall at x = 0.83 (just inside voxel 2, whose low face is at 0.8), its returns at
    /// `x_of(i)`, on a 5 x 5 patch of y and z inside voxel row (., 2, 2).
    fn wall(x_of: impl Fn(usize) -> f32) -> Vec<Vec3> {
        (0..25)
            .map(|i| {
                let (y, z) = (0.82 + 0.03 * (i % 5) as f32, 0.82 + 0.03 * (i / 5) as f32);
                Vec3::new(x_of(i), y, z)
            })
            .collect()
    }

    #[test]
    fn the_few_points_across_a_face_are_a_spill_of_the_voxel_with_the_surface() {
        let g = grid();
        // 20 returns on the surface's side, 5 scattered 1-3 cm across the face at 0.8.
        let points = wall(|i| {
            if i % 5 == 0 {
                0.77 + 0.01 * (i % 3) as f32
            } else {
                0.83
            }
        });
        let label = vec![7u8; g.len()];
        let spilled = spilled_voxels(&g, &points, &label, 0.05);
        assert_eq!(spilled, vec![g.flat([1, 2, 2])]);
        // With a tolerance below the scatter the spill is not recognised.
        assert!(spilled_voxels(&g, &points, &label, 0.02).is_empty());
        // A neighbour of another class is a surface of its own.
        let mut other = label.clone();
        other[g.flat([2, 2, 2])] = 3;
        assert!(spilled_voxels(&g, &points, &other, 0.05).is_empty());
    }

    #[test]
    fn an_even_split_or_points_away_from_the_face_are_no_spill() {
        let g = grid();
        let label = vec![7u8; g.len()];
        // As many points on each side: neither holds more of the surface.
        let even = wall(|i| if i < 12 { 0.79 } else { 0.81 });
        let even: Vec<Vec3> = even.into_iter().take(24).collect();
        assert!(spilled_voxels(&g, &even, &label, 0.05).is_empty());
        // One of the few points lies mid-voxel: something is there.
        let mid = wall(|i| match i {
            0 => 0.6,
            5 | 10 => 0.78,
            _ => 0.83,
        });
        assert!(spilled_voxels(&g, &mid, &label, 0.05).is_empty());
        // The same along another axis and across a voxel's low face.
        let swap = |p: Vec3| Vec3::new(p.z, 2.0 - p.x, p.y);
        let points: Vec<Vec3> = wall(|i| if i % 5 == 0 { 0.78 } else { 0.83 })
            .into_iter()
            .map(swap)
            .collect();
        // y' = 2 - x: the face at 0.8 becomes y' = 1.2, the spill lies just above it in row 3.
        assert_eq!(
            spilled_voxels(&g, &points, &label, 0.05),
            vec![g.flat([2, 3, 2])]
        );
    }

    #[test]
    fn a_ring_line_along_the_face_is_no_spill() {
        let g = grid();
        let label = vec![7u8; g.len()];
        // A LiDAR ring on flat ground (z = 1.0), running along y next to the face x = 0.8: its
        // points spread along the ray (x) by the range noise, hardly in z.
        let ring: Vec<Vec3> = (0..25)
            .map(|i| {
                let x = if i % 5 == 0 {
                    0.78
                } else {
                    0.82 + 0.01 * (i % 3) as f32
                };
                Vec3::new(x, 0.82 + 0.012 * i as f32, 1.0 + 0.001 * (i % 2) as f32)
            })
            .collect();
        assert!(spilled_voxels(&g, &ring, &label, 0.05).is_empty());
        // The same points spread over the wall's height are a layer, and the spill is found.
        let wall: Vec<Vec3> = ring
            .iter()
            .enumerate()
            .map(|(i, p)| Vec3::new(p.x, p.y, 0.82 + 0.05 * (i % 4) as f32))
            .collect();
        assert_eq!(
            spilled_voxels(&g, &wall, &label, 0.05),
            vec![g.flat([1, 2, 2])]
        );
    }
}
