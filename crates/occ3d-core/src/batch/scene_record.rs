//! `scenes/<scene>.json`: what one finished scene contributes to the release index — its
//! `annotations.json` entries and per-keyframe statistics — with the run's scene list and
//! configuration (which [`merge`](super::merge) checks agree across shards) and the fingerprint
//! of its inputs (which a rerun compares to skip it). A record is removed before its scene's
//! labels are rewritten and written, atomically, after they all are: a record on disk always
//! describes the labels beside it, so a task killed in the middle leaves that scene to be redone.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::io::npz::write_atomic;
use crate::pipeline::{KeyframeStats, PipelineConfig};
use crate::release::FrameRecord;
use crate::release::layout::ReleaseLayout;

/// One scene's record.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SceneRecord {
    /// Scene name.
    pub scene: String,
    /// Every scene of the run, in order (all shards together).
    pub plan: Vec<String>,
    /// The dataroot, as `generation.json` records it.
    pub source: PathBuf,
    /// The table folder, when one was named.
    pub version: Option<String>,
    /// The configuration used.
    pub config: PipelineConfig,
    /// [`scene_fingerprint`](super::fingerprint::scene_fingerprint) of the inputs.
    pub fingerprint: String,
    /// The scene's `annotations.json` entries, by sample token.
    pub frames: BTreeMap<String, FrameRecord>,
    /// What each stage did on each keyframe written, by sample token.
    pub keyframes: BTreeMap<String, KeyframeStats>,
    /// What failed: keyframes, or the whole scene.
    pub failures: Vec<Failure>,
}

/// A keyframe, or a whole scene (`keyframe: None`), that failed.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Failure {
    /// Scene name.
    pub scene: String,
    /// Sample token of the keyframe; `None` when the scene could not be read or prepared.
    pub keyframe: Option<String>,
    /// The error, one line.
    pub error: String,
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.keyframe {
            Some(token) => write!(f, "scene {} keyframe {token}: {}", self.scene, self.error),
            None => write!(f, "scene {}: {}", self.scene, self.error),
        }
    }
}

/// `<out>/scenes/<scene>.json`; refuses names that are not a single path component.
pub fn record_path(out: &Path, scene: &str) -> Result<PathBuf> {
    let plain = !scene.is_empty()
        && !scene.starts_with('.')
        && !scene.contains(['/', '\\'])
        && Path::new(scene).file_name().is_some_and(|n| n == scene);
    if !plain {
        return Err(Error::Invalid(format!(
            "scene name {scene:?} cannot name a folder of the release"
        )));
    }
    Ok(ReleaseLayout::of(out)
        .scene_records()
        .join(format!("{scene}.json")))
}

impl SceneRecord {
    /// Reads `path`.
    pub fn load(path: &Path) -> Result<SceneRecord> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        serde_json::from_str(&text).map_err(|e| Error::bad_file(path, e.to_string()))
    }

    /// The record of `scene` under `out`, if one exists and reads.
    pub fn find(out: &Path, scene: &str) -> Result<Option<SceneRecord>> {
        let path = record_path(out, scene)?;
        Ok(path
            .is_file()
            .then(|| SceneRecord::load(&path).ok())
            .flatten())
    }

    /// Writes the record atomically.
    pub fn save(&self, out: &Path) -> Result<()> {
        let path = record_path(out, &self.scene)?;
        let dir = path.parent().expect("scenes/");
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        let json = serde_json::to_string_pretty(self).expect("serialisable record");
        write_atomic(&path, json.as_bytes())
    }

    /// Removes the record of `scene`, if any, before its labels are rewritten.
    pub fn invalidate(out: &Path, scene: &str) -> Result<()> {
        let path = record_path(out, scene)?;
        match std::fs::remove_file(&path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(Error::io(&path, e)),
            _ => Ok(()),
        }
    }

    /// Whether these labels may be kept for inputs with `fingerprint`: the same fingerprint, no
    /// failures, and every keyframe's label file still there.
    pub fn still_holds(&self, fingerprint: &str, out: &Path) -> bool {
        self.fingerprint == fingerprint
            && self.failures.is_empty()
            && self.frames.len() == self.keyframes.len()
            && self
                .keyframes
                .keys()
                .all(|token| ReleaseLayout::of(out).label(&self.scene, token).is_file())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(token: &str) -> FrameRecord {
        FrameRecord {
            timestamp: 0,
            ego_pose: crate::release::PoseRecord {
                translation: [0.0; 3],
                rotation: [1.0, 0.0, 0.0, 0.0],
            },
            gt_path: crate::release::layout::recorded_label_path("s", token),
            prev: String::new(),
            next: String::new(),
            camera_sensor: Default::default(),
            lidar_extrinsic: None,
        }
    }

    fn record(scene: &str, tokens: &[&str]) -> SceneRecord {
        let frames = tokens.iter().map(|t| (t.to_string(), frame(t)));
        let stats = tokens
            .iter()
            .map(|t| (t.to_string(), KeyframeStats::default()));
        SceneRecord {
            scene: scene.into(),
            plan: vec![scene.into()],
            source: "..".into(),
            version: None,
            config: PipelineConfig::default(),
            fingerprint: "f".into(),
            frames: frames.collect(),
            keyframes: stats.collect(),
            failures: Vec::new(),
        }
    }

    #[test]
    fn scene_names_that_would_leave_the_records_folder_are_refused() {
        let out = Path::new("/o");
        assert_eq!(
            record_path(out, "scene-0061").unwrap(),
            Path::new("/o/scenes/scene-0061.json")
        );
        for bad in ["", "..", ".hidden", "a/b", "a\\b", "/abs"] {
            assert!(record_path(out, bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn a_record_holds_only_with_its_fingerprint_no_failures_and_every_label_present() {
        let dir = tempfile::tempdir().unwrap();
        let r = record("s", &["a", "b"]);
        let write = |token: &str| {
            let p = ReleaseLayout::of(dir.path()).label("s", token);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(p, b"x").unwrap();
        };
        write("a");
        assert!(!r.still_holds("f", dir.path()), "label b is missing");
        write("b");
        assert!(r.still_holds("f", dir.path()));
        assert!(!r.still_holds("g", dir.path()), "other inputs");
        let mut failed = r.clone();
        failed.failures.push(Failure {
            scene: "s".into(),
            keyframe: Some("c".into()),
            error: "broken".into(),
        });
        assert!(!failed.still_holds("f", dir.path()));
        assert_eq!(failed.failures[0].to_string(), "scene s keyframe c: broken");
    }

    #[test]
    fn records_round_trip_and_invalidate_removes_them() {
        let dir = tempfile::tempdir().unwrap();
        let r = record("s", &["a"]);
        r.save(dir.path()).unwrap();
        assert_eq!(SceneRecord::find(dir.path(), "s").unwrap(), Some(r));
        SceneRecord::invalidate(dir.path(), "s").unwrap();
        SceneRecord::invalidate(dir.path(), "s").unwrap();
        assert_eq!(SceneRecord::find(dir.path(), "s").unwrap(), None);
    }
}
