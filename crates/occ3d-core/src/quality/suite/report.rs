//! The suite's report from its scene records: per condition and split, the mean and worst scene
//! truth mIoU (each scene's the official metric over its keyframes, inside the truth's camera
//! mask), the whole-grid mIoU and the geometric IoU; per class and per distance band the IoU of
//! the condition's keyframes together; and how each label-free measure of `check` ranks the
//! keyframes, and the scenes, by truth (Spearman rho). `merge` builds it from the records of a
//! sharded run, a whole run at its end; both give the same bytes.

use std::path::Path;

use super::record::SceneResult;
use super::run::{RunLayout, SuiteRun};
use super::spec::Split;
use crate::error::{Error, Result};
use crate::metrics::distance_bands::{BANDS, band_name};
use crate::quality::check::MEASURES;
use crate::quality::rank::spearman;
use crate::quality::truth::TruthQuality;

/// One scene's line.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SceneLine {
    /// Scene name.
    pub name: String,
    /// Its condition.
    pub condition: String,
    /// Its split.
    pub split: Split,
    /// Truth mIoU inside the camera mask.
    pub miou: Option<f64>,
    /// Truth mIoU over the whole grid.
    pub miou_overall: Option<f64>,
    /// Geometric IoU inside the camera mask, percent.
    pub geometric_iou: Option<f64>,
    /// Keyframes scored.
    pub keyframes: usize,
    /// Seconds of synth, generation and scoring together.
    pub seconds: f64,
    /// The `synth` options that make it.
    pub synth_args: Vec<String>,
}

/// The scenes of one condition on one side of the split (or, as `all`, every condition's).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Group {
    /// Condition name, or `all`.
    pub condition: String,
    /// The split.
    pub split: Split,
    /// Scenes.
    pub scenes: usize,
    /// Mean of the scenes' truth mIoU.
    pub mean: Option<f64>,
    /// The scene with the lowest truth mIoU and its value.
    pub worst: Option<(String, f64)>,
    /// Mean of the scenes' whole-grid truth mIoU.
    pub mean_overall: Option<f64>,
    /// Mean of the scenes' geometric IoU in the camera mask.
    pub mean_geometric_iou: Option<f64>,
    /// Per class, the IoU of the group's keyframes together (percent; `None` where no voxel of
    /// the class is in truth or label), by the names of `classes`.
    pub class_iou: Vec<Option<f64>>,
    /// The class names of `class_iou`.
    pub classes: Vec<String>,
    /// Per distance band (`metrics::distance_bands::BANDS`), the mIoU of the group's keyframes
    /// together.
    pub band_miou: Vec<Option<f64>>,
    /// Mean seconds per scene.
    pub seconds_per_scene: f64,
}

/// How one measure ranks by truth.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Ranking {
    /// The measure's name.
    pub measure: String,
    /// Keyframes with the measure and a truth mIoU.
    pub keyframes: usize,
    /// Spearman rho over them.
    pub rho_keyframes: Option<f64>,
    /// Scenes with the measure on some keyframe.
    pub scenes: usize,
    /// Spearman rho of the scenes' mean measure against their truth mIoU.
    pub rho_scenes: Option<f64>,
}

/// The whole report.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SuiteReport {
    /// Every scene, in suite order.
    pub scenes: Vec<SceneLine>,
    /// Per condition and split, in suite order.
    pub groups: Vec<Group>,
    /// Per split over every condition (condition `all`).
    pub totals: Vec<Group>,
    /// Per split, each measure's ranking.
    pub ranking: Vec<(Split, Vec<Ranking>)>,
    /// Band names of `Group::band_miou`.
    pub bands: Vec<String>,
}

fn pct(v: Option<f64>) -> Option<f64> {
    v.map(|v| v * 100.0)
}

