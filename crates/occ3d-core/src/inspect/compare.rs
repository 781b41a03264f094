//! The second label set "B" the inspector compares the shown labels ("A") with: the originals
//! the first save kept beside each file (`labels.orig.npz`), or the labels of another root or
//! folder of the same frames (another pipeline configuration, a model's predictions), matched by
//! sample token. B is read on A's grid and in A's classes or refused, naming the file.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::Source;
use super::source::FrameRef;
use crate::edit::journal::original_path;
use crate::error::{Error, Result};
use crate::formats::read_shown;
use crate::label::OccLabel;

/// Where B comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum CompareWith {
    /// Each label as it was before it was edited: its `labels.orig.npz` (kept by the first
    /// edited save), or the file itself while it has none (it was never saved edited).
    Originals,
    /// Another source's labels by token; `root` is what was opened.
    Labels {
        /// The path opened as B.
        root: PathBuf,
        /// Label files by sample token.
        by_token: BTreeMap<String, PathBuf>,
    },
}

impl CompareWith {
    /// B as the labels of the root or folder at `path`: an error when it holds none of `a`'s
    /// frames.
    pub fn open(path: &Path, a: &Source) -> Result<CompareWith> {
        let b = Source::open(path)?;
        let by_token: BTreeMap<String, PathBuf> =
            b.frames.into_iter().map(|f| (f.token, f.label)).collect();
        if !a.frames.iter().any(|f| by_token.contains_key(&f.token)) {
            return Err(Error::bad_file(
                path,
                "none of its frames' tokens is among the open labels' frames",
            ));
        }
        Ok(CompareWith::Labels {
            root: path.to_path_buf(),
            by_token,
        })
    }

    /// A short name for the window: `originals (labels.orig.npz)` or the root's path.
    pub fn name(&self) -> String {
        match self {
            CompareWith::Originals => "originals (labels.orig.npz)".into(),
            CompareWith::Labels { root, .. } => root.display().to_string(),
        }
    }

    /// The B file of `frame`, when B has one.
    pub fn path_of(&self, frame: &FrameRef) -> Option<PathBuf> {
        match self {
            CompareWith::Originals => {
                let original = original_path(&frame.label);
                Some(if original.is_file() {
                    original
                } else {
                    frame.label.clone()
                })
            }
            CompareWith::Labels { by_token, .. } => by_token.get(&frame.token).cloned(),
        }
    }

    /// B of `frame`, whose label (A) is `a`: `None` when B has no file for it; an error when the
    /// file cannot be read or lies on another grid or in other classes.
    pub fn load(&self, frame: &FrameRef, a: &OccLabel) -> Result<Option<OccLabel>> {
        let Some(path) = self.path_of(frame) else {
            return Ok(None);
        };
        let b = read_shown(&path, None)?.label;
        if b.grid.dims != a.grid.dims {
            return Err(Error::bad_file(
                &path,
                format!(
                    "B has a {:?} grid, the shown labels {:?}: only labels of one grid compare",
                    b.grid.dims, a.grid.dims
                ),
            ));
        }
        if b.taxonomy().name != a.taxonomy().name {
            return Err(Error::bad_file(
                &path,
                format!(
                    "B is in {} classes, the shown labels in {}: convert one first",
                    b.taxonomy().name,
                    a.taxonomy().name
                ),
            ));
        }
        Ok(Some(b))
    }
}
