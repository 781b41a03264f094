//! RayIoU (SparseOcc, the CVPR 2024 occupancy metric): LiDAR-like rays are cast from a few
//! origins into the ground truth and the prediction; each ray stops at its first occupied voxel
//! and reports that voxel's class and the depth where the ray leaves it. Rays whose ground-truth
//! class is free are dropped. A ray is a true positive of class `c` at threshold `t` when both
//! classes are `c` and the depths differ by less than `t`. Counts are summed over the dataset;
//! `IoU_c = TP / (N_gt_c + N_pred_c - TP)`, RayIoU = mean over thresholds 1, 2, 4 m and the
//! classes with a non-zero union.

use glam::DVec3;

use super::miou::nanmean;
use crate::grid::GridSpec;
use crate::raycast::VoxelRay;

/// Depth thresholds in metres.
pub const THRESHOLDS: [f64; 3] = [1.0, 2.0, 4.0];

/// LIDAR_TOP position in the nuScenes ego frame (its calibrated translation), used as the ray
/// origin when a frame's keyframe origins are unknown.
pub const NUSCENES_LIDAR_ORIGIN: [f64; 3] = [0.985793, 0.0, 1.84019];

/// Maximum number of origins per frame and the |x|, |y| bound they must satisfy.
pub const MAX_ORIGINS: usize = 8;
const ORIGIN_BOUND: f64 = 39.0;

/// The 39 x 360 unit ray directions of SparseOcc: pitches `-(pi/2 - atan(k + 1))` for
/// `k = 0..9`, then continued with the last spacing until above 0.21 rad; azimuths every degree.
pub fn ray_directions() -> Vec<DVec3> {
    let mut pitches: Vec<f64> = (0..10)
        .map(|k| -(std::f64::consts::FRAC_PI_2 - ((k + 1) as f64).atan()))
        .collect();
    while *pitches.last().unwrap() < 0.21 {
        let n = pitches.len();
        pitches.push(pitches[n - 1] + (pitches[n - 1] - pitches[n - 2]));
    }
    let mut rays = Vec::with_capacity(pitches.len() * 360);
    for &pitch in &pitches {
        for az in 0..360 {
            let a = (az as f64).to_radians();
            rays.push(DVec3::new(
                pitch.cos() * a.cos(),
                pitch.cos() * a.sin(),
                pitch.sin(),
            ));
        }
    }
    rays
}

/// Picks the evaluation origins from candidate LiDAR positions in the current ego frame: those
/// with |x|, |y| < 39 m, at most 8, chosen evenly (`round(linspace(0, n - 1, 8))`).
pub fn pick_origins(candidates: &[DVec3]) -> Vec<DVec3> {
    let kept: Vec<DVec3> = candidates
        .iter()
        .copied()
        .filter(|p| p.x.abs() < ORIGIN_BOUND && p.y.abs() < ORIGIN_BOUND)
        .collect();
    if kept.len() <= MAX_ORIGINS {
        return kept;
    }
    let n = kept.len() - 1;
    (0..MAX_ORIGINS)
        .map(|i| kept[(i as f64 * n as f64 / (MAX_ORIGINS - 1) as f64).round() as usize])
        .collect()
}

/// Class and depth of one ray: the first non-free voxel and the distance at which the ray leaves
/// it; with no hit, free and the distance at which the ray leaves the grid (0 if it never enters).
pub fn cast(grid: &GridSpec, semantics: &[u8], free: u8, origin: DVec3, dir: DVec3) -> (u8, f64) {
    let max = grid.max();
    let reach = (0..3)
        .map(|k| (max[k] - grid.min[k]).powi(2))
        .sum::<f64>()
        .sqrt()
        * 2.0;
    let reach = reach + origin.length();
    let mut exit = 0.0;
    for v in VoxelRay::new(grid, origin, origin + dir * reach) {
        exit = v.t_exit * reach;
        if semantics[v.flat] != free {
            return (semantics[v.flat], exit);
        }
    }
    (free, exit)
}

/// Dataset-level RayIoU counts.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct RayIouCounts {
    /// Number of classes including free (the last).
    pub num_classes: usize,
    /// True positives per threshold and class.
    pub tp: Vec<Vec<u64>>,
    /// Kept rays per ground-truth class.
    pub gt: Vec<u64>,
    /// Kept rays per predicted class.
    pub pred: Vec<u64>,
}

impl RayIouCounts {
    /// Zero counts.
    pub fn new(num_classes: usize) -> RayIouCounts {
        RayIouCounts {
            num_classes,
            tp: vec![vec![0; num_classes]; THRESHOLDS.len()],
            gt: vec![0; num_classes],
            pred: vec![0; num_classes],
        }
    }

