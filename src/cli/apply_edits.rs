//! `occ3d-studio apply-edits`: replay an edit journal on a label headlessly.

use std::path::PathBuf;

use occ3d_core::edit::EditSession;
use occ3d_core::edit::journal::read_journal;
use occ3d_core::error::Result;
use occ3d_core::io::{load_label, save_label};

/// Replay an edit journal (written by the inspector beside the labels) on a label file.
///
/// Every command is applied in order, with the undos and redos of the session; a command that
/// changes a different number of voxels than the journal recorded stops the replay (the journal
/// belongs to another label). The result is written atomically to `--out`, identical to what
/// the inspector saved.
#[derive(clap::Args, Debug)]
pub struct ApplyEditsArgs {
    /// The original labels.npz (for a saved file: its labels.orig.npz).
    pub labels: PathBuf,
    /// The journal (labels.journal.jsonl or labels.autosave.jsonl).
    pub journal: PathBuf,
    /// Where to write the edited labels.
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(args: ApplyEditsArgs) -> Result<()> {
    let entries = read_journal(&args.journal)?;
    let mut label = load_label(&args.labels)?;
    let session = EditSession::replay(&mut label, &entries)?;
    save_label(&args.out, &label)?;
    let changed: usize = session.history().iter().map(|a| a.delta.voxels()).sum();
    println!(
        "replayed {} journal entries ({} commands in effect, {changed} voxel changes) -> {}",
        entries.len(),
        session.history().len(),
        args.out.display()
    );
    Ok(())
}
