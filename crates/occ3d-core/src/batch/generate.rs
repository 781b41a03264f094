//! One `generate` run, for the command line and the Python package alike: open the dataset,
//! resolve the configuration and the scenes, take this task's shard, generate each scene
//! ([`run_scene`]) and, for a whole run, merge the release index. What happens along the way is
//! told as [`RunEvent`]s, the same objects `generate --json` prints one per line.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use super::merge::{MergeSummary, merge};
use super::run::{Progress, RunSettings, SceneOutcome, run_scene};
use super::scene_record::Failure;
use super::shard::Shard;
use crate::datasets::source::open_scenes;
use crate::error::{Error, Result};
use crate::pipeline::output::relative;
use crate::pipeline::{KeyframeStats, PipelineConfig, Timings};
use crate::visibility::CameraCaster;

/// What to generate.
pub struct GenerateRequest<'a> {
    /// The nuScenes dataroot or Waymo segment(s).
    pub root: &'a Path,
    /// The release root written to.
    pub out: &'a Path,
    /// The table folder, when the root holds several.
    pub version: Option<String>,
    /// The configuration as text and the name it goes by (`.toml` for TOML, JSON otherwise);
    /// the flavour's defaults without one.
    pub config: Option<(PathBuf, String)>,
    /// Scenes to generate; every scene when empty.
    pub scenes: Vec<String>,
    /// This task's share, and where it was read from.
    pub shard: (Shard, &'static str),
    /// Regenerate scenes whose record says their labels are current.
    pub force: bool,
    /// Write flow labels whatever the configuration says (`flow.enabled`).
    pub flow: bool,
    /// Who casts the camera rays.
    pub cameras_cast_by: &'a dyn CameraCaster,
    /// Per-stage timings, summed.
    pub timings: &'a Timings,
}

/// What a run tells as it goes (`generate --json` prints these, one per line).
#[derive(Clone, Debug, serde::Serialize)]
#[serde(tag = "event", rename_all = "lowercase")]
pub enum RunEvent<'a> {
    /// A warning of the dataset reader about the whole root.
    Warning {
        /// The warning.
        warning: &'a str,
    },
    /// Which scenes this task takes, when it is one shard of several.
    Shard {
        /// `I/N`.
        shard: String,
        /// Where the shard came from (`--shard`, a scheduler variable).
        source: &'static str,
        /// This task's scenes.
        scenes: Vec<&'a str>,
        /// Scenes of the whole run.
        of: usize,
    },
    /// A scene's inputs are being read and its per-scene stages run.
    Reading {
        /// The scene.
        scene: &'a str,
    },
    /// A reader's note about gaps in a scene's data.
    Note {
        /// The scene.
        scene: &'a str,
        /// The note.
        note: &'a str,
    },
    /// A scene is read and its keyframes are about to run.
    Scene {
        /// The scene.
        scene: &'a str,
        /// `started` here, else how it ended: `generated`, `unchanged, kept`, `failed`,
        /// `failed in part`.
        status: &'static str,
        /// Keyframes to run, or written.
        keyframes: usize,
        /// Failures, once ended.
        #[serde(skip_serializing_if = "Option::is_none")]
        failures: Option<usize>,
        /// Seconds, once ended.
        #[serde(skip_serializing_if = "Option::is_none")]
        seconds: Option<f64>,
    },
    /// A keyframe finished, written or failed.
    Keyframe {
        /// The scene.
        scene: &'a str,
        /// Its sample token.
        token: &'a str,
        /// Whether it was written.
        ok: bool,
        /// Keyframes of the scene done so far.
        done: usize,
        /// Keyframes of the scene in all.
        total: usize,
    },
}

/// The run's totals.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct Totals {
    /// Scenes generated.
    pub scenes_generated: usize,
    /// Scenes kept because their labels were current.
    pub scenes_skipped: usize,
    /// Scenes that failed as a whole.
    pub scenes_failed: usize,
    /// Keyframes written.
    pub keyframes_written: usize,
    /// Keyframes kept.
    pub keyframes_kept: usize,
    /// Failed keyframes and scenes.
    pub failures: usize,
    /// Seconds spent generating (kept scenes not counted).
    pub generating_seconds: f64,
}

impl Totals {
    fn add(&mut self, o: &SceneOutcome) {
        let written = o.record.keyframes.len();
        if o.skipped {
            self.scenes_skipped += 1;
            self.keyframes_kept += written;
            return;
        }
        if written == 0 && !o.record.failures.is_empty() {
            self.scenes_failed += 1;
        } else {
            self.scenes_generated += 1;
        }
        self.keyframes_written += written;
        self.failures += o.record.failures.len();
        self.generating_seconds += o.seconds;
    }

