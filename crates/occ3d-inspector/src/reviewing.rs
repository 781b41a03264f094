//! Reviewing frame by frame: the status keys set the shown frame's review status (saved at
//! once by the model, `occ3d_core::inspect::review`), a key jumps to the next unreviewed frame,
//! and the navigator shows the frame's status and the progress of its scene and root, with a
//! button that opens the review queue (`queue_panel.rs`).

use super::Inspector;
use occ3d_core::inspect::review::ReviewSession;
use occ3d_core::review::queue::QueueRow;
use occ3d_core::review::state::Status;

impl Inspector {
    /// The open root's review statuses (`None` for a lone label file).
    pub fn review(&self) -> Option<&ReviewSession> {
        self.review.as_ref()
    }

    /// Opens the review queue window.
    pub fn open_queue(&mut self) {
        self.queue.open = true;
    }

    /// The review queue's rows once measured, in the order shown.
    pub fn queue_rows(&self) -> Option<&[QueueRow]> {
        self.queue.rows()
    }

    /// Whether the review queue is being measured.
    pub fn queue_filling(&self) -> bool {
        self.queue.is_filling()
    }

    /// Sets the shown frame's status.
    pub(super) fn set_review_status(&mut self, status: Status) {
        let (Some(review), Some(frame)) = (&mut self.review, &self.frame) else {
            return;
        };
        if let Err(e) = review.set_status(frame.index, status) {
            self.error = Some(e.to_string());
        }
    }

    /// Shows the next unreviewed frame, if any: in the review queue's order once it is filled
    /// (sorted, within its scene filter), in frame order before.
    pub(super) fn next_unreviewed(&mut self) {
        let next = self
            .frame
            .as_ref()
            .and_then(|f| self.unreviewed_after(f.index));
        if let Some(index) = next {
            self.go_to(index);
        }
    }

    /// The frame the next-unreviewed key shows after frame `index` (what the loader prefetches).
    pub(super) fn unreviewed_after(&self, index: usize) -> Option<usize> {
        let review = self.review.as_ref()?;
        match self.queue.order() {
            Some(order) => review.next_unreviewed_in(&order, index),
            None => review.next_unreviewed(index),
        }
    }
}

/// The navigator's review line for frame `index`: "needs fix · reviewed 3/40 · all 9/850"
/// (the scene's frames, then the root's).
pub fn status_text(review: &ReviewSession, index: usize) -> String {
    let (all, scene) = review.progress(index);
    let status = review.review(index).status.name().replace('_', " ");
    format!(
        "{status} · reviewed {}/{} · all {}/{}",
        scene.reviewed, scene.total, all.reviewed, all.total
    )
}
