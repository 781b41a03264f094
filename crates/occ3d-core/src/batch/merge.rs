//! Merging the scene records of every shard of a run into the release index:
//! `annotations.json` (the scenes in the run's order) and `generation.json`. Refuses records of
//! different runs (another scene list, configuration, dataroot or table folder) and a run with
//! scenes that have no record yet, naming them. N shards and a merge give the files a single run
//! gives, byte for byte (a single run merges its own records the same way).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::scene_record::{Failure, SceneRecord, record_path};
use crate::error::{Error, Result};
use crate::pipeline::output::{GenerationRecord, write_index};
use crate::release::Annotations;
use crate::release::layout::ReleaseLayout;

/// What a merge wrote.
#[derive(Clone, Debug, serde::Serialize)]
pub struct MergeSummary {
    /// Scenes in the run.
    pub scenes: usize,
    /// Keyframes with labels.
    pub keyframes: usize,
    /// Failures the scenes recorded.
    pub failures: Vec<Failure>,
}

/// Merges the records under `<out>/scenes/` and writes the index of `out`.
pub fn merge(out: &Path) -> Result<MergeSummary> {
    let records = read_records(out)?;
    let (first_path, first) = records.first().ok_or_else(|| {
        Error::bad_file(
            ReleaseLayout::of(out).scene_records(),
            "no scene records: run `generate` (every shard) into this root first",
        )
    })?;
    for (path, r) in &records[1..] {
        if let Some(what) = difference(first, r) {
            return Err(Error::bad_file(
                path,
                format!(
                    "made by another run than {} (different {what}); regenerate it or remove it",
                    first_path.display()
                ),
            ));
        }
    }
    let by_scene: BTreeMap<&str, &SceneRecord> =
        records.iter().map(|(_, r)| (r.scene.as_str(), r)).collect();
    let missing: Vec<&str> = first
        .plan
        .iter()
        .map(String::as_str)
        .filter(|s| !by_scene.contains_key(s))
        .collect();
    if !missing.is_empty() {
        return Err(Error::Invalid(format!(
            "{}: {} of {} scenes have no record yet (their shards have not finished): {}",
            out.display(),
            missing.len(),
            first.plan.len(),
            missing.join(", ")
        )));
    }
    let mut annotations = Annotations::default();
    let mut generation = GenerationRecord {
        source: first.source.clone(),
        version: first.version.clone(),
        config: first.config.clone(),
        keyframes: BTreeMap::new(),
    };
    let mut failures = Vec::new();
    for scene in &first.plan {
        let r = by_scene[scene.as_str()];
        failures.extend(r.failures.iter().cloned());
        generation
            .keyframes
            .extend(r.keyframes.iter().map(|(t, s)| (t.clone(), s.clone())));
        if !r.frames.is_empty() {
            annotations.val_split.push(scene.clone());
            annotations
                .scene_infos
                .insert(scene.clone(), r.frames.clone());
        }
    }
    write_index(out, &annotations, &generation)?;
    Ok(MergeSummary {
        scenes: first.plan.len(),
        keyframes: generation.keyframes.len(),
        failures,
    })
}

/// Every record under `<out>/scenes/`, sorted by file name; each must name its own file.
fn read_records(out: &Path) -> Result<Vec<(PathBuf, SceneRecord)>> {
    let dir = ReleaseLayout::of(out).scene_records();
    let entries = match std::fs::read_dir(&dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(Error::io(&dir, e)),
    };
    let mut paths = Vec::new();
    for entry in entries {
        let path = entry.map_err(|e| Error::io(&dir, e))?.path();
        if path.extension().is_some_and(|x| x == "json") {
            paths.push(path);
        }
    }
    paths.sort();
    paths
        .into_iter()
        .map(|path| {
            let record = SceneRecord::load(&path)?;
            if record_path(out, &record.scene)? != path {
                return Err(Error::bad_file(
                    &path,
                    format!("holds the record of scene {}", record.scene),
                ));
            }
            Ok((path, record))
        })
        .collect()
}

/// Which of the run-wide fields two records disagree on.
fn difference(a: &SceneRecord, b: &SceneRecord) -> Option<&'static str> {
    if a.config != b.config {
        Some("pipeline configuration")
    } else if a.plan != b.plan {
        Some("scene list")
    } else if a.source != b.source {
        Some("dataroot")
    } else if a.version != b.version {
        Some("table folder")
    } else {
        None
    }
}