    /// Seconds per written keyframe.
    pub fn seconds_per_keyframe(&self) -> f64 {
        self.generating_seconds / self.keyframes_written.max(1) as f64
    }
}

/// How a run ended.
#[derive(Clone, Debug, serde::Serialize)]
pub struct GenerateSummary {
    /// Totals over this task's scenes.
    pub totals: Totals,
    /// Wall-clock seconds of the whole run.
    pub seconds: f64,
    /// The merged index, for a whole run (a shard leaves merging to `merge`).
    pub merged: Option<MergeSummary>,
    /// This task's shard.
    pub shard: String,
    /// The pipeline's counts summed over the written keyframes.
    pub stats: KeyframeStats,
    /// Failed keyframes and scenes.
    pub failures: Vec<Failure>,
    /// The configuration the run used.
    pub config: PipelineConfig,
}

/// Runs `request`, telling each event to `on_event`. Errors are those that stop the whole run
/// (an unreadable dataset or configuration, an unknown scene, a record that cannot be written);
/// a scene's or keyframe's own failures are in the summary.
pub fn generate(
    request: &GenerateRequest<'_>,
    on_event: &(dyn Fn(&RunEvent<'_>) + Sync),
) -> Result<GenerateSummary> {
    let start = Instant::now();
    let (shard, shard_source) = request.shard;
    let ds = open_scenes(request.root, request.version.as_deref())?;
    for warning in ds.warnings() {
        on_event(&RunEvent::Warning { warning: &warning });
    }
    let mut config = match &request.config {
        Some((name, text)) => PipelineConfig::parse_for(name, text, ds.flavour())?,
        None => PipelineConfig::for_flavour(ds.flavour()),
    };
    config.flow.enabled |= request.flow;
    config.validate()?;
    let known = ds.scene_names();
    let plan: Vec<String> = if request.scenes.is_empty() {
        known.clone()
    } else {
        request.scenes.clone()
    };
    if let Some(unknown) = plan.iter().find(|s| !known.contains(s)) {
        return Err(Error::Invalid(format!(
            "scene {unknown}: no such scene in {} (it has {})",
            request.root.display(),
            known.join(", ")
        )));
    }
    let mine = shard.take(&plan);
    if !shard.is_whole() {
        on_event(&RunEvent::Shard {
            shard: shard.to_string(),
            source: shard_source,
            scenes: mine.iter().map(|s| s.as_str()).collect(),
            of: plan.len(),
        });
    }
    let settings = RunSettings {
        dataset: ds.as_ref(),
        out: request.out,
        config: &config,
        plan: &plan,
        source: relative(request.root, request.out),
        version: request.version.clone(),
        force: request.force,
        timings: request.timings,
        cameras_cast_by: request.cameras_cast_by,
    };
    let mut totals = Totals::default();
    let mut stats = KeyframeStats::default();
    let mut failures = Vec::new();
    for name in mine {
        let outcome = run_one(&settings, name, on_event)?;
        totals.add(&outcome);
        outcome.record.keyframes.values().for_each(|s| stats.add(s));
        failures.extend(outcome.record.failures);
    }
    let merged = if shard.is_whole() {
        Some(merge(request.out)?)
    } else {
        None
    };
    Ok(GenerateSummary {
        totals,
        seconds: start.elapsed().as_secs_f64(),
        merged,
        shard: shard.to_string(),
        stats,
        failures,
        config,
    })
}

/// Runs one scene, telling its start, keyframes and end.
fn run_one(
    settings: &RunSettings<'_>,
    scene: &str,
    on_event: &(dyn Fn(&RunEvent<'_>) + Sync),
) -> Result<SceneOutcome> {
    on_event(&RunEvent::Reading { scene });
    let total = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let outcome = run_scene(settings, scene, &|p| match p {
        Progress::Note(note) => on_event(&RunEvent::Note { scene, note }),
        Progress::Started { keyframes } => {
            total.store(keyframes, Ordering::Relaxed);
            on_event(&RunEvent::Scene {
                scene,
                status: "started",
                keyframes,
                failures: None,
                seconds: None,
            });
        }
        Progress::Keyframe { token, ok } => on_event(&RunEvent::Keyframe {
            scene,
            token,
            ok,
            done: done.fetch_add(1, Ordering::Relaxed) + 1,
            total: total.load(Ordering::Relaxed),
        }),
    })?;
    let status = match (outcome.skipped, outcome.record.failures.is_empty()) {
        (true, _) => "unchanged, kept",
        (false, true) => "generated",
        (false, false) if outcome.record.keyframes.is_empty() => "failed",
        (false, false) => "failed in part",
    };
    on_event(&RunEvent::Scene {
        scene,
        status,
        keyframes: outcome.record.keyframes.len(),
        failures: Some(outcome.record.failures.len()),
        seconds: Some(outcome.seconds),
    });
    Ok(outcome)
}
