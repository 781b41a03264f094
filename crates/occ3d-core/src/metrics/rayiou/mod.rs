//! RayIoU (SparseOcc, the CVPR 2024 occupancy metric): LiDAR-like rays are cast from a few
//! origins into the ground truth and the prediction; each ray stops at its first occupied voxel
//! and reports that voxel's class and the depth where the ray leaves it. Rays whose ground-truth
//! class is free are dropped. A ray is a true positive of class `c` at threshold `t` when both
//! classes are `c` and the depths differ by less than `t`. Counts are summed over the dataset;
//! `IoU_c = TP / (N_gt_c + N_pred_c - TP)`, RayIoU = mean over thresholds 1, 2, 4 m and the
//! classes with a non-zero union.
//!
//! By default the rays are cast as SparseOcc's own code casts them ([`sparseocc`]), so the
//! figures are those papers publish; [`RayConvention::Exact`] casts them exactly ([`exact`]).

pub mod exact;
pub mod flow;
pub mod origins;
pub mod sparseocc;

use glam::DVec3;

pub use origins::{NUSCENES_LIDAR_ORIGIN, Origin};

use super::miou::nanmean;
use crate::grid::GridSpec;
pub use flow::{FlowErrors, occ_score};

/// Depth thresholds in metres.
pub const THRESHOLDS: [f64; 3] = [1.0, 2.0, 4.0];

/// How the rays are cast.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum RayConvention {
    /// As SparseOcc's `ray_metrics.py` and CUDA kernel do: float32 inputs, the truncated start
    /// voxel counted even at zero length, its tie order and step bound. Published figures use it.
    #[default]
    SparseOcc,
    /// Exact float64 geometry, the start voxel the one the ray runs through; not comparable with
    /// published figures.
    Exact,
}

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

/// One ray cast into the ground truth and the prediction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayPair {
    /// Ground-truth class where the ray stops (free when it hits nothing).
    pub gt_class: u8,
    /// Predicted class where the ray stops.
    pub pred_class: u8,
    /// Ground-truth depth, metres.
    pub gt_depth: f64,
    /// Predicted depth, metres.
    pub pred_depth: f64,
    /// Whether the depths agree within each of [`THRESHOLDS`], compared as the convention
    /// compares them.
    pub within: [bool; 3],
    /// The ground-truth voxel the ray reports (`None`: no hit in the exact convention, or never
    /// in the grid).
    pub gt_voxel: Option<usize>,
    /// The predicted voxel the ray reports.
    pub pred_voxel: Option<usize>,
}

/// Casts RayIoU's rays into one grid's ground truth and predictions.
#[derive(Clone, Debug)]
pub struct RayCaster {
    convention: RayConvention,
    grid: GridSpec,
    kernel: sparseocc::KernelGrid,
    dirs: Vec<DVec3>,
    free: u8,
}

impl RayCaster {
    /// SparseOcc's rays on `grid`, whose last class of `num_classes` is free.
    pub fn new(grid: GridSpec, num_classes: usize, convention: RayConvention) -> RayCaster {
        RayCaster {
            convention,
            grid,
            kernel: sparseocc::KernelGrid::new(&grid),
            dirs: ray_directions(),
            free: (num_classes - 1) as u8,
        }
    }

    /// The grid the rays are cast into.
    pub fn grid(&self) -> &GridSpec {
        &self.grid
    }

    /// The convention the rays are cast with.
    pub fn convention(&self) -> RayConvention {
        self.convention
    }

    /// The ray directions (unit vectors in the ego frame), origin by origin in this order.
    pub fn directions(&self) -> &[DVec3] {
        &self.dirs
    }

    /// Casts the ray from `origin` along the unit `dir` into both grids.
    pub fn cast(&self, gt: &[u8], pred: &[u8], origin: DVec3, dir: DVec3) -> RayPair {
        match self.convention {
            RayConvention::SparseOcc => {
                let [g, p] = sparseocc::cast(&self.kernel, [gt, pred], self.free, origin, dir);
                RayPair {
                    gt_class: g.class,
                    pred_class: p.class,
                    gt_depth: g.depth as f64,
                    pred_depth: p.depth as f64,
                    within: THRESHOLDS.map(|t| sparseocc::within(p.depth, g.depth, t)),
                    gt_voxel: g.voxel,
                    pred_voxel: p.voxel,
                }
            }
            RayConvention::Exact => {
                let (gt_class, gt_depth, gt_voxel) =
                    exact::cast(&self.grid, gt, self.free, origin, dir);
                let (pred_class, pred_depth, pred_voxel) =
                    exact::cast(&self.grid, pred, self.free, origin, dir);
                RayPair {
                    gt_class,
                    pred_class,
                    gt_depth,
                    pred_depth,
                    within: THRESHOLDS.map(|t| (pred_depth - gt_depth).abs() < t),
                    gt_voxel,
                    pred_voxel,
                }
            }
        }
    }

    /// Every ray of every origin, origin by origin, each direction in [`Self::directions`]
    /// order, the ones whose ground truth is free included.
    pub fn for_each_ray(
        &self,
        gt: &[u8],
        pred: &[u8],
        origins: &[DVec3],
        mut f: impl FnMut(RayPair),
    ) {
        for &o in origins {
            for &d in &self.dirs {
                f(self.cast(gt, pred, o, d));
            }
        }
    }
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

