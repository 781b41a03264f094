//! One editor per root: the lock taken when a root opens (`occ3d_core::inspect::root_lock`);
//! when another inspector holds it, the root opens read-only here and the window says who holds
//! it.

use super::Inspector;
use crate::edit::RootAccess;
use occ3d_core::inspect::root_lock::{RootLock, Taken};
use occ3d_core::inspect::{Source, SourceKind};

impl Inspector {
    /// Takes the lock of a root just opened (a lone file takes none): when another inspector
    /// holds it, the root opens read-only and the window says who holds it.
    pub(crate) fn lock_root(&mut self, source: &Source) {
        let s = &mut self.state;
        s.editor.root = RootAccess::Unlocked;
        if source.kind == SourceKind::LabelFile || !source.root.is_dir() {
            return;
        }
        s.editor.root = match RootLock::take(&source.root) {
            Ok(Taken::Held { lock, stale }) => {
                if let Some(h) = stale {
                    s.editor.message = Some(format!(
                        "took over the lock of an inspector that is gone (host {}, pid {})",
                        h.host, h.pid
                    ));
                }
                RootAccess::Held(lock)
            }
            Ok(Taken::Elsewhere(h)) => {
                let access = RootAccess::ReadOnly(h);
                s.error = access
                    .refusal()
                    .map(|why| format!("{}: {why}", source.root.display()));
                access
            }
            // The folder takes no lock file (a read-only root): saving will say so.
            Err(_) => RootAccess::Unlocked,
        };
    }
}
