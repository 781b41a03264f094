//! The edit journal: one JSON line per operation (apply with its tool, command, affected voxel
//! count and delta; undo; redo), written beside the label on save and autosaved after every edit
//! so that a crashed session can be recovered. Replaying it on the original label gives the
//! edited label exactly.

use std::path::{Path, PathBuf};

use super::command::EditCommand;
use super::delta::Delta;
use super::session::EditSession;
use crate::error::{Error, Result};
use crate::io::npz::write_atomic;
use crate::label::OccLabel;

/// One line of the journal.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Entry {
    /// Unix time, seconds.
    pub time: f64,
    /// What happened.
    #[serde(flatten)]
    pub op: Op,
}

/// A journaled operation.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "op", rename_all = "snake_case")]
pub enum Op {
    /// A command was applied.
    Apply {
        /// Tool that issued it.
        tool: String,
        /// The command.
        command: EditCommand,
        /// Voxels it changed.
        affected: usize,
        /// The changes, for auditing (replay recomputes them; hand-written journals may leave
        /// them out).
        #[serde(default)]
        delta: Delta,
    },
    /// The last command was undone.
    Undo,
    /// The last undone command was redone.
    Redo,
}

/// `labels.npz` -> `labels.journal.jsonl`.
pub fn journal_path(label: &Path) -> PathBuf {
    sibling(label, "journal.jsonl")
}

/// `labels.npz` -> `labels.autosave.jsonl`.
pub fn autosave_path(label: &Path) -> PathBuf {
    sibling(label, "autosave.jsonl")
}

/// `labels.npz` -> `labels.orig.npz`.
pub fn original_path(label: &Path) -> PathBuf {
    sibling(label, "orig.npz")
}

fn sibling(label: &Path, suffix: &str) -> PathBuf {
    let stem = label
        .file_stem()
        .map_or_else(|| "labels".into(), |s| s.to_string_lossy().into_owned());
    label.with_file_name(format!("{stem}.{suffix}"))
}

/// The journal as JSON lines.
pub fn to_lines(entries: &[Entry]) -> String {
    let mut out = String::new();
    for e in entries {
        out += &serde_json::to_string(e).expect("serialisable");
        out.push('\n');
    }
    out
}

/// Writes `entries` to `path` atomically.
pub fn write_journal(path: &Path, entries: &[Entry]) -> Result<()> {
    write_atomic(path, to_lines(entries).as_bytes())
}

/// Reads a journal; a bad line is an error naming the file and line.
pub fn read_journal(path: &Path) -> Result<Vec<Entry>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            serde_json::from_str(l)
                .map_err(|e| Error::bad_file(path, format!("line {}: {e}", i + 1)))
        })
        .collect()
}

/// The general-object instances marked reviewed by the commands in effect after `entries`
/// (undone marks do not count).
pub fn reviewed(entries: &[Entry]) -> std::collections::BTreeSet<u16> {
    let (mut done, mut undone): (Vec<&EditCommand>, Vec<&EditCommand>) = (Vec::new(), Vec::new());
    for e in entries {
        match &e.op {
            Op::Apply { command, .. } => {
                done.push(command);
                undone.clear();
            }
            Op::Undo => undone.extend(done.pop()),
            Op::Redo => done.extend(undone.pop()),
        }
    }
    let mut set = std::collections::BTreeSet::new();
    for c in done {
        if let EditCommand::MarkReviewed { instance, reviewed } = c {
            if *reviewed {
                set.insert(*instance);
            } else {
                set.remove(instance);
            }
        }
    }
    set
}

/// Replays `entries` on `original`; fails when a command fails or changes a different number of
/// voxels than the journal recorded (the journal does not belong to this label).
pub fn replay(original: OccLabel, entries: &[Entry]) -> Result<EditSession> {
    let mut session = EditSession::new(original);
    for (i, e) in entries.iter().enumerate() {
        match &e.op {
            Op::Apply {
                tool,
                command,
                affected,
                ..
            } => {
                let got = session
                    .apply(tool, command.clone())
                    .map_err(|err| Error::Invalid(format!("journal entry {}: {err}", i + 1)))?;
                if got != *affected {
                    return Err(Error::Invalid(format!(
                        "journal entry {}: {} changed {got} voxels, the journal says {affected}: \
                         the journal was recorded on another label",
                        i + 1,
                        command.name()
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