    /// Counts one ray; rays whose ground truth is free are dropped. Returns whether it was kept.
    pub fn add_ray(&mut self, ray: &RayPair) -> bool {
        let free = self.num_classes - 1;
        let (g, p) = (ray.gt_class as usize, ray.pred_class as usize);
        if g == free {
            return false;
        }
        self.gt[g] += 1;
        self.pred[p] += 1;
        if g == p {
            for (tp, within) in self.tp.iter_mut().zip(ray.within) {
                tp[g] += u64::from(within);
            }
        }
        true
    }

    /// Casts every ray of `caster` from every origin into both grids and adds the counts.
    /// Returns the number of rays kept.
    pub fn add_frame(
        &mut self,
        caster: &RayCaster,
        gt: &[u8],
        pred: &[u8],
        origins: &[DVec3],
    ) -> u64 {
        self.add_frame_with(caster, gt, pred, origins, |_| {})
    }

    /// [`RayIouCounts::add_frame`], calling `kept(ray)` on every ray that is counted.
    pub fn add_frame_with(
        &mut self,
        caster: &RayCaster,
        gt: &[u8],
        pred: &[u8],
        origins: &[DVec3],
        mut kept: impl FnMut(&RayPair),
    ) -> u64 {
        let mut count = 0;
        caster.for_each_ray(gt, pred, origins, |ray| {
            if self.add_ray(&ray) {
                count += 1;
                kept(&ray);
            }
        });
        count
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
    fn hand_computed_counts_under_both_conventions() {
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
        for convention in [RayConvention::SparseOcc, RayConvention::Exact] {
            let caster = RayCaster::new(g, 4, convention);
            let forward = caster.cast(&gt, &pred, o, DVec3::X);
            // The gt ray leaves voxel 6 at x = 5.25 m, 4.75 m from the origin; the prediction's
            // leaves voxel 8 at 6.75 m, 6.25 m away.
            assert_eq!((forward.gt_class, forward.pred_class), (1, 1));
            assert!((forward.gt_depth - 4.75).abs() < 1e-6, "{forward:?}");
            assert!((forward.pred_depth - 6.25).abs() < 1e-6, "{forward:?}");
            assert_eq!(forward.within, [false, true, true], "1.5 m error");
            let mut c = RayIouCounts::new(4);
            // The -x ray finds no gt hit and is dropped.
            assert!(c.add_ray(&forward));
            assert!(!c.add_ray(&caster.cast(&gt, &pred, o, -DVec3::X)));
            assert_eq!(c.gt[1], 1);
            assert_eq!(c.tp[0][1], 0, "1.5 m error is not < 1 m");
            assert_eq!(c.tp[1][1], 1);
            assert_eq!(c.tp[2][1], 1);
            let per = c.per_threshold();
            assert_eq!(per[0], Some(0.0));
            assert_eq!(per[1], Some(100.0));
        }
    }

    #[test]
    fn the_float32_origin_can_start_in_the_next_voxel() {
        // y = -1e-7 m is voxel 99.99999975 in float64 but exactly 100.0 in float32: the
        // reference starts in voxel 100 and leaves it at once towards -y; the exact rays start
        // in voxel 99.
        let g = GridSpec::OCC3D_NUSCENES;
        let gt = vec![17u8; g.len()];
        let mut pred = gt.clone();
        pred[g.flat([102, 100, 7])] = 4;
        let o = DVec3::new(0.985793, -1e-7, 1.84019);
        assert_eq!(((o.y + 40.0) / 0.4) as f32, 100.0);
        let r = RayCaster::new(g, 18, RayConvention::SparseOcc).cast(&gt, &pred, o, -DVec3::Y);
        assert_eq!((r.pred_class, r.pred_depth), (4, 0.0));
        let e = RayCaster::new(g, 18, RayConvention::Exact).cast(&gt, &pred, o, -DVec3::Y);
        assert_eq!(e.pred_class, 17);
    }

    #[test]
    fn only_the_reference_counts_the_zero_length_start_voxel() {
        // Occ3D's grid with the nuScenes LiDAR origin, whose y = 0 is a voxel face; the
        // prediction occupies the origin's voxel (102, 100, 7), the ground truth a wall further
        // along -y.
        let g = GridSpec::OCC3D_NUSCENES;
        let mut gt = vec![17u8; g.len()];
        gt[g.flat([102, 90, 7])] = 15;
        let mut pred = gt.clone();
        pred[g.flat([102, 100, 7])] = 4;
        let o = DVec3::from(NUSCENES_LIDAR_ORIGIN);
        let reference = RayCaster::new(g, 18, RayConvention::SparseOcc);
        let r = reference.cast(&gt, &pred, o, -DVec3::Y);
        assert_eq!((r.pred_class, r.pred_depth), (4, 0.0));
        assert_eq!(r.gt_class, 15);
        let exact = RayCaster::new(g, 18, RayConvention::Exact);
        let e = exact.cast(&gt, &pred, o, -DVec3::Y);
        assert_eq!(
            e.pred_class, 15,
            "the exact start voxel is 99: it never sees voxel 100"
        );
    }
}
