//! An editing session on one label: apply, undo and redo with unbounded stacks of sparse
//! deltas, a dirty flag, the journal of everything done, and replay of a journal into a session.
//! The session holds the history, not the label: whoever shows the label owns it and lends it
//! to each call, so that there is one copy however large the grid.

use std::collections::BTreeSet;
use std::sync::Arc;
use std::time::{SystemTime, UNIX_EPOCH};

use super::command::EditCommand;
use super::journal::{Applied, Entry, Op, apply_reviewed};
use crate::error::{Error, Result};
use crate::label::OccLabel;

/// The history of a label being edited.
#[derive(Clone, Debug)]
pub struct EditSession {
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

impl Default for EditSession {
    fn default() -> Self {
        EditSession::new()
    }
}

fn now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

impl EditSession {
    /// A session on a label as loaded (clean).
    pub fn new() -> EditSession {
        EditSession::with_reviewed(BTreeSet::new())
    }

    /// A session on a label whose general objects in `reviewed` were marked reviewed by earlier
    /// sessions.
    pub fn with_reviewed(reviewed: BTreeSet<u16>) -> EditSession {
        EditSession {
            undo: Vec::new(),
            redo: Vec::new(),
            journal: Vec::new(),
            saved_depth: Some(0),
            reviewed_before: reviewed.clone(),
            reviewed,
        }
    }

    /// Replays `entries` on `label` (the original, edited in place); fails when a command fails
    /// or changes a different number of voxels than the journal recorded (the journal does not
    /// belong to this label).
    pub fn replay(label: &mut OccLabel, entries: &[Entry]) -> Result<EditSession> {
        let mut session = EditSession::new();
        for (i, e) in entries.iter().enumerate() {
            match &e.op {
                Op::Apply(a) => {
                    let got = session
                        .apply(label, &a.tool, a.command.clone())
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
                    session.undo(label);
                }
                Op::Redo => {
                    session.redo(label);
                }
            }
            // The replayed history keeps the times the steps were first made.
            if let Some(last) = session.journal.last_mut() {
                last.time = e.time;
            }
        }
        Ok(session)
    }

    /// Applies `command` from `tool` to `label`; returns the number of voxels it changed. A
    /// failing command changes nothing and is not recorded.
    pub fn apply(
        &mut self,
        label: &mut OccLabel,
        tool: &str,
        command: EditCommand,
    ) -> Result<usize> {
        let delta = command.apply(label)?;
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

    /// Undoes the last command on `label`; `false` when there is none.
    pub fn undo(&mut self, label: &mut OccLabel) -> bool {
        let Some(a) = self.undo.pop() else {
            return false;
        };
        a.delta.undo(label);
        self.redo.push(a);
        self.record(Op::Undo);
        self.refresh_reviewed();
        true
    }

    /// Redoes the last undone command on `label`; `false` when there is none.
    pub fn redo(&mut self, label: &mut OccLabel) -> bool {
        let Some(a) = self.redo.pop() else {
            return false;
        };
        a.delta.redo(label);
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