    /// Casts every ray of `dirs` from every origin into both grids and adds the counts.
    pub fn add_frame(
        &mut self,
        grid: &GridSpec,
        gt: &[u8],
        pred: &[u8],
        origins: &[DVec3],
        dirs: &[DVec3],
    ) {
        let free = (self.num_classes - 1) as u8;
        for &o in origins {
            for &d in dirs {
                let (gl, gd) = cast(grid, gt, free, o, d);
                if gl == free {
                    continue;
                }
                let (pl, pd) = cast(grid, pred, free, o, d);
                self.gt[gl as usize] += 1;
                self.pred[pl as usize] += 1;
                if gl == pl {
                    for (ti, t) in THRESHOLDS.iter().enumerate() {
                        if (pd - gd).abs() < *t {
                            self.tp[ti][gl as usize] += 1;
                        }
                    }
                }
            }
        }
    }

    /// Adds another frame's or thread's counts.
    pub fn merge(&mut self, other: &RayIouCounts) {
        for (a, b) in self.tp.iter_mut().flatten().zip(other.tp.iter().flatten()) {
            *a += b;
        }
        for (a, b) in self.gt.iter_mut().zip(&other.gt) {
            *a += b;
        }
        for (a, b) in self.pred.iter_mut().zip(&other.pred) {
            *a += b;
        }
    }

    /// IoU per threshold and scored class (free excluded); `None` for a zero union.
    pub fn iou(&self) -> Vec<Vec<Option<f64>>> {
        self.tp
            .iter()
            .map(|tp| {
                (0..self.num_classes - 1)
                    .map(|c| {
                        let union = self.gt[c] + self.pred[c] - tp[c];
                        (union > 0).then(|| tp[c] as f64 / union as f64)
                    })
                    .collect()
            })
            .collect()
    }

    /// RayIoU per threshold, x 100.
    pub fn per_threshold(&self) -> Vec<Option<f64>> {
        self.iou()
            .iter()
            .map(|v| nanmean(v).map(|m| m * 100.0))
            .collect()
    }

    /// Mean of the three thresholds, x 100.
    pub fn ray_iou(&self) -> Option<f64> {
        nanmean(&self.per_threshold())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directions_match_sparseocc() {
        let d = ray_directions();
        assert_eq!(d.len(), 39 * 360);
        let first = d[0].z.asin().to_degrees();
        let last = d[d.len() - 1].z.asin().to_degrees();
        assert!((first + 45.0).abs() < 1e-9, "{first}");
        assert!((last - 12.55).abs() < 0.05, "{last}");
    }

    #[test]
    fn origins_are_bounded_and_spread() {
        let c: Vec<DVec3> = (0..20)
            .map(|i| DVec3::new(i as f64 * 3.0 - 30.0, 0.0, 1.8))
            .collect();
        let o = pick_origins(&c);
        assert_eq!(o.len(), 8);
        assert_eq!(o[0].x, -30.0);
        // All 20 candidates (x = -30 .. 27) are in bounds; 8 are picked, first and last kept.
        assert_eq!(o[7].x, 27.0);
        assert!(o.iter().all(|p| p.x.abs() < 39.0));
    }

    #[test]
    fn hand_computed_single_ray() {
        // 10 x 1 x 1 grid of 0.75 m voxels; a wall in voxel 6 in gt, in voxel 8 in the prediction.
        let g = GridSpec {
            min: [0.0, 0.0, 0.0],
            voxel_size: [0.75; 3],
            dims: [10, 1, 1],
        };
        let free = 3u8;
        let mut gt = vec![free; 10];
        gt[6] = 1;
        let mut pred = vec![free; 10];
        pred[8] = 1;
        let o = DVec3::new(0.5, 0.3, 0.3);
        // The gt ray leaves voxel 6 at x = 7 * 0.75 = 5.25, 4.75 m from the origin.
        let (label, depth) = cast(&g, &gt, free, o, DVec3::X);
        assert_eq!(label, 1);
        assert!((depth - 4.75).abs() < 1e-9, "{depth}");
        let mut c = RayIouCounts::new(4);
        c.add_frame(&g, &gt, &pred, &[o], &[DVec3::X, -DVec3::X]);
        // The -x ray finds no gt hit and is dropped; the +x ray is off by 1.5 m.
        assert_eq!(c.gt[1], 1);
        assert_eq!(c.tp[0][1], 0, "1.5 m error is not < 1 m");
        assert_eq!(c.tp[1][1], 1);
        assert_eq!(c.tp[2][1], 1);
        let per = c.per_threshold();
        assert_eq!(per[0], Some(0.0));
        assert_eq!(per[1], Some(100.0));
    }
}
