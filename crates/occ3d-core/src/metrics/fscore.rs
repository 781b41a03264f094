//! The CVPR 2023 occupancy challenge's F-score (`Metric_FScore`): per frame, the occupied
//! voxels of ground truth and prediction (neither free nor outside the mask) become their voxel
//! centres; accuracy is the share of predicted centres with a ground-truth centre nearer than
//! the accuracy threshold, completeness the share of ground-truth centres with a predicted one
//! nearer than the completeness threshold, and the frame's F-score
//! `2 / (1 / (accuracy + 1e-8) + 1 / (completeness + 1e-8))`. The dataset's F-score is the mean
//! over frames. The challenge computes the distances between float64 centres with a k-d tree;
//! here the few voxels that can lie within a threshold are looked up in the grid and their
//! distances computed the same way (centre `idx * size + size / 2 + min`, the Euclidean norm
//! summed axis by axis), so a neighbour exactly one voxel away counts or not as it does there.
//! A frame without predicted voxels scores 0, as there; one without ground-truth voxels but with
//! predicted ones (where the reference's tree fails) scores 0 too.

use crate::grid::GridSpec;
use crate::grid::bits::VoxelBits;

/// The challenge's evaluation script calls `Metric_FScore` with both thresholds at 0.4 m.
pub const THRESHOLD: f64 = 0.4;

/// The reference's `eps`.
const EPS: f64 = 1e-8;

/// Dataset-level F-score sums.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FScoreSums {
    /// Accuracy threshold, metres.
    pub threshold_acc: f64,
    /// Completeness threshold, metres.
    pub threshold_complete: f64,
    /// Frames added.
    pub frames: u64,
    /// Sum of the frames' accuracies.
    pub accuracy: f64,
    /// Sum of the frames' completenesses.
    pub completeness: f64,
    /// Sum of the frames' F-scores.
    pub f_score: f64,
}

impl FScoreSums {
    /// No frames yet, with the challenge's thresholds.
    pub fn new() -> FScoreSums {
        FScoreSums {
            threshold_acc: THRESHOLD,
            threshold_complete: THRESHOLD,
            frames: 0,
            accuracy: 0.0,
            completeness: 0.0,
            f_score: 0.0,
        }
    }

    /// Adds one frame: `gt` and `pred` class ids on `grid`, `free` the free id, voxels where
    /// `mask` is 0 left out of both.
    pub fn add_frame(
        &mut self,
        grid: &GridSpec,
        gt: &[u8],
        pred: &[u8],
        mask: Option<&[u8]>,
        free: u8,
    ) {
        let occupied = |classes: &[u8]| -> Vec<usize> {
            (0..classes.len())
                .filter(|&f| classes[f] != free && mask.is_none_or(|m| m[f] != 0))
                .collect()
        };
        let (gt_voxels, pred_voxels) = (occupied(gt), occupied(pred));
        let (accuracy, completeness) = if pred_voxels.is_empty() || gt_voxels.is_empty() {
            (0.0, 0.0)
        } else {
            (
                share_near(grid, &pred_voxels, &gt_voxels, self.threshold_acc),
                share_near(grid, &gt_voxels, &pred_voxels, self.threshold_complete),
            )
        };
        let f = if pred_voxels.is_empty() {
            0.0
        } else {
            2.0 / (1.0 / (accuracy + EPS) + 1.0 / (completeness + EPS))
        };
        self.frames += 1;
        self.accuracy += accuracy;
        self.completeness += completeness;
        self.f_score += f;
    }

    /// Adds another thread's sums.
    pub fn merge(&mut self, other: &FScoreSums) {
        self.frames += other.frames;
        self.accuracy += other.accuracy;
        self.completeness += other.completeness;
        self.f_score += other.f_score;
    }

    /// Mean (accuracy, completeness, F-score) over the frames.
    pub fn means(&self) -> Option<(f64, f64, f64)> {
        let n = self.frames as f64;
        (self.frames > 0).then(|| (self.accuracy / n, self.completeness / n, self.f_score / n))
    }
}

impl Default for FScoreSums {
    fn default() -> Self {
        FScoreSums::new()
    }
}

/// The share of voxels `from` with a voxel of `to` whose centre is nearer than `threshold`.
fn share_near(grid: &GridSpec, from: &[usize], to: &[usize], threshold: f64) -> f64 {
    let mut targets = VoxelBits::new(grid.len());
    for &f in to {
        targets.set(f);
    }
    // Every offset that can hold a centre nearer than the threshold, with a voxel to spare.
    let reach = grid.voxel_size.map(|s| (threshold / s).floor() as i64 + 1);
    let span = |k: usize| -reach[k]..=reach[k];
    let offsets: Vec<[i64; 3]> = span(0)
        .flat_map(|dx| span(1).flat_map(move |dy| span(2).map(move |dz| [dx, dy, dz])))
        .collect();
    let centre =
        |i: i64, k: usize| i as f64 * grid.voxel_size[k] + grid.voxel_size[k] / 2.0 + grid.min[k];
    let dims = grid.dims.map(|n| n as i64);
    let near = |f: usize| {
        let q = grid.unflat(f).map(|i| i as i64);
        offsets.iter().any(|d| {
            let v = [0, 1, 2].map(|k| q[k] + d[k]);
            if (0..3).any(|k| v[k] < 0 || v[k] >= dims[k])
                || !targets.contains(grid.flat(v.map(|i| i as usize)))
            {
                return false;
            }
            // Summed axis by axis, as the reference's Euclidean norm is.
            let d2 = (0..3).fold(0.0, |s, k| {
                let d = centre(q[k], k) - centre(v[k], k);
                s + d * d
            });
            d2.sqrt() < threshold
        })
    };
    from.iter().filter(|&&f| near(f)).count() as f64 / from.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_frame() {
        // A 4 x 1 x 1 row of 1 m voxels; free is 9. Ground truth at 0 and 3, prediction at 0
        // and 1: with a 1.5 m threshold, the predicted 1 is 1 m from ground-truth 0 (near) and
        // ground-truth 3 is 2 m from predicted 1 (not): accuracy 1, completeness 1/2.
        let grid = GridSpec {
            min: [0.0; 3],
            voxel_size: [1.0; 3],
            dims: [4, 1, 1],
        };
        let (gt, pred) = ([1, 9, 9, 2], [1, 3, 9, 9]);
        let mut sums = FScoreSums {
            threshold_acc: 1.5,
            threshold_complete: 1.5,
            ..FScoreSums::new()
        };
        sums.add_frame(&grid, &gt, &pred, None, 9);
        let (acc, cmpl, f) = sums.means().unwrap();
        assert_eq!((acc, cmpl), (1.0, 0.5));
        assert!((f - 2.0 / 3.0).abs() < 1e-7, "{f}");
        // Masking voxel 3 out leaves one ground-truth voxel, which a prediction is near.
        let mut masked = FScoreSums {
            threshold_acc: 1.5,
            threshold_complete: 1.5,
            ..FScoreSums::new()
        };
        masked.add_frame(&grid, &gt, &pred, Some(&[1, 1, 1, 0]), 9);
        assert_eq!(masked.means().unwrap().1, 1.0);
        // No prediction: zero.
        let mut empty = FScoreSums::new();
        empty.add_frame(&grid, &gt, &[9; 4], None, 9);
        assert_eq!(empty.means().unwrap(), (0.0, 0.0, 0.0));
    }
}
