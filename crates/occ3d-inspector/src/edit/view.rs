//! What the edit panel reads and what it asks for: the borrowed [`EditView`] of one pass (with
//! its scene section's [`SceneView`]) and the [`EditAction`]s the app carries out. The panel and
//! the editing state both use these types and not each other.

use std::collections::BTreeSet;

use super::SceneStep;
use occ3d_core::edit::diff::DiffCounts;
use occ3d_core::edit::scene_history::{SceneEdit, SceneHistory};
use occ3d_core::edit::{EditCommand, EditSession};
use occ3d_core::inspect::instances::InstanceInfo;
use occ3d_core::inspect::tracks::SceneObjects;
use occ3d_core::label::OccLabel;

/// What the panel shows, borrowed from the app for one pass.
pub struct EditView<'a> {
    /// The shown label.
    pub label: &'a OccLabel,
    /// Its general-object instances.
    pub instances: Vec<InstanceInfo>,
    /// The edit session, once the frame was edited.
    pub session: Option<&'a EditSession>,
    /// Unsaved edits exist.
    pub dirty: bool,
    /// Instances marked reviewed.
    pub reviewed: &'a BTreeSet<u16>,
    /// The selected instance.
    pub selected: Option<u16>,
    /// The previewed region's counts.
    pub preview: Option<DiffCounts>,
    /// Whether region refinement can run, or why not.
    pub refinable: Result<(), &'static str>,
    /// Flat index of the clicked voxel.
    pub clicked: Option<usize>,
    /// The result of the last action.
    pub message: Option<&'a str>,
    /// The scene's tracked general objects and the shown frame's index among the source's.
    pub objects: Option<(&'a SceneObjects, usize)>,
    /// The scope, the previewed scene edit and the scene history.
    pub scene: SceneView<'a>,
}

/// A change the panel asks for.
#[derive(Clone, Debug, PartialEq)]
pub enum EditAction {
    /// Undo the last edit.
    Undo,
    /// Redo the last undone edit.
    Redo,
    /// Save the frame's edits.
    Save,
    /// Apply `command` as `tool`.
    Edit {
        /// The tool's name in the history.
        tool: &'static str,
        /// The edit.
        command: EditCommand,
    },
    /// Select (highlight and frame) this general object.
    Select(u16),
    /// Split off the part of this instance inside the region box.
    SplitOff(u16),
    /// Relabel the connected component of this voxel.
    RelabelComponent {
        /// Flat index of the clicked voxel.
        flat: usize,
        /// The new class.
        class: u8,
    },
    /// Refine the region box as a preview.
    PreviewRegion,
    /// Apply the preview.
    ApplyPreview,
    /// Drop the preview.
    DiscardPreview,
    /// Apply the previewed scene edit, or undo or redo one.
    Scene(SceneStep),
    /// Drop the previewed scene edit.
    DiscardScenePlan,
}

/// What the scene section shows.
pub struct SceneView<'a> {
    /// The scene's keyframe count, or why a scene edit cannot be made here.
    pub keyframes: Result<usize, &'static str>,
    /// The previewed scene edit.
    pub plan: Option<&'a SceneEdit>,
    /// The scene edits of this session.
    pub history: &'a SceneHistory,
    /// The shown keyframe's token, marked in the preview.
    pub shown: &'a str,
}
