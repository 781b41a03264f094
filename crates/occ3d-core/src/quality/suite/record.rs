//! `scenes/<name>/record.json` of a suite run: what one scene scored — its truth counts (camera
//! mask, whole grid, distance bands, geometry), each keyframe's truth mIoU with the label-free
//! measures of `check`, and the seconds each step took — with the fingerprint a rerun compares
//! to keep it. Written atomically once the scene is scored, so a record on disk is always whole.

use std::collections::BTreeMap;
use std::path::Path;

use super::spec::SuiteScene;
use crate::error::{Error, Result};
use crate::io::npz::write_atomic;
use crate::quality::check::{CheckReport, MEASURES};
use crate::quality::truth::TruthQuality;
use crate::taxonomy::Taxonomy;

/// One keyframe's scores.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct KeyframeScore {
    /// Sample token.
    pub token: String,
    /// Truth mIoU inside the truth's camera mask.
    pub truth_miou: Option<f64>,
    /// Each label-free measure of `check` (`quality::check::MEASURES`) by name, oriented so that
    /// higher is better; `None` where the keyframe has none (no held-out returns, no previous
    /// keyframe).
    pub measures: BTreeMap<String, Option<f64>>,
}

/// Wall-clock seconds of a scene's steps.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StepSeconds {
    /// Writing the synthetic scene.
    pub synth: f64,
    /// Generating its labels.
    pub generate: f64,
    /// Scoring them.
    pub check: f64,
}

impl StepSeconds {
    /// All three steps.
    pub fn total(&self) -> f64 {
        self.synth + self.generate + self.check
    }
}

/// One scored scene.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SceneResult {
    /// The scene as the suite defines it.
    pub scene: SuiteScene,
    /// What the result was computed from (`SuiteRun::fingerprint`).
    pub fingerprint: String,
    /// The names of the scored classes, by id (the truth counts' rows but free).
    pub classes: Vec<String>,
    /// Truth counts summed over the scene's keyframes.
    pub truth: TruthQuality,
    /// Per keyframe, in scene order.
    pub keyframes: Vec<KeyframeScore>,
    /// Seconds per step.
    pub seconds: StepSeconds,
}

impl SceneResult {
    /// The result of a scene from `check`'s report over its generated root; refused when the
    /// scene has no truth (a suite scene always has).
    pub fn of_report(
        scene: &SuiteScene,
        fingerprint: String,
        (report, taxonomy): (&CheckReport, &Taxonomy),
        seconds: StepSeconds,
    ) -> Result<SceneResult> {
        let truth = report.truth.clone().ok_or_else(|| {
            Error::Invalid(format!(
                "suite scene {}: no truth to score against",
                scene.name
            ))
        })?;
        let keyframes = report
            .rows
            .iter()
            .map(|row| KeyframeScore {
                token: row.keyframe.clone(),
                truth_miou: row.truth_miou,
                measures: MEASURES
                    .iter()
                    .map(|(name, get)| (name.to_string(), get(row)))
                    .collect(),
            })
            .collect();
        Ok(SceneResult {
            scene: scene.clone(),
            fingerprint,
            classes: (0..taxonomy.num_scored())
                .map(|c| taxonomy.name(c as u8).to_string())
                .collect(),
            truth,
            keyframes,
            seconds,
        })
    }

    /// The scene's truth mIoU inside the camera mask: the official metric over its keyframes.
    pub fn miou(&self) -> Option<f64> {
        self.truth.in_camera_mask.miou()
    }

    /// Writes the record atomically.
    pub fn write(&self, path: &Path) -> Result<()> {
        let json = serde_json::to_string_pretty(self).expect("serialisable");
        write_atomic(path, json.as_bytes())
    }

    /// Reads a record; `None` when there is none yet.
    pub fn read(path: &Path) -> Result<Option<SceneResult>> {
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(Error::io(path, e)),
        };
        let record: SceneResult = serde_json::from_str(&text)
            .map_err(|e| Error::bad_file(path, format!("not a suite scene record: {e}")))?;
        if record.truth.in_camera_mask.num_classes() != record.classes.len() + 1 {
            return Err(Error::bad_file(
                path,
                format!(
                    "{} class names for truth counts of {} classes (free included)",
                    record.classes.len(),
                    record.truth.in_camera_mask.num_classes()
                ),
            ));
        }
        Ok(Some(record))
    }
}
