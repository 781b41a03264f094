//! An editing session on one label: apply, undo and redo with unbounded stacks of sparse
//! deltas, a dirty flag, the journal of everything done, and replay of a journal into a session.

use std::collections::BTreeSet;
use std::sync::Arc;
use std::time::{SystemTime, UNIX_EPOCH};

use super::command::EditCommand;
use super::journal::{Applied, Entry, Op, apply_reviewed};
use crate::error::{Error, Result};
use crate::label::OccLabel;

/// A label being edited.
#[derive(Clone, Debug)]
pub struct EditSession {
    label: OccLabel,
    undo: Vec<Arc<Applied>>,
    redo: Vec<Arc<Applied>>,
    journal: Vec<Entry>,
    /// Undo depth at the last save (the label equals the saved file there).
    saved_depth: Option<usize>,
    /// General objects marked reviewed before this session (earlier sessions' journals).
    reviewed_before: BTreeSet<u16>,
    /// General objects marked reviewed now; recomputed on every apply, undo and redo.
    reviewed: BTreeSet<u16>,
}

fn now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

impl EditSession {
    /// A session on `label` as loaded (clean).
    pub fn new(label: OccLabel) -> EditSession {
        EditSession::with_reviewed(label, BTreeSet::new())
    }

    /// A session on `label` whose general objects in `reviewed` were marked reviewed by earlier
    /// sessions.
    pub fn with_reviewed(label: OccLabel, reviewed: BTreeSet<u16>) -> EditSession {
        EditSession {
            label,
            undo: Vec::new(),
            redo: Vec::new(),
            journal: Vec::new(),
            saved_depth: Some(0),
            reviewed_before: reviewed.clone(),
            reviewed,
        }
    }

    /// Replays `entries` on `original`; fails when a command fails or changes a different number
    /// of voxels than the journal recorded (the journal does not belong to this label).
    pub fn replay(original: OccLabel, entries: &[Entry]) -> Result<EditSession> {
        let mut session = EditSession::new(original);
        for (i, e) in entries.iter().enumerate() {
            match &e.op {
                Op::Apply(a) => {
                    let got = session
                        .apply(&a.tool, a.command.clone())
                        .map_err(|err| Error::Invalid(format!("journal entry {}: {err}", i + 1)))?;
                    if got != a.affected {
                        return Err(Error::Invalid(format!(
                            "journal entry {}: {} changed {got} voxels, the journal says {}: \
                             the journal was recorded on another label",
                            i + 1,
                            a.command.name(),
                            a.affected
                        )));
                    }
                }
                Op::Undo => {
                    session.undo();
                }
                Op::Redo => {
                    session.redo();
                }
            }
        }
        Ok(session)
    }

    /// The label as edited.
    pub fn label(&self) -> &OccLabel {
        &self.label
    }

    /// Applies `command` from `tool`; returns the number of voxels it changed. A failing
    /// command changes nothing and is not recorded.
    pub fn apply(&mut self, tool: &str, command: EditCommand) -> Result<usize> {
        let delta = command.apply(&mut self.label)?;
        let affected = delta.voxels();
        let applied = Arc::new(Applied {
            tool: tool.to_string(),
            command,
            affected,
            delta,
        });
        self.record(Op::Apply(applied.clone()));
        self.undo.push(applied);
        self.redo.clear();
        if self.saved_depth.is_some_and(|d| d >= self.undo.len()) {
            self.saved_depth = None;
        }
        self.refresh_reviewed();
        Ok(affected)
    }

    /// Undoes the last command; `false` when there is none.
    pub fn undo(&mut self) -> bool {
        let Some(a) = self.undo.pop() else {
            return false;
        };
        a.delta.undo(&mut self.label);
        self.redo.push(a);
        self.record(Op::Undo);
        self.refresh_reviewed();
        true
    }

    /// Redoes the last undone command; `false` when there is none.
    pub fn redo(&mut self) -> bool {
        let Some(a) = self.redo.pop() else {
            return false;
        };
        a.delta.redo(&mut self.label);
        self.undo.push(a);
        self.record(Op::Redo);
        self.refresh_reviewed();
        true
    }

    fn record(&mut self, op: Op) {
        self.journal.push(Entry { time: now(), op });
    }

    fn refresh_reviewed(&mut self) {
        let mut set = self.reviewed_before.clone();
        apply_reviewed(&mut set, self.undo.iter().map(|a| &a.command));
        self.reviewed = set;
    }

    /// The general objects marked reviewed, over this and earlier sessions.
    pub fn reviewed(&self) -> &BTreeSet<u16> {
        &self.reviewed
    }

    /// Whether the label differs from the last saved (or loaded) state.
    pub fn is_dirty(&self) -> bool {
        self.saved_depth != Some(self.undo.len())
    }

    /// Marks the current state as saved.
    pub fn mark_saved(&mut self) {
        self.saved_depth = Some(self.undo.len());
    }

    /// The undo stack, oldest first (the history list).
    pub fn history(&self) -> &[Arc<Applied>] {
        &self.undo
    }

    /// The redo stack, next redo last.
    pub fn redoable(&self) -> &[Arc<Applied>] {
        &self.redo
    }

    /// Every journal entry of the session.
    pub fn journal(&self) -> &[Entry] {
        &self.journal
    }

    /// Bytes held by the undo and redo deltas.
    pub fn history_bytes(&self) -> usize {
        self.undo
            .iter()
            .chain(&self.redo)
            .map(|a| a.delta.bytes())
            .sum()
    }
}
