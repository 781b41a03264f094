//! Dynamic trail rate, a quality measure that needs no truth: where a moving object was at other
//! times of the scene, the keyframe should see free space (or the ground it drove on), unless
//! something else stands there now. Aggregating a mover's points as static leaves a trail of
//! occupied voxels along its path; this counts them. The swept region is every voxel whose
//! centre lies inside a moving object's box at some time of the scene (its track sampled every
//! `step`), excluding voxels inside any box of the keyframe; the trail rate is the share of the
//! swept voxels that the label fills with a class that is not flat ground.

use glam::DVec3;

use crate::geometry::Pose;
use crate::grid::GridSpec;
use crate::label::OccLabel;
use crate::pipeline::split::{Instance, PlacedBox};
use crate::taxonomy::{FLAT_CLASSES, Taxonomy};

/// How far the centre of an instance's boxes must travel over the scene for it to count as
/// moving, metres.
pub const MOVING_MIN_TRAVEL_M: f64 = 1.0;

/// Counts of one keyframe (they add up over keyframes).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct TrailCounts {
    /// Voxels swept by a moving object at another time and not inside a box of the keyframe.
    pub swept: u64,
    /// Of those, filled with a class other than flat ground.
    pub occupied: u64,
}

impl TrailCounts {
    /// Adds another keyframe.
    pub fn merge(&mut self, o: &TrailCounts) {
        self.swept += o.swept;
        self.occupied += o.occupied;
    }

    /// Trail rate x 100 (`None` without swept voxels).
    pub fn rate(&self) -> Option<f64> {
        (self.swept > 0).then(|| 100.0 * self.occupied as f64 / self.swept as f64)
    }
}

/// The boxes a moving instance occupies over its track, sampled every `step_us` (its keyframe
/// boxes included); instances that travel less than [`MOVING_MIN_TRAVEL_M`] give none.
pub fn swept_boxes(instance: &Instance, step_us: u64) -> Vec<PlacedBox> {
    let (Some(first), Some(last)) = (instance.track.first(), instance.track.last()) else {
        return Vec::new();
    };
    let start = first.1.center;
    let travel = instance
        .track
        .iter()
        .map(|(_, b)| b.center.distance(start))
        .fold(0.0, f64::max);
    if travel < MOVING_MIN_TRAVEL_M {
        return Vec::new();
    }
    let step = step_us.max(1);
    (first.0..=last.0)
        .step_by(step as usize)
        .chain(std::iter::once(last.0))
        .filter_map(|t| instance.box_at(t, 0))
        .collect()
}

/// The trail counts of `label`, whose ego -> global pose is `ego_to_global`, given the swept boxes
/// of the scene's movers and the keyframe's own boxes (all box -> global).
pub fn trail_counts(
    taxonomy: &Taxonomy,
    label: &OccLabel,
    ego_to_global: &Pose,
    swept: &[PlacedBox],
    keyframe_boxes: &[PlacedBox],
) -> TrailCounts {
    let grid = &label.grid;
    let global_to_ego = ego_to_global.inverse();
    let in_ego = |b: &PlacedBox| PlacedBox {
        pose: global_to_ego.compose(&b.pose),
        size: b.size,
    };
    let now: Vec<(PlacedBox, Pose)> = keyframe_boxes
        .iter()
        .map(|b| {
            let b = in_ego(b);
            (b, b.pose.inverse())
        })
        .collect();
    let mut is_ground = [false; 256];
    for name in FLAT_CLASSES {
        if let Some(id) = taxonomy.id_of(name) {
            is_ground[id as usize] = true;
        }
    }
    let free = taxonomy.free_id();
    let semantics = label.semantics.as_slice();
    let mut marked = vec![false; grid.len()];
    let mut out = TrailCounts::default();
    for b in swept.iter().map(in_ego) {
        let to_box = b.pose.inverse();
        for flat in voxels_near(grid, &b) {
            let centre = grid.voxel_center(grid.unflat(flat));
            if marked[flat] || !b.contains_local(to_box.transform_point(centre), 0.0) {
                continue;
            }
            marked[flat] = true;
            if now
                .iter()
                .any(|(k, inv)| k.contains_local(inv.transform_point(centre), 0.0))
            {
                continue;
            }
            out.swept += 1;
            let s = semantics[flat];
            out.occupied += u64::from(s != free && !is_ground[s as usize]);
        }
    }
    out
}

