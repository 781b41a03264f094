//! Held-out LiDAR agreement, a quality measure that needs no truth: LiDAR returns that were not
//! used to build a label are cast through it. Each ray runs from its sensor origin through its
//! return to the grid's edge; the first occupied voxel it meets gives the label's depth, which is
//! compared in the RayIoU style with the depth at which the ray enters the voxel holding the
//! return (the share of rays within 1, 2 and 4 m). Measuring from that voxel's entry rather than
//! from the return itself keeps a perfect label at 100%: a ray grazing the road enters the road
//! voxel holding its return metres before the return. The share of returns whose own voxel is free
//! counts what the label erased. Rays whose return lies outside the grid say nothing about it
//! and are skipped.

use glam::{DVec3, Vec3};

use crate::label::OccLabel;
use crate::raycast::VoxelRay;

/// Depth tolerances of the agreement, metres (RayIoU's).
pub const DEPTH_TOLERANCES_M: [f64; 3] = [1.0, 2.0, 4.0];

/// Counts of one comparison (they add up over keyframes).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct LidarAgreement {
    /// Rays whose return lies inside the grid.
    pub rays: u64,
    /// Of those, rays whose first occupied voxel lies within each of [`DEPTH_TOLERANCES_M`] of
    /// the return.
    pub within: [u64; 3],
    /// Rays that met no occupied voxel before leaving the grid.
    pub no_hit: u64,
    /// Returns whose own voxel is free.
    pub returns_in_free: u64,
}

impl LidarAgreement {
    /// Adds another comparison.
    pub fn merge(&mut self, o: &LidarAgreement) {
        self.rays += o.rays;
        for k in 0..3 {
            self.within[k] += o.within[k];
        }
        self.no_hit += o.no_hit;
        self.returns_in_free += o.returns_in_free;
    }

    /// Share of rays within tolerance `k` of [`DEPTH_TOLERANCES_M`], x 100 (`None` without rays).
    pub fn depth_agreement(&self, k: usize) -> Option<f64> {
        self.share(self.within[k])
    }

    /// Share of returns in free voxels, x 100.
    pub fn free_rate(&self) -> Option<f64> {
        self.share(self.returns_in_free)
    }

    fn share(&self, count: u64) -> Option<f64> {
        (self.rays > 0).then(|| 100.0 * count as f64 / self.rays as f64)
    }
}

/// Casts every `(origin, return)` ray (the label's ego frame) through `label`.
pub fn lidar_agreement(label: &OccLabel, free: u8, rays: &[(Vec3, Vec3)]) -> LidarAgreement {
    let grid = &label.grid;
    let semantics = label.semantics.as_slice();
    let (lo, hi) = (DVec3::from(grid.min), DVec3::from(grid.max()));
    let mut out = LidarAgreement::default();
    for &(origin, point) in rays {
        let (o, p) = (origin.as_dvec3(), point.as_dvec3());
        let Some(own) = grid.voxel_of(p) else {
            continue;
        };
        let depth = (p - o).length();
        if !depth.is_finite() || depth == 0.0 {
            continue;
        }
        out.rays += 1;
        out.returns_in_free += u64::from(semantics[grid.flat(own)] == free);
        // Far enough to leave the grid from wherever the origin is.
        let reach = (o - lo).length() + (o - hi).length();
        let end = o + (p - o) / depth * reach;
        let own_flat = grid.flat(own);
        // Where the ray enters the return's own voxel, and where it meets the first occupied one.
        let (mut reference, mut hit) = (None, None);
        for v in VoxelRay::new(grid, o, end) {
            if v.flat == own_flat {
                reference = Some(v.t_enter * reach);
            }
            if hit.is_none() && semantics[v.flat] != free {
                hit = Some(v.t_enter * reach);
            }
            if reference.is_some() && hit.is_some() {
                break;
            }
        }
        let reference = reference.unwrap_or(depth);
        match hit {
            None => out.no_hit += 1,
            Some(hit_depth) => {
                for (k, tol) in DEPTH_TOLERANCES_M.iter().enumerate() {
                    out.within[k] += u64::from((hit_depth - reference).abs() <= *tol);
                }
            }
        }
    }
    out
}

/// Ray origin and return of every point of `points` (already in the label's frame), all measured
/// from `origin`.
pub fn rays_from(origin: DVec3, points: &[Vec3]) -> Vec<(Vec3, Vec3)> {
    let o = origin.as_vec3();
    points.iter().map(|&p| (o, p)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::GridSpec;

    const FREE: u8 = 17;

    fn row(semantics: Vec<u8>) -> OccLabel {
        // Twenty 0.75 m voxels along x from 0 to 15 m.
        let grid = GridSpec::from_range([0.0, 0.0, 0.0, 15.0, 0.75, 0.75], [0.75; 3]).unwrap();
        OccLabel::observed(grid, semantics)
    }

    #[test]
    fn depth_is_where_the_ray_enters_the_first_occupied_voxel() {
        let mut s = vec![FREE; 20];
        s[10] = 15; // a wall from x = 7.5 to 8.25
        let label = row(s);
        let origin = Vec3::splat(0.375);
        let at = |x: f32| (origin, Vec3::new(x, 0.375, 0.375));
        // The ray enters the wall at 7.125 m. Returns at 7.8 (in the wall's voxel: 0 m off), 9.3
        // (its voxel, free, is entered at 8.625 m: 1.5 m off, within 2 m, not 1 m), 12.2 (entered
        // at 11.625 m: 4.5 m off), and 30 (outside the grid: skipped).
        let a = lidar_agreement(&label, FREE, &[at(7.8), at(9.3), at(12.2), at(30.0)]);
        assert_eq!(a.rays, 3);
        assert_eq!(a.within, [1, 2, 2]);
        assert_eq!(a.no_hit, 0);
        assert_eq!(a.returns_in_free, 2);
        assert!((a.depth_agreement(0).unwrap() - 100.0 / 3.0).abs() < 1e-9);
    }

    #[test]
    fn a_ray_through_an_empty_label_has_no_hit() {
        let label = row(vec![FREE; 20]);
        let a = lidar_agreement(
            &label,
            FREE,
            &rays_from(DVec3::splat(0.5), &[Vec3::new(5.5, 0.5, 0.5)]),
        );
        assert_eq!((a.rays, a.no_hit, a.returns_in_free), (1, 1, 1));
        assert_eq!(a.within, [0; 3]);
    }
}
