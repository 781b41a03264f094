//! The flow half of the CVPR 2024 occupancy-and-flow metric (OpenOcc v2), as its
//! `ray_metrics.py` computes it: on every ray that is a true positive at the 2 m threshold, the
//! L2 distance between the predicted and the ground-truth flow read at the voxels where the
//! two rays stop. AVE is its mean per class over the vehicle and pedestrian classes, mAVE the
//! mean over those with a true positive, and the Occ score `0.9 RayIoU + 0.1 max(1 - mAVE, 0)`.

use super::RayPair;

/// The threshold index (of [`super::THRESHOLDS`]) whose true positives carry flow: 2 m.
const FLOW_THRESHOLD: usize = 1;

/// Dataset-level flow errors per class.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FlowErrors {
    /// Per class, whether its flow is scored.
    pub scored: Vec<bool>,
    /// Sum of L2 flow errors over the class's true-positive rays, m/s.
    pub sum: Vec<f64>,
    /// Number of those rays.
    pub count: Vec<u64>,
}

impl FlowErrors {
    /// No rays yet, over `num_classes` classes of which `flow_classes` are scored.
    pub fn new(num_classes: usize, flow_classes: &[u8]) -> FlowErrors {
        FlowErrors {
            scored: (0..num_classes)
                .map(|c| flow_classes.contains(&(c as u8)))
                .collect(),
            sum: vec![0.0; num_classes],
            count: vec![0; num_classes],
        }
    }

    /// Adds `ray`'s flow error when it is a true positive at 2 m of a scored class; `gt` and
    /// `pred` are the two grids' flow per voxel.
    pub fn add_ray(&mut self, ray: &RayPair, gt: &[[f32; 2]], pred: &[[f32; 2]]) {
        let class = ray.gt_class as usize;
        let tp = ray.gt_class == ray.pred_class && ray.within[FLOW_THRESHOLD];
        let (Some(g), Some(p)) = (ray.gt_voxel, ray.pred_voxel) else {
            return;
        };
        if !tp || !self.scored[class] {
            return;
        }
        // float32 as the reference's arrays hold it, summed in float64.
        let (dx, dy) = (gt[g][0] - pred[p][0], gt[g][1] - pred[p][1]);
        self.sum[class] += dx.hypot(dy) as f64;
        self.count[class] += 1;
    }

    /// Adds another frame's or thread's errors.
    pub fn merge(&mut self, other: &FlowErrors) {
        for (a, b) in self.sum.iter_mut().zip(&other.sum) {
            *a += b;
        }
        for (a, b) in self.count.iter_mut().zip(&other.count) {
            *a += b;
        }
    }

    /// AVE per class: `None` for classes not scored or without a true positive.
    pub fn ave(&self) -> Vec<Option<f64>> {
        (0..self.sum.len())
            .map(|c| {
                (self.scored[c] && self.count[c] > 0).then(|| self.sum[c] / self.count[c] as f64)
            })
            .collect()
    }

    /// mAVE: the mean AVE over the classes that have one.
    pub fn mave(&self) -> Option<f64> {
        super::nanmean(&self.ave())
    }
}

/// The Occ score of RayIoU (a fraction, 0 to 1) and mAVE (m/s).
pub fn occ_score(ray_iou: f64, mave: f64) -> f64 {
    0.9 * ray_iou + 0.1 * (1.0 - mave).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ray(class: u8, within_2m: bool, voxels: (usize, usize)) -> RayPair {
        RayPair {
            gt_class: class,
            pred_class: class,
            gt_depth: 10.0,
            pred_depth: 10.0,
            within: [false, within_2m, true],
            gt_voxel: Some(voxels.0),
            pred_voxel: Some(voxels.1),
        }
    }

    #[test]
    fn hand_computed_mave_and_occ_score() {
        // Classes 0 and 1 carry flow; class 2 does not.
        let mut errors = FlowErrors::new(4, &[0, 1]);
        let gt = [[1.0, 0.0], [0.0, 0.0], [2.0, 2.0]];
        let pred = [[1.0, 0.0], [3.0, 4.0], [2.0, 2.0]];
        errors.add_ray(&ray(0, true, (0, 1)), &gt, &pred); // |(1,0)-(3,4)| = sqrt(20)
        errors.add_ray(&ray(0, true, (2, 2)), &gt, &pred); // 0
        errors.add_ray(&ray(0, false, (0, 1)), &gt, &pred); // beyond 2 m: not counted
        errors.add_ray(&ray(1, true, (1, 1)), &gt, &pred); // |(0,0)-(3,4)| = 5
        errors.add_ray(&ray(2, true, (0, 1)), &gt, &pred); // not a flow class
        let ave = errors.ave();
        assert!((ave[0].unwrap() - 20f64.sqrt() / 2.0).abs() < 1e-6);
        assert_eq!(ave[1], Some(5.0));
        assert_eq!((ave[2], ave[3]), (None, None));
        let mave = errors.mave().unwrap();
        assert!((mave - (20f64.sqrt() / 2.0 + 5.0) / 2.0).abs() < 1e-6);
        assert!((occ_score(1.0, 0.5) - 0.95).abs() < 1e-12);
        assert!(
            (occ_score(0.5, 3.0) - 0.45).abs() < 1e-12,
            "mAVE above 1 adds nothing"
        );
    }
}
