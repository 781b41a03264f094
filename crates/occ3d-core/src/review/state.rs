//! `review.json` at the root of a release: per keyframe, its review status and a free-text note.
//! Keyed by scene, then sample token, in sorted order and pretty-printed, so the file diffs line
//! by line and two reviewers who worked on different scenes merge without conflicts. Written
//! atomically. A file that names keyframes the root does not hold belongs to another root and is
//! refused.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::io::npz::write_atomic;
use crate::release::GtFrame;
use crate::release::layout::ReleaseLayout;

/// Where a keyframe stands in review.
#[derive(
    Clone,
    Copy,
    Debug,
    Default,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    Hash,
    serde::Serialize,
    serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Nobody has looked at it.
    #[default]
    Unreviewed,
    /// Looked at; the label is right.
    Ok,
    /// Looked at; the label needs fixing.
    NeedsFix,
    /// Was marked as needing a fix, and was fixed.
    Fixed,
}

impl Status {
    /// Every status, in the order they are listed.
    pub const ALL: [Status; 4] = [
        Status::Unreviewed,
        Status::Ok,
        Status::NeedsFix,
        Status::Fixed,
    ];

    /// The name used in the file and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Status::Unreviewed => "unreviewed",
            Status::Ok => "ok",
            Status::NeedsFix => "needs_fix",
            Status::Fixed => "fixed",
        }
    }

    /// Parses [`name`](Self::name).
    pub fn parse(text: &str) -> Result<Status> {
        Status::ALL
            .into_iter()
            .find(|s| s.name() == text)
            .ok_or_else(|| {
                Error::Invalid(format!(
                    "review status {text:?}: expected one of unreviewed, ok, needs_fix, fixed"
                ))
            })
    }

    /// Whether someone has looked at the keyframe.
    pub fn is_reviewed(self) -> bool {
        self != Status::Unreviewed
    }
}

/// One keyframe's review.
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Review {
    pub status: Status,
    /// Free text; empty when none.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub note: String,
}

/// Reviews of a root's keyframes, by scene then token. Keyframes without an entry are
/// unreviewed.
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct ReviewFile {
    /// Format version.
    pub version: u32,
    /// `scenes[scene][token]`.
    pub scenes: BTreeMap<String, BTreeMap<String, Review>>,
}

/// Reviewed of total keyframes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Progress {
    pub reviewed: usize,
    pub total: usize,
}

impl ReviewFile {
    /// `<root>/review.json`.
    pub fn path(root: &Path) -> PathBuf {
        ReleaseLayout::of(root).review()
    }

