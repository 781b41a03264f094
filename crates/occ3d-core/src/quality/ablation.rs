//! The stage ablation of the paper's Table 2 on one scene: single-frame points, + multi-frame
//! aggregation, + voxelisation, + mesh and ground (each as the base configuration has it; the
//! mesh is off by default), + image-guided refinement, so the last row is the base
//! configuration. Each row is scored by 3D-2D consistency (points are splatted, voxels
//! ray-traversed) and, where exact truth exists and the row is a voxel grid, by its mIoU against
//! the truth.

use std::path::Path;

use super::consistency::Labels3d;
use super::truth::TruthQuality;
use super::{keyframe_consistency, single_frame_points};
use crate::error::Result;
use crate::io::load_label;
use crate::metrics::ConfusionMatrix;
use crate::pipeline::{PipelineConfig, Timings, generate_keyframe, prepare};
use crate::release::truth_label_path;
use crate::scene::Sequence;
use crate::taxonomy::Taxonomy;
use crate::visibility::CpuCameraCaster;

/// One row of the ablation.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct AblationRow {
    /// Stage name.
    pub stage: String,
    /// 3D-2D consistency summed over keyframes and cameras.
    pub consistency: ConfusionMatrix,
    /// Against exact truth (voxel rows of scenes with truth).
    pub truth: Option<TruthQuality>,
}

/// The configurations of the rows: `(name, config, scored as points)`. They differ only in the
/// per-keyframe stages, so one `prepare` serves them all.
fn variants(base: &PipelineConfig) -> Vec<(&'static str, PipelineConfig, bool)> {
    let mut sfp = base.clone();
    sfp.aggregation.enabled = false;
    sfp.mesh.enabled = false;
    sfp.ground.enabled = false;
    sfp.refine.enabled = false;
    let mut mfp = sfp.clone();
    mfp.aggregation.enabled = true;
    let mut mesh = mfp.clone();
    mesh.mesh.enabled = base.mesh.enabled;
    mesh.ground.enabled = base.ground.enabled;
    let mut igr = mesh.clone();
    igr.refine.enabled = base.refine.enabled;
    let densify = match (base.mesh.enabled, base.ground.enabled) {
        (true, true) => "+ mesh and ground",
        (true, false) => "+ mesh",
        (false, true) => "+ ground (mesh off)",
        (false, false) => "+ nothing (mesh and ground off)",
    };
    vec![
        ("single-frame points", sfp, true),
        ("+ multi-frame", mfp.clone(), true),
        ("+ voxelisation", mfp, false),
        (densify, mesh, false),
        ("+ image-guided refinement", igr, false),
    ]
}

/// Runs every row over every keyframe of `seq`; the exact truth, when scored, is the one
/// `synth` wrote beside the scene at `scene_root`.
pub fn ablate(
    seq: &Sequence,
    base: &PipelineConfig,
    taxonomy: &Taxonomy,
    scene_root: Option<&Path>,
    progress: &dyn Fn(&str),
) -> Result<Vec<AblationRow>> {
    let n = taxonomy.num_classes();
    let timings = Timings::default();
    let mut rows = Vec::new();
    // The rows differ only in per-keyframe stages: the sequence is split once.
    let prep = prepare(seq, base, &timings)?;
    for (name, config, as_points) in variants(base) {
        progress(name);
        let mut row = AblationRow {
            stage: name.to_string(),
            consistency: ConfusionMatrix::new(n),
            truth: None,
        };
        for kf in 0..seq.keyframes.len() {
            let result = generate_keyframe(&prep, kf, &config, &timings, &CpuCameraCaster)?;
            let single = single_frame_points(seq, kf, &config.split)?;
            let labels = if as_points {
                Labels3d::Points {
                    points: &result.cloud.points,
                    labels: &result.cloud.labels,
                }
            } else {
                Labels3d::Voxels {
                    grid: &result.label.grid,
                    semantics: &result.label.semantics,
                }
            };
            for cam in keyframe_consistency(seq, kf, taxonomy, labels, &single)? {
                row.consistency.merge(&cam.hist);
            }
            let token = &seq.keyframes[kf].token;
            let truth_path = scene_root
                .map(|r| truth_label_path(r, &seq.name, token, base.grid.spec()?.dims))
                .transpose()?
                .flatten();
            if let (Some(path), false) = (truth_path, as_points) {
                let truth = load_label(&path)?;
                row.truth
                    .get_or_insert_with(|| TruthQuality::new(n))
                    .add(&result.label, &truth)?;
            }
        }
        rows.push(row);
    }
    Ok(rows)
}

fn pct(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{:.2}", v * 100.0))
}

/// The rows as a Markdown table: per class present in the 2D masks, consistency IoU / recall /
/// precision (percent); then consistency mIoU and the truth figures.
pub fn markdown(rows: &[AblationRow], taxonomy: &Taxonomy) -> String {
    let free = taxonomy.free_id() as usize;
    let classes: Vec<usize> = (0..free)
        .filter(|&c| {
            rows.iter()
                .any(|r| (0..=free).map(|p| r.consistency.get(c, p)).sum::<u64>() > 0)
        })
        .collect();
    let mut out = String::from("| stage |");
    for &c in &classes {
        out += &format!(" {} |", taxonomy.name(c as u8));
    }
    out += " mIoU | truth mIoU (camera mask) | truth mIoU (all) | geometric IoU (camera mask) | geometric IoU (all) |\n|---|";
    out += &"---|".repeat(classes.len() + 5);
    out += "\n";
    for r in rows {
        let (iou, rec, prec) = (
            r.consistency.iou(),
            r.consistency.recall(),
            r.consistency.precision(),
        );
        out += &format!("| {} |", r.stage);
        for &c in &classes {
            out += &format!(" {} / {} / {} |", pct(iou[c]), pct(rec[c]), pct(prec[c]));
        }
        let miou = r.consistency.miou().map(|m| m / 100.0);
        let (masked, all, (geo_all, geo_masked)) = match &r.truth {
            Some(t) => (
                t.in_camera_mask.miou().map(|m| m / 100.0),
                t.overall.miou().map(|m| m / 100.0),
                t.geometric_iou(),
            ),
            None => (None, None, (None, None)),
        };
        out += &format!(
            " {} | {} | {} | {} | {} |\n",
            pct(miou),
            pct(masked),
            pct(all),
            pct(geo_masked),
            pct(geo_all)
        );
    }
    out
}
