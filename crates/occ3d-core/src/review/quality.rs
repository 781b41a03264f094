//! The quality measures a generated root's review queue sorts by, from its source scene: the
//! 3D-2D consistency mIoU, the share of held-out LiDAR returns that land in free voxels (the
//! label-free measure that ranked labels most like the truth, docs/PIPELINE.md) and the dynamic
//! trail rate. The same computation as `check` ([`KeyframeMeasures`]).

use std::collections::BTreeMap;

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::io::load_label;
use crate::pipeline::output::open_source;
use crate::quality::keyframe::KeyframeMeasures;
use crate::quality::label_free::SceneEvidence;
use crate::release::GtFrame;

/// A keyframe's quality measures; `None` where a measure has nothing to measure (no 2D masks,
/// no held-out returns, no moving boxes).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct QualityMeasures {
    /// 3D-2D consistency mIoU over the cameras with masks, percent.
    pub consistency_miou: Option<f64>,
    /// Held-out returns whose voxel is free, percent (higher is worse).
    pub returns_in_free: Option<f64>,
    /// Dynamic trail rate, percent (higher is worse).
    pub trail_rate: Option<f64>,
}

/// The measures of `frames[i]` for every `i` in `which`, from the source scene `root`'s
/// `generation.json` records.
pub fn measure_quality(
    root: &std::path::Path,
    frames: &[GtFrame],
    which: &[usize],
) -> Result<BTreeMap<usize, QualityMeasures>> {
    let (ds, record) = open_source(root, None).map_err(|e| {
        Error::Invalid(format!(
            "quality measures need a root written by generate, with its source scene: {e}"
        ))
    })?;
    let taxonomy = ds.flavour().taxonomy();
    let mut by_scene: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
    for &i in which {
        by_scene
            .entry(frames[i].scene.as_str())
            .or_default()
            .push(i);
    }
    let mut out = BTreeMap::new();
    for (scene, indices) in by_scene {
        let seq = ds.sequence(scene)?;
        let evidence = SceneEvidence::new(&seq, &record.config)?;
        let measured: Vec<Result<(usize, QualityMeasures)>> = indices
            .par_iter()
            .map(|&i| {
                let kf = seq
                    .keyframes
                    .iter()
                    .position(|k| k.token == frames[i].token)
                    .ok_or_else(|| {
                        Error::bad_file(
                            &frames[i].path,
                            format!(
                                "keyframe {} is not in the source scene {scene}",
                                frames[i].token
                            ),
                        )
                    })?;
                let label = load_label(&frames[i].path)?;
                let m =
                    KeyframeMeasures::of(taxonomy, (&seq, &evidence), kf, &record.config, &label)?;
                Ok((
                    i,
                    QualityMeasures {
                        consistency_miou: m.consistency(taxonomy.num_classes()).miou(),
                        returns_in_free: m.label_free.held_out.free_rate(),
                        trail_rate: m.label_free.trails.rate(),
                    },
                ))
            })
            .collect();
        for r in measured {
            let (i, q) = r?;
            out.insert(i, q);
        }
    }
    Ok(out)
}
