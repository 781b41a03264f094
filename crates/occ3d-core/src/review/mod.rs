//! Reviewing a whole root: each keyframe's review status and note, kept in one file per root
//! ([`state`]), and the review queue — every keyframe with its status and the measures that tell
//! where to look first, cached beside the labels and recomputed when a label changes
//! ([`queue`]), among them, for generated roots, the quality measures of `check` ([`quality`]),
//! and with a prediction folder, each keyframe's prediction mIoU ([`prediction`]).

pub mod prediction;
pub mod quality;
pub mod queue;
pub mod state;
