//! What the keyframe's points say inside each occupied voxel, for image-guided refinement
//! (stage 7): whether the keyframe's own sweep hit it, and the box around the points and samples
//! that fell in it, and how many sweeps saw it. A voxel is a 0.4 m cube but the surface in it is often a thin slab (ground
//! under a grazing view) or a sliver (a pole, a cone, the edge of a car); a pixel ray crossing
//! the empty part of the voxel says nothing about that surface, so refinement only counts a
//! pass when the ray meets the box.

use glam::{DVec3, Vec3};
use rayon::prelude::*;

use crate::grid::GridSpec;

/// One point or sample as evidence.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EvidencePoint {
    /// In the label's frame.
    pub position: Vec3,
    /// The sweep it was measured in; `None` for a mesh or ground sample.
    pub sweep: Option<u32>,
    /// Measured in the keyframe's own sweep.
    pub current: bool,
}

/// What is known of one voxel.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Voxel {
    flat: usize,
    lo: Vec3,
    hi: Vec3,
    current: bool,
    sweeps: u32,
}

/// Per occupied voxel: the box of its points, whether the keyframe's own sweep hit it, and how
/// many sweeps have points in it. Sorted by flat index; a voxel without points is absent.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VoxelEvidence {
    voxels: Vec<Voxel>,
}

impl VoxelEvidence {
    /// Gathers `points` on `grid`; each box is grown by `margin` metres on every side.
    pub fn new(grid: &GridSpec, points: impl Iterator<Item = EvidencePoint>, margin: f32) -> Self {
        let mut hits: Vec<(usize, u32, EvidencePoint)> = points
            .filter_map(|p| {
                let ijk = grid.voxel_of(p.position.as_dvec3())?;
                Some((grid.flat(ijk), p.sweep.unwrap_or(u32::MAX), p))
            })
            .collect();
        hits.par_sort_unstable_by_key(|h| (h.0, h.1));
        let mut voxels: Vec<Voxel> = Vec::new();
        let mut last_sweep = None;
        for (flat, sweep, p) in hits {
            let new_sweep = p.sweep.is_some() && last_sweep != Some((flat, sweep));
            last_sweep = Some((flat, sweep));
            match voxels.last_mut() {
                Some(v) if v.flat == flat => {
                    v.lo = v.lo.min(p.position);
                    v.hi = v.hi.max(p.position);
                    v.current |= p.current;
                    v.sweeps += u32::from(new_sweep);
                }
                _ => voxels.push(Voxel {
                    flat,
                    lo: p.position,
                    hi: p.position,
                    current: p.current,
                    sweeps: u32::from(new_sweep),
                }),
            }
        }
        for v in &mut voxels {
            v.lo -= margin;
            v.hi += margin;
        }
        VoxelEvidence { voxels }
    }

    /// How many sweeps have a point in voxel `flat`.
    pub fn sweeps(&self, flat: usize) -> u32 {
        self.get(flat).map_or(0, |v| v.sweeps)
    }

    fn get(&self, flat: usize) -> Option<&Voxel> {
        self.voxels
            .binary_search_by_key(&flat, |v| v.flat)
            .ok()
            .map(|i| &self.voxels[i])
    }

    /// Whether the keyframe's own sweep has a point in voxel `flat`.
    pub fn hit_by_keyframe(&self, flat: usize) -> bool {
        self.get(flat).is_some_and(|v| v.current)
    }

    /// Whether the ray `origin + t dir`, `t >= 0`, meets the box of voxel `flat`'s points; true
    /// for a voxel without points (nothing narrower than the voxel is known).
    pub fn ray_meets(&self, flat: usize, origin: DVec3, dir: DVec3) -> bool {
        let Some(v) = self.get(flat) else {
            return true;
        };
        let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
        for k in 0..3 {
            let (a, b) = (v.lo[k] as f64, v.hi[k] as f64);
            if dir[k] == 0.0 {
                if origin[k] < a || origin[k] > b {
                    return false;
                }
                continue;
            }
            let (ta, tb) = ((a - origin[k]) / dir[k], (b - origin[k]) / dir[k]);
            t0 = t0.max(ta.min(tb));
            t1 = t1.min(ta.max(tb));
        }
        t0 <= t1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rays_over_a_thin_ground_slab_do_not_meet_it() {
        let grid = GridSpec::from_range([0.0, 0.0, 0.0, 0.8, 0.8, 0.8], [0.4; 3]).unwrap();
        // Ground points at z = 0.02 in voxel (0, 0, 0) from sweeps 3, 3 and 5 and a sample; one
        // keyframe point in voxel (1, 0, 0).
        let point = |x, y, z, sweep, current| EvidencePoint {
            position: Vec3::new(x, y, z),
            sweep,
            current,
        };
        let points = [
            point(0.1, 0.1, 0.02, Some(3), false),
            point(0.3, 0.3, 0.02, Some(5), false),
            point(0.2, 0.2, 0.02, Some(3), false),
            point(0.2, 0.1, 0.01, None, false),
            point(0.5, 0.1, 0.3, Some(0), true),
        ];
        let e = VoxelEvidence::new(&grid, points.into_iter(), 0.05);
        let flat = |ijk| grid.flat(ijk);
        assert_eq!(e.sweeps(flat([0, 0, 0])), 2);
        assert_eq!(e.sweeps(flat([1, 0, 0])), 1);
        assert_eq!(e.sweeps(flat([1, 1, 1])), 0);
        assert!(e.hit_by_keyframe(flat([1, 0, 0])));
        assert!(!e.hit_by_keyframe(flat([0, 0, 0])));
        let along_x = DVec3::X;
        // Through the voxel at z = 0.3: above the slab (which ends at 0.07).
        assert!(!e.ray_meets(flat([0, 0, 0]), DVec3::new(-1.0, 0.2, 0.3), along_x));
        // At z = 0.05: through the slab.
        assert!(e.ray_meets(flat([0, 0, 0]), DVec3::new(-1.0, 0.2, 0.05), along_x));
        // Pointing away from the slab.
        assert!(!e.ray_meets(flat([0, 0, 0]), DVec3::new(-1.0, 0.2, 0.05), -along_x));
        // A voxel without points: the whole voxel counts.
        assert!(e.ray_meets(flat([1, 1, 1]), DVec3::new(-1.0, 0.6, 0.6), along_x));
    }
}
