//! The inspector's editing state: the document of the shown frame, the region preview, the
//! question waiting about unsaved edits, the scene's tracked objects, the planned scene edit
//! and the scene history, the open root's lock, and the tools' options. The edit panel (`panel.rs`, with its scene
//! section) shows it through an [`EditView`] and asks for [`view::EditAction`]s; the dialogs
//! (`dialogs.rs`) ask about unsaved edits; the app carries both out (`app/editing.rs`).

pub mod dialogs;
pub mod panel;
mod scene_panel;
pub mod view;

use occ3d_core::edit::brush::BrushShape;
use occ3d_core::edit::diff::DiffCounts;
use occ3d_core::edit::scene_history::{SceneEdit, SceneHistory};
use occ3d_core::edit::{Document, EditCommand};
use occ3d_core::inspect::LoadedFrame;
use occ3d_core::inspect::root_lock::{Holder, RootLock};
use occ3d_core::inspect::tracks::SceneObjects;
use occ3d_core::label::OccLabel;
use occ3d_core::pipeline::config::RefineConfig;
use std::sync::Arc;
use view::{EditView, SceneView};

/// The paint tool's mode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Brush {
    /// Clicks inspect.
    #[default]
    Off,
    /// Clicks set the brush class.
    Paint,
    /// Clicks free voxels.
    Erase,
}

/// Which way an edit step moved the label.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Step {
    /// An apply or a redo.
    Forwards,
    /// An undo.
    Backwards,
}

/// What waits for the user's answer about unsaved edits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pending {
    /// Switch to this frame.
    Frame(usize),
    /// Close the window.
    Quit,
}

/// A refined region shown as a diff before it is applied.
pub struct RegionPreview {
    /// The command to apply.
    pub command: EditCommand,
    /// The label as it would be.
    pub label: OccLabel,
    /// Added, removed and relabelled voxels.
    pub counts: DiffCounts,
}

/// The options of the editing tools, set in the edit panel and used by the viewport's clicks
/// and the region tool.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tools {
    /// Paint mode.
    pub brush: Brush,
    /// Which voxels a stroke covers: radius, pierce, protected classes, camera-visible only.
    pub shape: BrushShape,
    /// Class painted.
    pub class: u8,
    /// Region box, voxel indices (inclusive).
    pub region: ([usize; 3], [usize; 3]),
    /// Refinement parameters of the region tool.
    pub refine: RefineConfig,
    /// Whether edits are made in the shown keyframe or planned for its whole scene.
    pub scope: Scope,
}

/// Editing state of the inspector.
#[derive(Default)]
pub struct Editor {
    /// The document of the shown frame, once edited.
    pub doc: Option<Document>,
    /// Selected general object.
    pub go_selected: Option<u16>,
    /// The taxonomy and grid the region and class choices were made for: a frame of another
    /// kind resets them.
    pub(crate) made_for: Option<(&'static str, [usize; 3])>,
    /// The previewed region result.
    pub preview: Option<RegionPreview>,
    /// A question about unsaved edits.
    pub pending: Option<Pending>,
    /// General objects marked reviewed in the saved journal (before the frame is edited).
    pub(crate) saved_reviewed: std::collections::BTreeSet<u16>,
    /// An autosave exists for the shown frame: offer recovery.
    pub offer_recovery: bool,
    /// Result of the last action.
    pub message: Option<String>,
    /// The shown scene's general objects tracked across its keyframes (as saved).
    pub(crate) objects: Option<Arc<SceneObjects>>,
    /// The scene whose objects were asked for (or answered).
    pub(crate) objects_asked: Option<String>,
    /// A scene edit planned and shown as a preview, not applied yet.
    pub scene_plan: Option<SceneEdit>,
    /// The scene edits applied in this session, undone and redone whole.
    pub scene_history: SceneHistory,
    /// The open root's lock: held, or held by another inspector (the root is read-only here).
    pub root: RootAccess,
}

/// Whether this window may edit the open root.
#[derive(Debug, Default)]
pub enum RootAccess {
    /// No lock (a lone file, or a root whose folder takes no lock file).
    #[default]
    Unlocked,
    /// This window holds the root's lock.
    Held(RootLock),
    /// Another inspector holds it: nothing is edited here.
    ReadOnly(Holder),
}

impl RootAccess {
    /// Why edits are refused, if they are.
    pub fn refusal(&self) -> Option<String> {
        match self {
            RootAccess::ReadOnly(h) => Some(format!(
                "read-only: the root is open in another inspector (host {}, pid {}); close it \
                 there to edit here",
                h.host, h.pid
            )),
            _ => None,
        }
    }
}

impl Editor {
    /// Whether the shown frame has unsaved edits.
    pub fn is_dirty(&self) -> bool {
        self.doc.as_ref().is_some_and(|d| d.session.is_dirty())
    }