    /// The reviews of `root`, whose keyframes are `frames`: empty when there is no file yet.
    /// Fails, naming the file, when it does not parse or names a keyframe `frames` lacks.
    pub fn open(root: &Path, frames: &[GtFrame]) -> Result<ReviewFile> {
        let path = ReviewFile::path(root);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(ReviewFile::new()),
            Err(e) => return Err(Error::io(&path, e)),
        };
        let file: ReviewFile =
            serde_json::from_str(&text).map_err(|e| Error::bad_file(&path, e.to_string()))?;
        if file.version != 1 {
            return Err(Error::bad_file(
                &path,
                format!("review file version {} (this build reads 1)", file.version),
            ));
        }
        let known: std::collections::BTreeSet<(&str, &str)> = frames
            .iter()
            .map(|f| (f.scene.as_str(), f.token.as_str()))
            .collect();
        for (scene, tokens) in &file.scenes {
            if let Some(token) = tokens.keys().find(|t| !known.contains(&(scene, t))) {
                return Err(Error::bad_file(
                    &path,
                    format!(
                        "belongs to another root: it reviews keyframe {token} of scene {scene}, which {} does not hold",
                        root.display()
                    ),
                ));
            }
        }
        Ok(file)
    }

    /// No reviews.
    pub fn new() -> ReviewFile {
        ReviewFile {
            version: 1,
            scenes: BTreeMap::new(),
        }
    }

    /// The review of a keyframe (unreviewed when it has none).
    pub fn get(&self, scene: &str, token: &str) -> Review {
        self.scenes
            .get(scene)
            .and_then(|t| t.get(token))
            .cloned()
            .unwrap_or_default()
    }

    /// Sets the review of a keyframe; an unreviewed keyframe without a note leaves the file.
    pub fn set(&mut self, scene: &str, token: &str, review: Review) {
        if review == Review::default() {
            if let Some(tokens) = self.scenes.get_mut(scene) {
                tokens.remove(token);
                if tokens.is_empty() {
                    self.scenes.remove(scene);
                }
            }
            return;
        }
        self.scenes
            .entry(scene.to_string())
            .or_default()
            .insert(token.to_string(), review);
    }

    /// Reviewed of total over `frames`, and per scene.
    pub fn progress(&self, frames: &[GtFrame]) -> (Progress, BTreeMap<String, Progress>) {
        let mut all = Progress::default();
        let mut per_scene: BTreeMap<String, Progress> = BTreeMap::new();
        for f in frames {
            let reviewed = self.get(&f.scene, &f.token).status.is_reviewed();
            for p in [&mut all, per_scene.entry(f.scene.clone()).or_default()] {
                p.total += 1;
                p.reviewed += usize::from(reviewed);
            }
        }
        (all, per_scene)
    }

    /// Writes `<root>/review.json` atomically.
    pub fn save(&self, root: &Path) -> Result<()> {
        let json = serde_json::to_string_pretty(self).expect("serialisable reviews");
        write_atomic(&ReviewFile::path(root), format!("{json}\n").as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frames() -> Vec<GtFrame> {
        [("a", "t1"), ("a", "t2"), ("b", "t3")]
            .iter()
            .map(|(s, t)| GtFrame {
                scene: s.to_string(),
                token: t.to_string(),
                path: PathBuf::new(),
            })
            .collect()
    }

    #[test]
    fn reviews_round_trip_count_progress_and_leave_no_empty_entries() {
        let dir = tempfile::tempdir().unwrap();
        let frames = frames();
        let mut r = ReviewFile::open(dir.path(), &frames).unwrap();
        assert_eq!(r, ReviewFile::new());
        r.set(
            "a",
            "t2",
            Review {
                status: Status::NeedsFix,
                note: "wall missing".into(),
            },
        );
        r.set(
            "b",
            "t3",
            Review {
                status: Status::Ok,
                note: String::new(),
            },
        );
        r.save(dir.path()).unwrap();
        let back = ReviewFile::open(dir.path(), &frames).unwrap();
        assert_eq!(back, r);
        assert_eq!(back.get("a", "t1"), Review::default());
        let (all, per_scene) = back.progress(&frames);
        assert_eq!(
            all,
            Progress {
                reviewed: 2,
                total: 3
            }
        );
        assert_eq!(
            per_scene["a"],
            Progress {
                reviewed: 1,
                total: 2
            }
        );
        let text = std::fs::read_to_string(ReviewFile::path(dir.path())).unwrap();
        assert!(
            text.contains("\"needs_fix\"") && text.contains("wall missing"),
            "{text}"
        );
        r.set("b", "t3", Review::default());
        assert!(!r.scenes.contains_key("b"));
    }

    #[test]
    fn a_review_file_of_another_root_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let mut r = ReviewFile::new();
        r.set(
            "a",
            "elsewhere",
            Review {
                status: Status::Ok,
                note: String::new(),
            },
        );
        r.save(dir.path()).unwrap();
        let err = ReviewFile::open(dir.path(), &frames())
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("review.json")
                && err.contains("another root")
                && err.contains("elsewhere"),
            "{err}"
        );
        assert!(Status::parse("done").is_err());
        assert_eq!(Status::parse("needs_fix").unwrap(), Status::NeedsFix);
    }
}