fn mean(values: impl Iterator<Item = Option<f64>>) -> Option<f64> {
    let v: Vec<f64> = values.flatten().collect();
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

impl SuiteReport {
    /// The report of `results` (in suite order); refused when one condition's scenes score
    /// different classes.
    pub fn of(results: &[SceneResult]) -> Result<SuiteReport> {
        let scenes = results
            .iter()
            .map(|r| SceneLine {
                name: r.scene.name.clone(),
                condition: r.scene.condition.clone(),
                split: r.scene.split,
                miou: r.miou(),
                miou_overall: r.truth.overall.miou(),
                geometric_iou: pct(r.truth.geometric_iou().1),
                keyframes: r.keyframes.len(),
                seconds: r.seconds.total(),
                synth_args: r.scene.synth_args.clone(),
            })
            .collect();
        let mut groups = Vec::new();
        let mut totals = Vec::new();
        let mut ranking = Vec::new();
        for split in [Split::Tune, Split::Test] {
            let of_split: Vec<&SceneResult> =
                results.iter().filter(|r| r.scene.split == split).collect();
            if of_split.is_empty() {
                continue;
            }
            let mut conditions: Vec<&str> = Vec::new();
            for r in &of_split {
                if !conditions.contains(&r.scene.condition.as_str()) {
                    conditions.push(&r.scene.condition);
                }
            }
            for c in conditions {
                let members: Vec<&SceneResult> = of_split
                    .iter()
                    .copied()
                    .filter(|r| r.scene.condition == c)
                    .collect();
                let g = group(c, split, &members);
                if g.classes.is_empty() {
                    return Err(Error::Invalid(format!(
                        "suite scenes of {c} ({split}) score different classes"
                    )));
                }
                groups.push(g);
            }
            // Every condition together: the class and band columns only when all score the
            // same classes (Waymo scenes score Occ3D-Waymo's).
            totals.push(group("all", split, &of_split));
            ranking.push((split, rankings(&of_split)));
        }
        Ok(SuiteReport {
            scenes,
            groups,
            totals,
            ranking,
            bands: BANDS
                .iter()
                .map(|b| format!("{} m", band_name(*b)))
                .collect(),
        })
    }

    /// Reads every record a run folder's `suite.json` plans, refusing a run with scenes not yet
    /// scored or scored for another run (naming them), and writes `report.json` and `report.md`.
    pub fn merge(out: &Path) -> Result<SuiteReport> {
        let layout = RunLayout(out);
        let run = SuiteRun::read(&layout.description())?;
        let mut results = Vec::new();
        let mut missing = Vec::new();
        for scene in &run.scenes {
            match run.current_record(&layout, scene)? {
                Some(r) => results.push(r),
                None => missing.push(scene.name.as_str()),
            }
        }
        if !missing.is_empty() {
            return Err(Error::Invalid(format!(
                "{}: {} of {} scenes have no current record yet ({}); run their shards first",
                out.display(),
                missing.len(),
                run.scenes.len(),
                missing.join(", ")
            )));
        }
        let report = SuiteReport::of(&results)?;
        let json = serde_json::to_string_pretty(&report).expect("serialisable");
        crate::io::npz::write_atomic(&layout.report("json"), json.as_bytes())?;
        crate::io::npz::write_atomic(&layout.report("md"), report.markdown().as_bytes())?;
        Ok(report)
    }
}

/// A group's figures; its class and band columns are empty when its scenes score different
/// classes.
fn group(condition: &str, split: Split, members: &[&SceneResult]) -> Group {
    let first = members[0];
    let summed = members.iter().all(|r| r.classes == first.classes).then(|| {
        let mut truth = TruthQuality::new(first.classes.len() + 1);
        members.iter().for_each(|r| truth.merge(&r.truth));
        truth
    });
    let (classes, class_iou, band_miou) = match &summed {
        Some(t) => (
            first.classes.clone(),
            t.in_camera_mask.iou()[..first.classes.len()]
                .iter()
                .map(|&v| pct(v))
                .collect(),
            t.by_distance_in_camera_mask
                .confusion
                .iter()
                .map(|m| m.miou())
                .collect(),
        ),
        None => (Vec::new(), Vec::new(), vec![None; BANDS.len()]),
    };
    Group {
        condition: condition.to_string(),
        split,
        scenes: members.len(),
        mean: mean(members.iter().map(|r| r.miou())),
        worst: members
            .iter()
            .filter_map(|r| Some((r.scene.name.clone(), r.miou()?)))
            .min_by(|a, b| a.1.total_cmp(&b.1)),
        mean_overall: mean(members.iter().map(|r| r.truth.overall.miou())),
        mean_geometric_iou: mean(members.iter().map(|r| pct(r.truth.geometric_iou().1))),
        classes,
        class_iou,
        band_miou,
        seconds_per_scene: members.iter().map(|r| r.seconds.total()).sum::<f64>()
            / members.len() as f64,
    }
}

fn rankings(members: &[&SceneResult]) -> Vec<Ranking> {
    MEASURES
        .iter()
        .map(|(measure, _)| {
            let value =
                |k: &super::record::KeyframeScore| k.measures.get(*measure).copied().flatten();
            let keyframes: Vec<(f64, f64)> = members
                .iter()
                .flat_map(|r| &r.keyframes)
                .filter_map(|k| Some((value(k)?, k.truth_miou?)))
                .collect();
            let scenes: Vec<(f64, f64)> = members
                .iter()
                .filter_map(|r| Some((mean(r.keyframes.iter().map(value))?, r.miou()?)))
                .collect();
            Ranking {
                measure: measure.to_string(),
                keyframes: keyframes.len(),
                rho_keyframes: spearman(&keyframes),
                scenes: scenes.len(),
                rho_scenes: spearman(&scenes),
            }
        })
        .collect()
}