/// Flat indices of the voxels in the axis-aligned bounds of a box (its frame is the grid's).
fn voxels_near(grid: &GridSpec, b: &PlacedBox) -> impl Iterator<Item = usize> + use<> {
    let half = DVec3::new(b.size[1], b.size[0], b.size[2]) / 2.0;
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for corner in 0..8 {
        let sign = DVec3::new(
            if corner & 1 == 0 { -1.0 } else { 1.0 },
            if corner & 2 == 0 { -1.0 } else { 1.0 },
            if corner & 4 == 0 { -1.0 } else { 1.0 },
        );
        let p = b.pose.transform_point(half * sign);
        lo = lo.min(p);
        hi = hi.max(p);
    }
    let spec = *grid;
    let range = move |k: usize| {
        let cell = |x: f64| ((x - spec.min[k]) / spec.voxel_size[k]).floor();
        let a = cell(lo[k]).max(0.0);
        let b = cell(hi[k]).min(spec.dims[k] as f64 - 1.0);
        if a > b || !a.is_finite() || !b.is_finite() {
            0..0
        } else {
            a as usize..b as usize + 1
        }
    };
    let (ri, rj, rk) = (range(0), range(1), range(2));
    ri.flat_map(move |i| {
        let rk = rk.clone();
        rj.clone()
            .flat_map(move |j| rk.clone().map(move |k| spec.flat([i, j, k])))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Box3;
    use crate::taxonomy::OCC3D_NUSCENES;
    use glam::DQuat;

    fn car_at(x: f64) -> Box3 {
        Box3 {
            instance_token: "car".into(),
            category: "vehicle.car".into(),
            center: DVec3::new(x, 1.0, 1.0),
            size: [1.8, 2.0, 1.8],
            rotation: DQuat::IDENTITY,
        }
    }

    #[test]
    fn a_car_that_drove_on_leaves_a_counted_trail_and_a_parked_one_none() {
        // 1 m voxels over x 0..20, y 0..2, z 0..2.
        let grid = GridSpec::from_range([0.0, 0.0, 0.0, 20.0, 2.0, 2.0], [1.0; 3]).unwrap();
        let tax = &OCC3D_NUSCENES;
        let (free, car, manmade) = (tax.free_id(), 4u8, 15u8);
        let mut label = OccLabel::observed(grid, vec![free; grid.len()]);
        // A trail: the voxels of x = 5..6 hold car points left behind, and one manmade voxel.
        for j in 0..2 {
            for k in 0..2 {
                label.semantics.set([5, j, k], car);
            }
        }
        label.semantics.set([8, 0, 0], manmade);
        let moving = Instance {
            token: "car".into(),
            class: car,
            track: vec![(0, car_at(4.0)), (1_000_000, car_at(14.0))],
        };
        // Sampled every 0.1 s the box (2 m long) sweeps x from 3 to 15.
        let swept = swept_boxes(&moving, 100_000);
        assert_eq!(swept.len(), 12);
        let at_keyframe = PlacedBox {
            pose: car_at(14.0).pose(),
            size: car_at(14.0).size,
        };
        let identity = Pose {
            rotation: DQuat::IDENTITY,
            translation: DVec3::ZERO,
        };
        let t = trail_counts(tax, &label, &identity, &swept, &[at_keyframe]);
        // Voxel centres x = 3.5 ..= 14.5 are swept (12 columns of 2 x 2); the keyframe box
        // covers 13.5 and 14.5, leaving 10 columns = 40 voxels, of which 4 car + 1 manmade.
        assert_eq!(
            t,
            TrailCounts {
                swept: 40,
                occupied: 5
            }
        );
        assert_eq!(t.rate(), Some(12.5));
        let parked = Instance {
            track: vec![(0, car_at(4.0)), (1_000_000, car_at(4.5))],
            ..moving
        };
        assert!(swept_boxes(&parked, 100_000).is_empty());
    }
}
