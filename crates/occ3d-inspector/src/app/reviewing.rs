//! Reviewing frame by frame: the status keys set the shown frame's review status (saved at
//! once by the model, `occ3d_core::inspect::review`), and a key jumps to the next unreviewed
//! frame, in the review queue's order once it is filled.

use super::Inspector;
use occ3d_core::inspect::review::ReviewSession;
use occ3d_core::review::queue::QueueRow;
use occ3d_core::review::state::Status;

impl Inspector {
    /// The open root's review statuses (`None` for a lone label file).
    pub fn review(&self) -> Option<&ReviewSession> {
        self.state.review.as_ref()
    }

    /// The review queue's rows once measured, in the order shown.
    pub fn queue_rows(&self) -> Option<&[QueueRow]> {
        self.panels.queue.rows()
    }

    /// Whether the review queue is being measured.
    pub fn queue_filling(&self) -> bool {
        self.panels.queue.is_filling()
    }

    /// Sets the shown frame's status.
    pub(crate) fn set_review_status(&mut self, status: Status) {
        let (Some(review), Some(frame)) = (&mut self.state.review, &self.state.frames.frame) else {
            return;
        };
        if let Err(e) = review.set_status(frame.index, status) {
            self.state.error = Some(e.to_string());
        }
    }

    /// Shows the next unreviewed frame, if any: in the review queue's order once it is filled
    /// (sorted, within its scene filter), in frame order before.
    pub(crate) fn next_unreviewed(&mut self) {
        let shown = self.state.frames.shown();
        let next = shown.and_then(|i| self.unreviewed_after(i));
        if let Some(index) = next {
            self.go_to(index);
        }
    }

    /// The frame the next-unreviewed key shows after frame `index` (what the loader prefetches).
    pub(crate) fn unreviewed_after(&self, index: usize) -> Option<usize> {
        let review = self.state.review.as_ref()?;
        match self.panels.queue.order() {
            Some(order) => review.next_unreviewed_in(&order, index),
            None => review.next_unreviewed(index),
        }
    }
}
