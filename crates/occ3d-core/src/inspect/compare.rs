//! The second label set "B" the inspector compares the shown labels ("A") with: the originals
//! the first save kept beside each file (`labels.orig.npz`), or the labels of another root or
//! folder of the same frames (another pipeline configuration, a model's predictions), matched by
//! sample token. B is read on A's grid and in A's classes or refused, naming the file.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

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
    /// A short name for the window: `originals (labels.orig.npz)` or the root's path.
    pub fn name(&self) -> String {
        match self {
            CompareWith::Originals => "originals (labels.orig.npz)".into(),
            CompareWith::Labels { root, .. } => root.display().to_string(),
        }
    }

    /// The B file of the frame `token` whose label file is `label`, when B has one.
    pub fn path_of(&self, token: &str, label: &Path) -> Option<PathBuf> {
        match self {
            CompareWith::Originals => {
                let original = original_path(label);
                Some(if original.is_file() {
                    original
                } else {
                    label.to_path_buf()
                })
            }
            CompareWith::Labels { by_token, .. } => by_token.get(token).cloned(),
        }
    }

    /// B of the frame `token` (label file `label`), whose label (A) is `a`: `None` when B has no
    /// file for it; an error when the file cannot be read or lies on another grid or in other
    /// classes.
    pub fn load(&self, token: &str, label: &Path, a: &OccLabel) -> Result<Option<OccLabel>> {
        let Some(path) = self.path_of(token, label) else {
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
