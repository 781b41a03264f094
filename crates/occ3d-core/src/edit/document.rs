//! A label file being edited: its session, the journal of earlier sessions, and safe saving.
//! Saving writes `labels.npz` atomically (temp file, fsync, rename), keeps the file as it was
//! before the first save as `labels.orig.npz`, and writes the whole journal (every session since
//! the original) as `labels.journal.jsonl`. After every edit the journal is autosaved as
//! `labels.autosave.jsonl` (written whole once, then appended to edit by edit), or, where the
//! label's folder cannot be written (a read-only root, a full disk), outside it
//! ([`fallback_autosave_path`]); when one is found on opening, the unsaved session can be
//! recovered by replaying it on the original.

use std::path::{Path, PathBuf};

use super::journal::{
    Entry, append_journal, autosave_path, fallback_autosave_path, journal_path, original_path,
    read_journal, read_journal_lines, reviewed_in, write_journal,
};
use super::session::EditSession;
use crate::error::{Error, Result};
use crate::io::npz::write_atomic;
use crate::io::{load_label, save_label};
use crate::label::OccLabel;

/// An open, editable label file: its path, journal and edit history. The label itself belongs to
/// whoever shows it (the inspector's frame, the caller of [`Document::open`]) and is lent to the
/// session's calls and to [`Document::save`]: one copy, however large the grid.
pub struct Document {
    /// The label file.
    pub path: PathBuf,
    /// The edits of this session.
    pub session: EditSession,
    /// Journal entries of earlier sessions (relative to the original).
    earlier: Vec<Entry>,
    /// How many of the session's journal entries the autosave file holds (0: none written yet).
    autosaved: usize,
    /// Where the autosave went last (beside the label, or outside its folder).
    autosave_at: Option<PathBuf>,
}

impl Document {
    /// Opens `path` for editing: the document and the label it edits.
    pub fn open(path: &Path) -> Result<(Document, OccLabel)> {
        Ok((Document::for_file(path)?, load_label(path)?))
    }

    /// The journal of earlier sessions saved beside `path` (empty when there is none).
    fn earlier_journal(path: &Path) -> Result<Vec<Entry>> {
        let journal = journal_path(path);
        if journal.is_file() && original_path(path).is_file() {
            read_journal(&journal)
        } else {
            Ok(Vec::new())
        }
    }

    /// The general objects marked reviewed in the journal saved beside `path`, without opening
    /// the label (what a viewer shows before anything is edited).
    pub fn saved_reviewed(path: &Path) -> Result<std::collections::BTreeSet<u16>> {
        Ok(reviewed_in(&Document::earlier_journal(path)?))
    }

    /// Starts editing the label file `path` (its label already loaded by the caller).
    pub fn for_file(path: &Path) -> Result<Document> {
        let earlier = Document::earlier_journal(path)?;
        let reviewed = reviewed_in(&earlier);
        Ok(Document {
            path: path.to_path_buf(),
            session: EditSession::with_reviewed(reviewed),
            earlier,
            autosaved: 0,
            autosave_at: None,
        })
    }

    /// The full journal: earlier sessions and this one.
    pub fn journal(&self) -> impl Iterator<Item = &Entry> {
        self.earlier.iter().chain(self.session.journal())
    }

    /// The general-object instances marked reviewed, over every session (kept up to date by
    /// the session, never recomputed from the journal).
    pub fn reviewed(&self) -> &std::collections::BTreeSet<u16> {
        self.session.reviewed()
    }

    /// Opens `path` with its whole saved history: the original with the saved journal replayed
    /// on it, so that the session can undo and redo steps of earlier sessions (what a scene edit
    /// does to the keyframes it changed). Fails when the replay does not give the saved label
    /// (the file was changed behind the journal's back) or when an unsaved session is autosaved
    /// beside it (it must be recovered or discarded first).
    pub fn open_with_history(path: &Path) -> Result<(Document, OccLabel)> {
        if Document::has_autosave(path) {
            return Err(Error::bad_file(
                path,
                "an unsaved session is autosaved beside it: open it and recover or discard that first",
            ));
        }
        let earlier = Document::earlier_journal(path)?;
        if earlier.is_empty() {
            return Document::open(path);
        }
        let mut label = load_label(original_path(path))?;
        let mut session = EditSession::replay(&mut label, &earlier)?;
        if load_label(path)? != label {
            return Err(Error::bad_file(
                path,
                "its journal replayed on the original does not give the saved label",
            ));
        }
        session.mark_saved();
        Ok((Document::with_whole_history(path, session), label))
    }