    /// The instances marked reviewed (journaled with the edits, so they persist): the edit
    /// session's once the frame is edited, the saved journal's before.
    pub fn reviewed(&self) -> &std::collections::BTreeSet<u16> {
        match &self.doc {
            Some(doc) => doc.reviewed(),
            None => &self.saved_reviewed,
        }
    }

    /// Takes the tracked objects of `scene` when they are the ones asked for last.
    pub(crate) fn objects_tracked(&mut self, scene: &str, objects: Option<Arc<SceneObjects>>) {
        if self.objects_asked.as_deref() == Some(scene) {
            self.objects = objects;
        }
    }

    /// The tracked objects of `scene`, when they are known.
    pub(crate) fn scene_objects(&self, scene: &str) -> Option<&SceneObjects> {
        self.objects.as_deref().filter(|o| o.scene == scene)
    }

    /// The saved labels changed: track the scene's objects again.
    pub(crate) fn retrack(&mut self) {
        self.objects_asked = None;
    }

    /// What the edit panel shows of `frame`, whose clicked voxel is `clicked` and whose scene
    /// has `keyframes` (or cannot take scene edits, for the reason given).
    pub(crate) fn view<'a>(
        &'a self,
        frame: &'a LoadedFrame,
        clicked: Option<usize>,
        keyframes: std::result::Result<usize, &'static str>,
    ) -> EditView<'a> {
        let objects = self
            .scene_objects(&frame.frame.scene)
            .map(|o| (o, frame.index));
        EditView {
            objects,
            label: &frame.label,
            instances: frame.stats.instances(),
            session: self.doc.as_ref().map(|d| &d.session),
            dirty: self.is_dirty(),
            reviewed: self.reviewed(),
            selected: self.go_selected,
            preview: self.preview.as_ref().map(|p| p.counts),
            refinable: refinable(Some(frame)),
            clicked,
            message: self.message.as_deref(),
            scene: SceneView {
                keyframes,
                plan: self.scene_plan.as_ref(),
                history: &self.scene_history,
                shown: &frame.frame.token,
            },
        }
    }
}

/// Whether region refinement can run on `frame`, or why not.
pub(crate) fn refinable(frame: Option<&LoadedFrame>) -> std::result::Result<(), &'static str> {
    match frame {
        None => Err("no frame loaded"),
        Some(f) if !f.cameras.iter().any(|c| c.mask.is_some()) => Err(
            "only labels are loaded: refinement needs the scene's cameras and 2D masks (open a generate output beside its scene)",
        ),
        Some(_) => Ok(()),
    }
}

/// The region tool's starting box on a grid of `dims`: the central tenth of the columns, every
/// height (voxels 90..=110 x 90..=110 x 0..=15 on the 200x200x16 grid).
pub(crate) fn central_region(dims: [usize; 3]) -> ([usize; 3], [usize; 3]) {
    let lo = |n: usize| n * 9 / 20;
    let hi = |n: usize| (n * 11 / 20).min(n - 1);
    (
        [lo(dims[0]), lo(dims[1]), 0],
        [hi(dims[0]), hi(dims[1]), dims[2] - 1],
    )
}

/// Which keyframes an edit is made in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Scope {
    /// The shown keyframe only.
    #[default]
    Keyframe,
    /// Every keyframe of the shown one's scene (planned, previewed, then applied).
    Scene,
}

/// Which way the scene history moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SceneStep {
    /// Apply the previewed scene edit.
    Apply,
    /// Undo the last scene edit in every keyframe it changed.
    Undo,
    /// Redo the last undone scene edit.
    Redo,
}

impl SceneStep {
    /// The past tense, for the panel's message.
    pub fn done(self) -> &'static str {
        match self {
            SceneStep::Apply => "applied",
            SceneStep::Undo => "undid",
            SceneStep::Redo => "redid",
        }
    }
}

/// The user's answer to a question of `dialogs`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Answer {
    /// Save the unsaved edits, then go on.
    Save,
    /// Drop the unsaved edits, then go on.
    Discard,
    /// Stay on the frame.
    Cancel,
    /// Recover the autosaved session.
    Recover,
    /// Delete the autosaved session.
    DiscardRecovery,
}
