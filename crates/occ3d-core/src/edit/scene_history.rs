//! Edits of several label files made, undone and redone as one step: a scene edit, one
//! keyframe's edit carried to every keyframe of its scene. Each file's part goes through that
//! file's own [`Document`] (original kept, label written atomically, journal saved), so every
//! file's journal replays alone with `apply-edits`. Files are handled one at a time, so memory
//! holds one label however many keyframes the scene has; a part that fails rolls back the parts
//! already saved. Before a part is undone or redone, the history checks that it is that file's
//! last step (nothing was edited there since).

use std::path::PathBuf;

use super::command::EditCommand;
use super::document::Document;
use crate::error::{Error, Result};

/// One file's part of a scene edit.
#[derive(Clone, Debug, PartialEq)]
pub struct ScenePart {
    /// The keyframe, as the preview names it (its sample token).
    pub keyframe: String,
    /// Its label file.
    pub path: PathBuf,
    /// The tool recorded in the file's journal.
    pub tool: String,
    /// The command for this file.
    pub command: EditCommand,
    /// Voxels it changes (the preview's count; applying checks it).
    pub changes: usize,
}

/// A scene edit: its parts, one per keyframe it changes.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneEdit {
    /// What it does, for the history list.
    pub name: String,
    /// The parts, in keyframe order.
    pub parts: Vec<ScenePart>,
}

impl SceneEdit {
    /// Voxels changed over all keyframes.
    pub fn changes(&self) -> usize {
        self.parts.iter().map(|p| p.changes).sum()
    }
}

/// Which way a step moves a file.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Step {
    Apply,
    Undo,
    Redo,
}

/// The scene edits of a session, undone and redone whole.
#[derive(Debug, Default)]
pub struct SceneHistory {
    undo: Vec<SceneEdit>,
    redo: Vec<SceneEdit>,
}

impl SceneHistory {
    /// The scene edits in effect, oldest first.
    pub fn undoable(&self) -> &[SceneEdit] {
        &self.undo
    }

    /// The undone scene edits, next redo last.
    pub fn redoable(&self) -> &[SceneEdit] {
        &self.redo
    }

    /// Applies `edit` to every file and saves each; on failure the files already changed are
    /// restored and nothing is recorded.
    pub fn apply(&mut self, edit: SceneEdit) -> Result<&SceneEdit> {
        run(&edit, Step::Apply)?;
        self.redo.clear();
        self.undo.push(edit);
        Ok(self.undo.last().expect("just pushed"))
    }

    /// Undoes the last scene edit in every file it changed; `None` when there is none.
    pub fn undo(&mut self) -> Result<Option<&SceneEdit>> {
        let Some(edit) = self.undo.last() else {
            return Ok(None);
        };
        run(edit, Step::Undo)?;
        let edit = self.undo.pop().expect("checked");
        self.redo.push(edit);
        Ok(self.redo.last())
    }

    /// Redoes the last undone scene edit; `None` when there is none.
    pub fn redo(&mut self) -> Result<Option<&SceneEdit>> {
        let Some(edit) = self.redo.last() else {
            return Ok(None);
        };
        run(edit, Step::Redo)?;
        let edit = self.redo.pop().expect("checked");
        self.undo.push(edit);
        Ok(self.undo.last())
    }
}

/// Takes `step` for every part of `edit`, file by file; a failure takes the opposite step in the
/// files already done and returns the error.
fn run(edit: &SceneEdit, step: Step) -> Result<()> {
    let back = match step {
        Step::Apply | Step::Redo => Step::Undo,
        Step::Undo => Step::Redo,
    };
    for (n, part) in edit.parts.iter().enumerate() {
        if let Err(e) = take(part, step) {
            for done in edit.parts[..n].iter().rev() {
                // Best effort: the error that stopped the edit is the one to report.
                let _ = take(done, back);
            }
            return Err(e);
        }
    }
    Ok(())
}

