//! The measures of one generated keyframe that need its source scene: 3D-2D consistency for
//! each camera with a 2D mask, and the label-free measures (held-out LiDAR agreement, dynamic
//! trail rate). Computed here once for `check`, which reports them, and the review queue, which
//! sorts by them.

use super::label_free::{LabelFree, SceneEvidence, label_free_measures};
use super::{CameraConsistency, keyframe_consistency, single_frame_points};
use crate::error::Result;
use crate::label::OccLabel;
use crate::metrics::ConfusionMatrix;
use crate::pipeline::PipelineConfig;
use crate::quality::consistency::Labels3d;
use crate::scene::Sequence;
use crate::taxonomy::Taxonomy;

/// What [`KeyframeMeasures::of`] found.
pub struct KeyframeMeasures {
    /// Consistency per camera with a 2D mask.
    pub cameras: Vec<CameraConsistency>,
    /// The label-free measures.
    pub label_free: LabelFree,
}

impl KeyframeMeasures {
    /// The measures of `label`, keyframe `kf` of `seq`, generated with `config`.
    pub fn of(
        taxonomy: &Taxonomy,
        (seq, evidence): (&Sequence, &SceneEvidence),
        kf: usize,
        config: &PipelineConfig,
        label: &OccLabel,
    ) -> Result<KeyframeMeasures> {
        let single = single_frame_points(seq, kf, &config.split)?;
        let labels = Labels3d::Voxels {
            grid: &label.grid,
            semantics: &label.semantics,
        };
        Ok(KeyframeMeasures {
            cameras: keyframe_consistency(seq, kf, taxonomy, labels, &single)?,
            label_free: label_free_measures(
                taxonomy,
                (seq, evidence),
                kf,
                config,
                (label, &single),
            )?,
        })
    }

    /// The consistency over every camera.
    pub fn consistency(&self, num_classes: usize) -> ConfusionMatrix {
        let mut all = ConfusionMatrix::new(num_classes);
        for cam in &self.cameras {
            all.merge(&cam.hist);
        }
        all
    }
}
