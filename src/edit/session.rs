//! An editing session on one label: apply, undo and redo with unbounded stacks of sparse
//! deltas, a dirty flag, and the journal of everything done (replayable to the same result).

use std::time::{SystemTime, UNIX_EPOCH};

use super::command::EditCommand;
use super::delta::Delta;
use super::journal::{Entry, Op};
use crate::error::Result;
use crate::label::OccLabel;

/// One applied command with its delta.
#[derive(Clone, Debug, PartialEq)]
pub struct Applied {
    /// The tool that issued it (`paint`, `go-relabel`, `refine-region`, ...).
    pub tool: String,
    /// The command.
    pub command: EditCommand,
    /// What it changed.
    pub delta: Delta,
}

/// A label being edited.
#[derive(Clone, Debug)]
pub struct EditSession {
    label: OccLabel,
    undo: Vec<Applied>,
    redo: Vec<Applied>,
    journal: Vec<Entry>,
    /// Undo depth at the last save (the label equals the saved file there).
    saved_depth: Option<usize>,
}

fn now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

impl EditSession {
    /// A session on `label` as loaded (clean).
    pub fn new(label: OccLabel) -> EditSession {
        EditSession {
            label,
            undo: Vec::new(),
            redo: Vec::new(),
            journal: Vec::new(),
            saved_depth: Some(0),
        }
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
        self.journal.push(Entry {
            time: now(),
            op: Op::Apply {
                tool: tool.to_string(),
                command: command.clone(),
                affected,
                delta: delta.clone(),
            },
        });
        self.undo.push(Applied {
            tool: tool.to_string(),
            command,
            delta,
        });
        self.redo.clear();
        if self.saved_depth.is_some_and(|d| d >= self.undo.len()) {
            self.saved_depth = None;
        }
        Ok(affected)
    }

    /// Undoes the last command; `false` when there is none.
    pub fn undo(&mut self) -> bool {
        let Some(a) = self.undo.pop() else {
            return false;
        };
        a.delta.undo(&mut self.label);
        self.redo.push(a);
        self.journal.push(Entry {
            time: now(),
            op: Op::Undo,
        });
        true
    }

    /// Redoes the last undone command; `false` when there is none.
    pub fn redo(&mut self) -> bool {
        let Some(a) = self.redo.pop() else {
            return false;
        };
        a.delta.redo(&mut self.label);
        self.undo.push(a);
        self.journal.push(Entry {
            time: now(),
            op: Op::Redo,
        });
        true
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
    pub fn history(&self) -> &[Applied] {
        &self.undo
    }

    /// The redo stack, next redo last.
    pub fn redoable(&self) -> &[Applied] {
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
