//! Reviewing in the inspector: the review queue window (`queue.rs`) and the navigator's review
//! line. The statuses themselves are the model's (`occ3d_core::inspect::review`); the app sets
//! them (`app/reviewing.rs`).

pub mod queue;

use occ3d_core::inspect::review::ReviewSession;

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
