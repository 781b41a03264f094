//! The edit journal: one JSON line per operation (apply with its tool, command, affected voxel
//! count and delta; undo; redo), written beside the label on save and autosaved after every edit
//! so that a crashed session can be recovered. Replaying it on the original label gives the
//! edited label exactly.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::command::EditCommand;
use super::delta::Delta;
use crate::error::{Error, Result};
use crate::io::npz::write_atomic;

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
    /// A command was applied. The session's undo and redo stacks share this record, so each
    /// delta is held once.
    Apply(Arc<Applied>),
    /// The last command was undone.
    Undo,
    /// The last undone command was redone.
    Redo,
}

/// One applied command with what it changed.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Applied {
    /// The tool that issued it (`paint`, `go-relabel`, `refine-region`, ...).
    pub tool: String,
    /// The command.
    pub command: EditCommand,
    /// Voxels it changed.
    pub affected: usize,
    /// The changes, for auditing (replay recomputes them; hand-written journals may leave them
    /// out).
    #[serde(default)]
    pub delta: Delta,
}

/// `labels.npz` -> `labels.journal.jsonl`.
pub fn journal_path(label: &Path) -> PathBuf {
    sibling(label, "journal.jsonl")
}

/// `labels.npz` -> `labels.autosave.jsonl`.
pub fn autosave_path(label: &Path) -> PathBuf {
    sibling(label, "autosave.jsonl")
}

/// Where the autosave of `label` goes when its folder cannot be written (a read-only root, a full
/// disk): `$OCC3D_STUDIO_AUTOSAVE_DIR`, else `$XDG_STATE_HOME/occ3d-studio/autosave`, else
/// `~/.local/state/occ3d-studio/autosave`, named by a hash of the label's absolute path; `None`
/// without any of those variables.
pub fn fallback_autosave_path(label: &Path) -> Option<PathBuf> {
    let env = |k: &str| {
        std::env::var_os(k)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    };
    let dir = env("OCC3D_STUDIO_AUTOSAVE_DIR")
        .or_else(|| env("XDG_STATE_HOME").map(|d| d.join("occ3d-studio/autosave")))
        .or_else(|| env("HOME").map(|d| d.join(".local/state/occ3d-studio/autosave")))?;
    let absolute = std::path::absolute(label).unwrap_or_else(|_| label.to_path_buf());
    let key = blake3::hash(absolute.to_string_lossy().as_bytes()).to_hex();
    Some(dir.join(format!("{}.autosave.jsonl", &key[..16])))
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

/// Journal entries as JSON lines.
pub fn to_lines<'a>(entries: impl IntoIterator<Item = &'a Entry>) -> String {
    let mut out = String::new();
    for e in entries {
        out += &serde_json::to_string(e).expect("journal entries serialise");
        out.push('\n');
    }
    out
}

/// Writes `entries` to `path` atomically.
pub fn write_journal<'a>(path: &Path, entries: impl IntoIterator<Item = &'a Entry>) -> Result<()> {
    write_atomic(path, to_lines(entries).as_bytes())
}

/// Appends `entries` to the journal at `path` and flushes them to disk: the autosave after an
/// edit costs that edit's lines, not the whole session's.
pub fn append_journal<'a>(path: &Path, entries: impl IntoIterator<Item = &'a Entry>) -> Result<()> {
    crate::io::write_faults::check(path).map_err(|e| Error::io(path, e))?;
    let mut file = std::fs::OpenOptions::new()
        .append(true)
        .open(path)
        .map_err(|e| Error::io(path, e))?;
    file.write_all(to_lines(entries).as_bytes())
        .and_then(|()| file.sync_data())
        .map_err(|e| Error::io(path, e))
}

/// Reads a journal; a bad line is an error naming the file and line. A last line without its
/// newline that does not parse is the torn tail of an append interrupted by a crash: it is
/// dropped when `tolerate_torn_tail` (autosaves), an error otherwise.
pub fn read_journal_lines(path: &Path, tolerate_torn_tail: bool) -> Result<Vec<Entry>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_journal(path, &text, tolerate_torn_tail)
}

/// Parses journal text (`path` names it in messages); see [`read_journal_lines`].
pub fn parse_journal(path: &Path, text: &str, tolerate_torn_tail: bool) -> Result<Vec<Entry>> {
    let torn = !text.is_empty() && !text.ends_with('\n');
    let lines: Vec<&str> = text.lines().collect();
    let mut entries = Vec::with_capacity(lines.len());
    for (i, l) in lines.iter().enumerate() {
        if l.trim().is_empty() {
            continue;
        }
        match serde_json::from_str(l) {
            Ok(e) => entries.push(e),
            Err(_) if tolerate_torn_tail && torn && i + 1 == lines.len() => {}
            Err(e) => return Err(Error::bad_file(path, format!("line {}: {e}", i + 1))),
        }
    }
    Ok(entries)
}

/// Reads a journal; a bad line is an error naming the file and line.
pub fn read_journal(path: &Path) -> Result<Vec<Entry>> {
    read_journal_lines(path, false)
}

/// The commands in effect after `entries`: applies, less the undone ones.
pub fn in_effect(entries: &[Entry]) -> Vec<&Applied> {
    let (mut done, mut undone) = (Vec::new(), Vec::new());
    for e in entries {
        match &e.op {
            Op::Apply(a) => {
                done.push(a.as_ref());
                undone.clear();
            }
            Op::Undo => undone.extend(done.pop()),
            Op::Redo => done.extend(undone.pop()),
        }
    }
    done
}

/// Folds the reviewed marks of `commands` (in order) into `set`.
pub fn apply_reviewed<'a>(
    set: &mut std::collections::BTreeSet<u16>,
    commands: impl IntoIterator<Item = &'a EditCommand>,
) {
    for c in commands {
        if let EditCommand::MarkReviewed { instance, reviewed } = c {
            if *reviewed {
                set.insert(*instance);
            } else {
                set.remove(instance);
            }
        }
    }
}

/// The general objects marked reviewed by the commands in effect after `entries`.
pub fn reviewed_in(entries: &[Entry]) -> std::collections::BTreeSet<u16> {
    let mut set = std::collections::BTreeSet::new();
    apply_reviewed(&mut set, in_effect(entries).into_iter().map(|a| &a.command));
    set
}
