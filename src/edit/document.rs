//! A label file being edited: its session, the journal of earlier sessions, and safe saving.
//! Saving writes `labels.npz` atomically (temp file, fsync, rename), keeps the file as it was
//! before the first save as `labels.orig.npz`, and writes the whole journal (every session since
//! the original) as `labels.journal.jsonl`. After every edit the journal is autosaved as
//! `labels.autosave.jsonl`; when one is found on opening, the unsaved session can be recovered
//! by replaying it on the original.

use std::path::{Path, PathBuf};

use super::journal::{
    Entry, autosave_path, journal_path, original_path, read_journal, replay, write_journal,
};
use super::session::EditSession;
use crate::error::{Error, Result};
use crate::io::npz::write_atomic;
use crate::io::{load_label, save_label};

/// An open, editable label file.
pub struct Document {
    /// The label file.
    pub path: PathBuf,
    /// The edits of this session.
    pub session: EditSession,
    /// Journal entries of earlier sessions (relative to the original).
    earlier: Vec<Entry>,
}

impl Document {
    /// Opens `path` for editing.
    pub fn open(path: &Path) -> Result<Document> {
        Document::with_label(path, load_label(path)?)
    }

    /// Starts editing `label`, already loaded from `path`.
    pub fn with_label(path: &Path, label: crate::label::OccLabel) -> Result<Document> {
        let journal = journal_path(path);
        let earlier = if journal.is_file() && original_path(path).is_file() {
            read_journal(&journal)?
        } else {
            Vec::new()
        };
        Ok(Document {
            path: path.to_path_buf(),
            session: EditSession::new(label),
            earlier,
        })
    }

    /// The full journal: earlier sessions and this one.
    pub fn journal(&self) -> Vec<Entry> {
        let mut all = self.earlier.clone();
        all.extend_from_slice(self.session.journal());
        all
    }

    /// The general-object instances marked reviewed, over every session.
    pub fn reviewed(&self) -> std::collections::BTreeSet<u16> {
        super::journal::reviewed(&self.journal())
    }

    /// Whether an autosave of an unsaved session exists beside the file.
    pub fn has_autosave(path: &Path) -> bool {
        autosave_path(path).is_file()
    }

    /// Recovers the session autosaved beside `path`: its journal (everything since the
    /// original) replayed on the original. The recovered session is unsaved and can be undone
    /// back to the original.
    pub fn recover(path: &Path) -> Result<Document> {
        let entries = read_journal(&autosave_path(path))?;
        let orig = original_path(path);
        let base = if orig.is_file() {
            orig
        } else {
            path.to_path_buf()
        };
        let session = replay(load_label(&base)?, &entries)?;
        Ok(Document {
            path: path.to_path_buf(),
            session,
            earlier: Vec::new(),
        })
    }

    /// Deletes the autosave (after a save, or when the user declines recovery).
    pub fn discard_autosave(path: &Path) -> Result<()> {
        let p = autosave_path(path);
        if p.is_file() {
            std::fs::remove_file(&p).map_err(|e| Error::io(&p, e))?;
        }
        Ok(())
    }

    /// Writes the autosave journal (call after every edit).
    pub fn autosave(&self) -> Result<()> {
        write_journal(&autosave_path(&self.path), &self.journal())
    }

    /// Saves: keeps the original on the first save, writes the label atomically, then the
    /// journal, then drops the autosave.
    pub fn save(&mut self) -> Result<()> {
        let orig = original_path(&self.path);
        if !orig.is_file() {
            let bytes = std::fs::read(&self.path).map_err(|e| Error::io(&self.path, e))?;
            write_atomic(&orig, &bytes)?;
        }
        save_label(&self.path, self.session.label())?;
        write_journal(&journal_path(&self.path), &self.journal())?;
        self.session.mark_saved();
        Document::discard_autosave(&self.path)
    }
}
