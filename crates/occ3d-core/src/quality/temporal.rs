//! Temporal consistency, a quality measure that needs no truth: the static world does not move,
//! so two consecutive keyframes' labels should agree on it once both are placed in the global
//! frame. Every voxel of the earlier label is mapped through the ego poses to the nearest voxel
//! of the later one; where both voxels were observed by the LiDAR (`mask_lidar`), the static
//! occupancy ([`STATIC_CLASSES`]: ground, buildings, vegetation) is compared as an IoU, and the voxels static in
//! both as a class agreement. Occlusion and range differences stay out of the figure because
//! only voxels observed in both count.

use glam::DVec3;

use crate::geometry::Pose;
use crate::label::OccLabel;
use crate::taxonomy::{STATIC_CLASSES, Taxonomy};

/// Counts of one comparison (they add up over keyframe pairs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct TemporalAgreement {
    /// Voxels observed in both labels.
    pub observed_in_both: u64,
    /// Of those, static in either label.
    pub static_in_either: u64,
    /// Static in both.
    pub static_in_both: u64,
    /// Static in both with the same class.
    pub same_class: u64,
}

impl TemporalAgreement {
    /// Adds another comparison.
    pub fn merge(&mut self, o: &TemporalAgreement) {
        self.observed_in_both += o.observed_in_both;
        self.static_in_either += o.static_in_either;
        self.static_in_both += o.static_in_both;
        self.same_class += o.same_class;
    }

    /// Static occupancy IoU x 100 (`None` without static voxels).
    pub fn static_iou(&self) -> Option<f64> {
        (self.static_in_either > 0)
            .then(|| 100.0 * self.static_in_both as f64 / self.static_in_either as f64)
    }

    /// Share of the voxels static in both that keep their class, x 100.
    pub fn class_agreement(&self) -> Option<f64> {
        (self.static_in_both > 0)
            .then(|| 100.0 * self.same_class as f64 / self.static_in_both as f64)
    }
}

/// Compares `earlier` with `later`; `earlier_to_later` maps the earlier ego frame into the later
/// one (`later.ego_to_global^-1 * earlier.ego_to_global`).
pub fn temporal_agreement(
    taxonomy: &Taxonomy,
    earlier: &OccLabel,
    later: &OccLabel,
    earlier_to_later: &Pose,
) -> TemporalAgreement {
    let mut is_static = [false; 256];
    for name in STATIC_CLASSES {
        if let Some(id) = taxonomy.id_of(name) {
            is_static[id as usize] = true;
        }
    }
    let mut out = TemporalAgreement::default();
    let (ga, gb) = (&earlier.grid, &later.grid);
    let (sa, sb) = (earlier.semantics.as_slice(), later.semantics.as_slice());
    let (ma, mb) = (earlier.mask_lidar.as_slice(), later.mask_lidar.as_slice());
    for f in 0..ga.len() {
        if ma[f] == 0 {
            continue;
        }
        let centre: DVec3 = ga.voxel_center(ga.unflat(f));
        let Some(ijk) = gb.voxel_of(earlier_to_later.transform_point(centre)) else {
            continue;
        };
        let g = gb.flat(ijk);
        if mb[g] == 0 {
            continue;
        }
        out.observed_in_both += 1;
        let (a, b) = (is_static[sa[f] as usize], is_static[sb[g] as usize]);
        out.static_in_either += u64::from(a || b);
        out.static_in_both += u64::from(a && b);
        out.same_class += u64::from(a && b && sa[f] == sb[g]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::GridSpec;
    use crate::taxonomy::OCC3D_NUSCENES;
    use glam::DQuat;

    #[test]
    fn a_wall_seen_from_two_poses_agrees_and_a_moved_voxel_does_not() {
        let grid = GridSpec::from_range([0.0, 0.0, 0.0, 4.0, 0.4, 0.4], [0.4; 3]).unwrap();
        let (free, manmade, road, car) = (17u8, 15u8, 11u8, 4u8);
        // Earlier: manmade at x = 2.0..2.4, road at 3.2..3.6, a car at 0.4..0.8 (not static).
        let mut a = vec![free; 10];
        a[5] = manmade;
        a[8] = road;
        a[1] = car;
        // The ego moved 0.8 m along +x: in the later frame everything sits 0.8 m nearer.
        let mut b = vec![free; 10];
        b[3] = manmade;
        b[6] = sidewalk_id();
        b[4] = manmade; // a voxel the earlier label had free
        let moved = Pose {
            rotation: DQuat::IDENTITY,
            translation: DVec3::new(-0.8, 0.0, 0.0),
        };
        let t = temporal_agreement(
            &OCC3D_NUSCENES,
            &OccLabel::observed(grid, a),
            &OccLabel::observed(grid, b),
            &moved,
        );
        // Voxels 0 and 1 of the earlier label fall outside the later grid.
        assert_eq!(t.observed_in_both, 8);
        // Static in either: wall (both), road/sidewalk (both), the extra manmade voxel.
        assert_eq!(t.static_in_either, 3);
        assert_eq!(t.static_in_both, 2);
        assert_eq!(t.same_class, 1);
        assert!((t.static_iou().unwrap() - 200.0 / 3.0).abs() < 1e-9);
        assert_eq!(t.class_agreement(), Some(50.0));
    }

    fn sidewalk_id() -> u8 {
        OCC3D_NUSCENES.id_of("sidewalk").unwrap()
    }
}
