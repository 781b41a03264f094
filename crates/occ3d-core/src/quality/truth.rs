//! Label quality against exact truth (synthetic scenes): the official confusion matrix of the
//! generated semantics against `truth/<scene>/<token>/labels.npz`, inside the truth's camera mask
//! and over the whole grid and per distance band inside the camera mask, plus the geometric IoU
//! of occupied versus free.

use crate::error::{Error, Result};
use crate::label::OccLabel;
use crate::metrics::ConfusionMatrix;
use crate::metrics::distance_bands::BandedConfusion;

/// Truth comparison of one or more frames (sums of counts).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TruthQuality {
    /// Inside the truth's `mask_camera` (the benchmark's evaluation region).
    pub in_camera_mask: ConfusionMatrix,
    /// The same per band of distance from the ego (`metrics::distance_bands::BANDS`).
    pub by_distance_in_camera_mask: BandedConfusion,
    /// Every voxel.
    pub overall: ConfusionMatrix,
    /// Occupied-vs-free counts over every voxel: `[both occupied, only generated, only truth]`.
    pub geometry: [u64; 3],
    /// The same inside the truth's camera mask.
    pub geometry_in_camera_mask: [u64; 3],
}

impl TruthQuality {
    /// Empty counts for `n` classes.
    pub fn new(n: usize) -> TruthQuality {
        TruthQuality {
            in_camera_mask: ConfusionMatrix::new(n),
            by_distance_in_camera_mask: BandedConfusion::new(n),
            overall: ConfusionMatrix::new(n),
            geometry: [0; 3],
            geometry_in_camera_mask: [0; 3],
        }
    }

    /// Adds one frame; the grids must match.
    pub fn add(&mut self, generated: &OccLabel, truth: &OccLabel) -> Result<()> {
        if generated.grid.dims != truth.grid.dims {
            return Err(Error::Invalid(format!(
                "truth grid {:?} differs from the generated grid {:?}",
                truth.grid.dims, generated.grid.dims
            )));
        }
        let (g, t) = (generated.semantics.as_slice(), truth.semantics.as_slice());
        let mask = truth.mask_camera.as_slice();
        self.in_camera_mask.add(t, g, Some(mask));
        self.by_distance_in_camera_mask
            .add_frame(&truth.grid, t, g, Some(mask));
        self.overall.add(t, g, None);
        let free = truth.taxonomy().free_id();
        for ((&a, &b), &m) in g.iter().zip(t).zip(mask) {
            let slot = match (a != free, b != free) {
                (true, true) => 0,
                (true, false) => 1,
                (false, true) => 2,
                (false, false) => continue,
            };
            self.geometry[slot] += 1;
            if m != 0 {
                self.geometry_in_camera_mask[slot] += 1;
            }
        }
        Ok(())
    }

    /// Adds the counts of another comparison.
    pub fn merge(&mut self, o: &TruthQuality) {
        self.in_camera_mask.merge(&o.in_camera_mask);
        self.by_distance_in_camera_mask
            .merge(&o.by_distance_in_camera_mask);
        self.overall.merge(&o.overall);
        for k in 0..3 {
            self.geometry[k] += o.geometry[k];
            self.geometry_in_camera_mask[k] += o.geometry_in_camera_mask[k];
        }
    }

    /// Geometric IoU of occupied voxels over every voxel and inside the camera mask, in
    /// `[0, 1]`.
    pub fn geometric_iou(&self) -> (Option<f64>, Option<f64>) {
        let iou = |[tp, fp, fn_]: [u64; 3]| {
            let union = tp + fp + fn_;
            (union > 0).then(|| tp as f64 / union as f64)
        };
        (iou(self.geometry), iou(self.geometry_in_camera_mask))
    }
}
