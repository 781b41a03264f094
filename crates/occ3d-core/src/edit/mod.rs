//! The edit model, free of any UI: commands on a label ([`EditCommand`]) with sparse deltas,
//! undo/redo ([`EditSession`]), the replayable journal, safe saving ([`Document`]) and the
//! region refinement tool's library half, selections drawn in the view ([`selection`]) and what
//! can be done to them ([`selection_op`]), and scene edits: one keyframe's static edit carried to
//! every keyframe of its scene ([`carry`]) and undone as one ([`scene_history`]).

pub mod brush;
pub mod carry;
pub mod command;
pub mod component;
pub mod delta;
pub mod diff;
pub mod document;
pub mod journal;
pub mod region;
pub mod scene_history;
pub mod selection;
pub mod selection_op;
pub mod session;
pub mod voxel_box;

pub use command::{EditCommand, Mask};
pub use document::Document;
pub use session::EditSession;