    /// Whether an autosave of an unsaved session exists, beside the file or outside its folder.
    pub fn has_autosave(path: &Path) -> bool {
        Document::autosave_of(path).is_some()
    }

    /// The autosave of `path`'s unsaved session: beside it, else outside its folder.
    fn autosave_of(path: &Path) -> Option<PathBuf> {
        std::iter::once(autosave_path(path))
            .chain(fallback_autosave_path(path))
            .find(|p| p.is_file())
    }

    /// Where this session's edits were last autosaved.
    pub fn autosave_location(&self) -> Option<&Path> {
        self.autosave_at.as_deref()
    }

    /// Recovers the session autosaved beside `path`: its journal (everything since the
    /// original) replayed on the original, returned with the label it gives. The recovered
    /// session is unsaved and can be undone back to the original.
    pub fn recover(path: &Path) -> Result<(Document, OccLabel)> {
        let autosave = Document::autosave_of(path)
            .ok_or_else(|| Error::bad_file(path, "no autosaved session to recover"))?;
        let entries = read_journal_lines(&autosave, true)?;
        let orig = original_path(path);
        let base = if orig.is_file() {
            orig
        } else {
            path.to_path_buf()
        };
        let mut label = load_label(&base)?;
        let session = EditSession::replay(&mut label, &entries)?;
        Ok((Document::with_whole_history(path, session), label))
    }

    /// The document of `path` whose `session` holds everything since the original (a replay).
    fn with_whole_history(path: &Path, session: EditSession) -> Document {
        Document {
            path: path.to_path_buf(),
            session,
            earlier: Vec::new(),
            autosaved: 0,
            autosave_at: None,
        }
    }

    /// Deletes the autosave, beside the file and outside its folder (after a save, or when the
    /// user declines recovery).
    pub fn discard_autosave(path: &Path) -> Result<()> {
        for p in std::iter::once(autosave_path(path)).chain(fallback_autosave_path(path)) {
            if p.is_file() {
                std::fs::remove_file(&p).map_err(|e| Error::io(&p, e))?;
            }
        }
        Ok(())
    }

    /// Brings the autosave journal up to date (call after every edit): the first call of a
    /// session writes it whole (earlier sessions and this one) atomically, later ones append the
    /// entries made since. Where the label's folder cannot be written, the autosave goes outside
    /// it ([`fallback_autosave_path`]); the error is returned only when neither place takes it.
    pub fn autosave(&mut self) -> Result<()> {
        let beside = autosave_path(&self.path);
        let fallback = fallback_autosave_path(&self.path);
        let mut last_error = None;
        for path in std::iter::once(beside).chain(fallback) {
            match self.autosave_to(&path) {
                Ok(()) => {
                    self.autosave_at = Some(path);
                    return Ok(());
                }
                Err(e) => last_error = Some(e),
            }
        }
        Err(last_error.expect("one place was tried"))
    }

    fn autosave_to(&mut self, path: &Path) -> Result<()> {
        let entries = self.session.journal();
        let fresh = self.autosaved == 0 || self.autosave_at.as_deref() != Some(path);
        if fresh || !path.is_file() {
            if let Some(dir) = path.parent() {
                std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
            }
            write_journal(path, self.journal())?;
        } else {
            append_journal(path, &entries[self.autosaved..])?;
        }
        self.autosaved = entries.len();
        Ok(())
    }

    /// Saves `label` (the one this document's session edited): keeps the original on the first
    /// save, writes the label atomically, then the journal, then drops the autosave.
    ///
    /// The journal is written first to a pending file and renamed over the old one only once the
    /// label is written, so a failure anywhere (a full disk, a read-only folder) leaves the label
    /// and its journal as they were, each replaying to the other; the edits stay in the session.
    pub fn save(&mut self, label: &OccLabel) -> Result<()> {
        let orig = original_path(&self.path);
        if !orig.is_file() {
            let bytes = std::fs::read(&self.path).map_err(|e| Error::io(&self.path, e))?;
            write_atomic(&orig, &bytes)?;
        }
        let journal = journal_path(&self.path);
        let pending = journal.with_extension("jsonl.pending");
        write_journal(&pending, self.journal())?;
        if let Err(e) = save_label(&self.path, label) {
            let _ = std::fs::remove_file(&pending);
            return Err(e);
        }
        std::fs::rename(&pending, &journal).map_err(|e| Error::io(&journal, e))?;
        self.session.mark_saved();
        self.autosaved = 0;
        Document::discard_autosave(&self.path)
    }
}
