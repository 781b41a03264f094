//! The label-free measures of one keyframe, gathered from its scene: held-out LiDAR agreement
//! ([`super::lidar_agreement`]) and the dynamic trail rate ([`super::trails`]).
//!
//! Held-out returns are the LiDAR returns the label was not built from, as the pipeline
//! configuration that generated it says: the keyframe's own sweep when
//! `aggregation.hold_out_keyframe` is set (every return, movers included: they stand where the
//! label has them), and the static points of the nearest [`HELD_OUT_SWEEPS_EACH_SIDE`] sweeps on
//! each side outside the aggregation window (placed with their recorded poses).

use glam::Vec3;

use super::lidar_agreement::{LidarAgreement, lidar_agreement, rays_from};
use super::trails::{TrailCounts, swept_boxes, trail_counts};
use crate::error::{Error, Result};
use crate::label::OccLabel;
use crate::pipeline::config::PipelineConfig;
use crate::pipeline::split::{PlacedBox, SplitScene, split_sequence};
use crate::scene::Sequence;
use crate::taxonomy::Taxonomy;

/// How many sweeps beyond each end of the aggregation window are cast as held-out returns.
pub const HELD_OUT_SWEEPS_EACH_SIDE: usize = 2;

/// How often a mover's track is sampled for the trail rate, microseconds.
pub const TRAIL_STEP_US: u64 = 100_000;

/// What the measures need of a scene, computed once for all its keyframes.
pub struct SceneEvidence {
    split: SplitScene,
    swept: Vec<PlacedBox>,
}

impl SceneEvidence {
    /// Splits the scene's sweeps with the generating configuration and samples its movers.
    pub fn new(seq: &Sequence, config: &PipelineConfig) -> Result<SceneEvidence> {
        let split = split_sequence(seq, &config.split)?;
        let swept = split
            .instances
            .iter()
            .flat_map(|i| swept_boxes(i, TRAIL_STEP_US))
            .collect();
        Ok(SceneEvidence { split, swept })
    }
}

/// The label-free measures of one keyframe.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct LabelFree {
    /// Sweeps whose returns were cast.
    pub held_out_sweeps: usize,
    /// Their agreement with the label.
    pub held_out: LidarAgreement,
    /// The dynamic trail counts.
    pub trails: TrailCounts,
}

/// The measures of keyframe `kf`'s `label`, generated with `config`; `single_frame` is the
/// keyframe's own sweep ([`super::single_frame_points`], which the caller has read already).
pub fn label_free_measures(
    taxonomy: &Taxonomy,
    (seq, evidence): (&Sequence, &SceneEvidence),
    kf: usize,
    config: &PipelineConfig,
    (label, single_frame): (&OccLabel, &[Vec3]),
) -> Result<LabelFree> {
    let rays = held_out_rays(seq, &evidence.split, kf, config, single_frame)?;
    let keyframe = &seq.keyframes[kf];
    let ego = seq.sweeps[keyframe.lidar].ego_to_global;
    let now: Vec<PlacedBox> = keyframe.boxes.iter().map(PlacedBox::from_box).collect();
    Ok(LabelFree {
        held_out_sweeps: rays.len(),
        held_out: rays.iter().fold(LidarAgreement::default(), |mut acc, r| {
            acc.merge(&lidar_agreement(label, taxonomy.free_id(), r));
            acc
        }),
        trails: trail_counts(taxonomy, label, &ego, &evidence.swept, &now),
    })
}

/// The held-out rays of keyframe `kf` in its ego frame, one list per held-out sweep.
fn held_out_rays(
    seq: &Sequence,
    split: &SplitScene,
    kf: usize,
    config: &PipelineConfig,
    single_frame: &[Vec3],
) -> Result<Vec<Vec<(Vec3, Vec3)>>> {
    let own = seq.keyframes[kf].lidar;
    let aggregation = &config.aggregation;
    let mut out = Vec::new();
    if aggregation.enabled && aggregation.hold_out_keyframe {
        let origin = seq.sweeps[own].sensor_to_ego.translation;
        out.push(rays_from(origin, single_frame));
    }
    let w = if aggregation.enabled {
        aggregation.static_window_sweeps
    } else {
        0
    };
    let to_ego = seq.sweeps[own]
        .ego_to_global
        .inverse()
        .compose(&split.scene_to_global());
    let at = |p: Vec3| to_ego.transform_point(p.as_dvec3()).as_vec3();
    let outside = (1..=HELD_OUT_SWEEPS_EACH_SIDE)
        .flat_map(|d| [own.checked_sub(w + d), Some(own + w + d)])
        .flatten()
        .filter(|&s| s < split.sweeps.len());
    for s in outside {
        let sweep = split.sweeps[s]
            .as_ref()
            .map_err(|e| Error::Invalid(e.clone()))?;
        out.push(
            sweep
                .static_points
                .iter()
                .enumerate()
                .map(|(i, &p)| (at(sweep.static_origin(i)), at(p)))
                .collect(),
        );
    }
    Ok(out)
}
