//! The edit model, free of any UI: commands on a label ([`EditCommand`]) with sparse deltas,
//! undo/redo ([`EditSession`]), the replayable journal, safe saving ([`Document`]) and the
//! region refinement tool's library half.

pub mod brush;
pub mod command;
pub mod component;
pub mod delta;
pub mod diff;
pub mod document;
pub mod journal;
pub mod region;
pub mod session;
pub mod voxel_box;

pub use command::{EditCommand, Mask};
pub use document::Document;
pub use session::EditSession;
