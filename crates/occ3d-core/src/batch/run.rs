//! Generating one scene of a run: fingerprint its inputs, keep its labels when the record beside
//! them says they were made from the same inputs, otherwise run the pipeline over its keyframes
//! (in parallel; the output does not depend on the thread count), write each label atomically
//! and finally the scene's record. A keyframe that fails is recorded with its token and the
//! others still complete; a scene that cannot be read is recorded as failed as a whole.

use std::path::{Path, PathBuf};
use std::time::Instant;

use rayon::prelude::*;

use super::fingerprint::scene_fingerprint;
use super::scene_record::{Failure, SceneRecord};
use crate::datasets::source::SceneSource;
use crate::error::{Error, Result};
use crate::io::save_label;
use crate::pipeline::output::scene_infos;
use crate::pipeline::{PipelineConfig, Timings, generate_keyframe, prepare};
use crate::release::layout::ReleaseLayout;
use crate::scene::Sequence;
use crate::visibility::CameraCaster;

/// What every scene of a run shares.
pub struct RunSettings<'a> {
    /// The dataset.
    pub dataset: &'a dyn SceneSource,
    /// The release root written to.
    pub out: &'a Path,
    /// The pipeline configuration.
    pub config: &'a PipelineConfig,
    /// Every scene of the run, in order, all shards together.
    pub plan: &'a [String],
    /// The dataroot as recorded (relative to `out` where possible).
    pub source: PathBuf,
    /// The table folder, when one was named.
    pub version: Option<String>,
    /// Regenerate even where the record says the labels are current.
    pub force: bool,
    /// Per-stage timings, summed.
    pub timings: &'a Timings,
    /// Who casts the camera rays (the CPU, or a GPU pass giving the same voxels).
    pub cameras_cast_by: &'a dyn CameraCaster,
}

/// What a scene's run reports as it goes.
pub enum Progress<'a> {
    /// A note of the reader about gaps in the data.
    Note(&'a str),
    /// The keyframes are about to run (after the per-scene stages).
    Started { keyframes: usize },
    /// Keyframe `token` finished, written or failed.
    Keyframe { token: &'a str, ok: bool },
}

/// How a scene's run ended.
pub struct SceneOutcome {
    /// The record now on disk.
    pub record: SceneRecord,
    /// Whether the labels on disk were kept.
    pub skipped: bool,
    /// Wall-clock seconds.
    pub seconds: f64,
}

/// Runs scene `name`. Errors are those of writing the record; the scene's own failures are in
/// the record.
pub fn run_scene(
    s: &RunSettings<'_>,
    name: &str,
    progress: &(dyn Fn(Progress<'_>) + Sync),
) -> Result<SceneOutcome> {
    let start = Instant::now();
    let mut record = SceneRecord {
        scene: name.to_string(),
        plan: s.plan.to_vec(),
        source: s.source.clone(),
        version: s.version.clone(),
        config: s.config.clone(),
        fingerprint: String::new(),
        frames: Default::default(),
        keyframes: Default::default(),
        failures: Vec::new(),
    };
    let prepared = s.dataset.sequence(name).and_then(|seq| {
        let fingerprint = scene_fingerprint(&seq, s.dataset.root(), s.config)?;
        Ok((seq, fingerprint))
    });
    let (seq, fingerprint) = match prepared {
        Ok(p) => p,
        Err(e) => {
            record.failures.push(scene_failure(name, &e));
            SceneRecord::invalidate(s.out, name)?;
            record.save(s.out)?;
            return Ok(outcome(record, false, start));
        }
    };
    for note in &seq.notes {
        progress(Progress::Note(note));
    }
    record.fingerprint = fingerprint;
    if !s.force
        && let Some(old) = SceneRecord::find(s.out, name)?
        && old.still_holds(&record.fingerprint, s.out)
    {
        // Same labels; the plan or source may have changed, so the record is written again.
        record.frames = old.frames;
        record.keyframes = old.keyframes;
        record.save(s.out)?;
        return Ok(outcome(record, true, start));
    }
    SceneRecord::invalidate(s.out, name)?;
    remove_stale_temporaries(s.out, name)?;
    record.frames = scene_infos(&seq, s.out);
    generate_scene(s, &seq, &mut record, progress);
    record.save(s.out)?;
    Ok(outcome(record, false, start))
}

/// Removes what atomic writes of a killed earlier run left in the scene's label folders: files
/// named `.<file>.tmp-<pid>` (see `io::npz::write_atomic`). Nothing else is touched.
fn remove_stale_temporaries(out: &Path, scene: &str) -> Result<()> {
    let dir = ReleaseLayout::of(out).scene_labels(scene);
    let Ok(keyframes) = std::fs::read_dir(&dir) else {
        return Ok(());
    };
    for keyframe in keyframes.flatten() {
        let Ok(files) = std::fs::read_dir(keyframe.path()) else {
            continue;
        };
        for file in files.flatten() {
            let name = file.file_name();
            let name = name.to_string_lossy();
            if name.starts_with('.') && name.contains(".tmp-") {
                let path = file.path();
                std::fs::remove_file(&path).map_err(|e| Error::io(&path, e))?;
            }
        }
    }
    Ok(())
}

fn scene_failure(scene: &str, e: &Error) -> Failure {
    Failure {
        scene: scene.to_string(),
        keyframe: None,
        error: e.to_string(),
    }
}

fn outcome(record: SceneRecord, skipped: bool, start: Instant) -> SceneOutcome {
    SceneOutcome {
        record,
        skipped,
        seconds: start.elapsed().as_secs_f64(),
    }
}

/// Runs the pipeline over every keyframe of `seq`, writing labels and filling `record`.
fn generate_scene(
    s: &RunSettings<'_>,
    seq: &Sequence,
    record: &mut SceneRecord,
    progress: &(dyn Fn(Progress<'_>) + Sync),
) {
    let name = &seq.name;
    let prep = match prepare(seq, s.config, s.timings) {
        Ok(p) => p,
        Err(e) => {
            record.failures.push(scene_failure(name, &e));
            return;
        }
    };
    for (sweep, e) in seq.sweeps.iter().zip(&prep.stages.split.sweeps) {
        if let Err(e) = e {
            let note = format!(
                "sweep {}: {e}; left out of every aggregation window",
                sweep.token
            );
            progress(Progress::Note(&note));
        }
    }
    progress(Progress::Started {
        keyframes: seq.keyframes.len(),
    });
    let results: Vec<_> = (0..seq.keyframes.len())
        .into_par_iter()
        .map(|kf| {
            let token = &seq.keyframes[kf].token;
            let result = generate_keyframe(&prep, kf, s.config, s.timings, s.cameras_cast_by)
                .and_then(|r| {
                    let path = ReleaseLayout::of(s.out).label(name, token);
                    let dir = path.parent().expect("gts/<scene>/<token>");
                    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
                    s.timings.time("write", || save_label(&path, &r.label))?;
                    Ok(r.stats)
                });
            progress(Progress::Keyframe {
                token,
                ok: result.is_ok(),
            });
            (token.clone(), result)
        })
        .collect();
    for (token, result) in results {
        match result {
            Ok(stats) => {
                record.keyframes.insert(token, stats);
            }
            Err(e) => record.failures.push(Failure {
                scene: name.clone(),
                keyframe: Some(token),
                error: e.to_string(),
            }),
        }
    }
}