/// Takes `step` for one part: opens the file with its history, checks, changes, saves.
fn take(part: &ScenePart, step: Step) -> Result<()> {
    let (mut doc, mut label) = Document::open_with_history(&part.path)?;
    let is_part = |a: Option<&std::sync::Arc<super::journal::Applied>>| {
        a.is_some_and(|a| a.tool == part.tool && a.command == part.command)
    };
    let session = &mut doc.session;
    match step {
        Step::Apply => {
            let n = session.apply(&mut label, &part.tool, part.command.clone())?;
            if n != part.changes {
                return Err(Error::bad_file(
                    &part.path,
                    format!(
                        "the scene edit changes {n} voxels here, its preview said {}: the file changed since the preview",
                        part.changes
                    ),
                ));
            }
        }
        Step::Undo => {
            if !is_part(session.history().last()) {
                return Err(Error::bad_file(
                    &part.path,
                    "edited after the scene edit: undo that keyframe's later edits first",
                ));
            }
            session.undo(&mut label);
        }
        Step::Redo => {
            if !is_part(session.redoable().last()) {
                return Err(Error::bad_file(
                    &part.path,
                    "edited after the scene edit was undone: it can no longer be redone here",
                ));
            }
            session.redo(&mut label);
        }
    }
    doc.save(&label)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::edit::journal::{journal_path, original_path, read_journal};
    use crate::grid::GridSpec;
    use crate::io::{load_label, save_label};
    use crate::label::{Flavour, OccLabel};

    fn files(dir: &std::path::Path, n: usize) -> Vec<PathBuf> {
        let grid = GridSpec::from_range([0.0, 0.0, 0.0, 4.0, 4.0, 2.0], [1.0; 3]).unwrap();
        (0..n)
            .map(|i| {
                let p = dir.join(format!("k{i}/labels.npz"));
                std::fs::create_dir_all(p.parent().unwrap()).unwrap();
                save_label(&p, &OccLabel::empty(grid, Flavour::Nuscenes)).unwrap();
                p
            })
            .collect()
    }

    fn paint(paths: &[PathBuf], class: u8) -> SceneEdit {
        SceneEdit {
            name: "paint".into(),
            parts: paths
                .iter()
                .enumerate()
                .map(|(i, p)| ScenePart {
                    keyframe: format!("k{i}"),
                    path: p.clone(),
                    tool: "scene:paint".into(),
                    command: EditCommand::SetClass {
                        voxels: vec![i as u32, 10],
                        class,
                    },
                    changes: 2,
                })
                .collect(),
        }
    }

    fn classes(p: &std::path::Path) -> Vec<u8> {
        load_label(p).unwrap().semantics.as_slice().to_vec()
    }

    #[test]
    fn a_scene_edit_is_saved_in_every_file_and_undone_and_redone_as_one() {
        let dir = tempfile::tempdir().unwrap();
        let paths = files(dir.path(), 3);
        let before: Vec<_> = paths.iter().map(|p| classes(p)).collect();
        let mut h = SceneHistory::default();
        h.apply(paint(&paths, 15)).unwrap();
        for (i, p) in paths.iter().enumerate() {
            let c = classes(p);
            assert_eq!((c[i], c[10]), (15, 15));
            assert!(original_path(p).is_file() && journal_path(p).is_file());
        }
        h.undo().unwrap().unwrap();
        for (p, b) in paths.iter().zip(&before) {
            assert_eq!(&classes(p), b);
        }
        h.redo().unwrap().unwrap();
        assert_eq!(classes(&paths[2])[2], 15);
        // Each journal holds apply, undo, redo, with the times they were made in order.
        let journal = read_journal(&journal_path(&paths[1])).unwrap();
        assert_eq!(journal.len(), 3);
        assert!(journal.windows(2).all(|w| w[0].time <= w[1].time));
        assert!(h.redo().unwrap().is_none());
    }

    #[test]
    fn a_failing_part_rolls_back_the_files_already_changed() {
        let dir = tempfile::tempdir().unwrap();
        let paths = files(dir.path(), 3);
        let mut edit = paint(&paths, 15);
        // The last part says it changes 5 voxels: the file is not what the preview saw.
        edit.parts[2].changes = 5;
        let mut h = SceneHistory::default();
        let e = h.apply(edit).unwrap_err().to_string();
        assert!(e.contains("k2/labels.npz") && e.contains("preview"), "{e}");
        for p in &paths {
            assert!(
                classes(p).iter().all(|&c| c == 17),
                "{} rolled back",
                p.display()
            );
        }
        assert!(h.undoable().is_empty());
    }

    #[test]
    fn a_file_edited_since_is_not_undone_behind_its_back() {
        let dir = tempfile::tempdir().unwrap();
        let paths = files(dir.path(), 2);
        let mut h = SceneHistory::default();
        h.apply(paint(&paths, 15)).unwrap();
        let (mut doc, mut label) = Document::open_with_history(&paths[1]).unwrap();
        doc.session
            .apply(
                &mut label,
                "paint",
                EditCommand::SetClass {
                    voxels: vec![20],
                    class: 16,
                },
            )
            .unwrap();
        doc.save(&label).unwrap();
        let e = h.undo().unwrap_err().to_string();
        assert!(
            e.contains("k1/labels.npz") && e.contains("later edits"),
            "{e}"
        );
        // The first file was restored to the scene edit: both still carry it.
        assert_eq!(classes(&paths[0])[0], 15);
        assert_eq!(classes(&paths[1])[1], 15);
        assert_eq!(h.undoable().len(), 1);
    }
}
