//! The inspector's model, split by what owns each part: the settings, the frames and their
//! loading, the display, the probed voxels, the editing state and tools, the selection, the review statuses
//! and the last error. Panels read it (`&State`) and answer with actions; only the app
//! (`app/`) changes it.

use super::display::Display;
use super::edit::{Editor, Tools};
use super::frames::Frames;
use super::probe::Probe;
use super::select::Selecting;
use super::settings::Settings;
use occ3d_core::inspect::review::ReviewSession;

/// The model the panels read.
pub struct State {
    /// Persisted settings.
    pub settings: Settings,
    /// The open source, the frame shown and its loading.
    pub frames: Frames,
    /// What the viewport and the cameras draw.
    pub display: Display,
    /// The voxel under the pointer and the clicked one.
    pub probe: Probe,
    /// The editing state of the shown frame and its scene.
    pub editor: Editor,
    /// The editing tools' options (the edit panel sets them, the viewport's clicks use them).
    pub tools: Tools,
    /// The selection tool, the drawn selection and its voxels on the shown keyframe.
    pub selecting: Selecting,
    /// The review statuses of the open root's frames.
    pub review: Option<ReviewSession>,
    /// The error shown, if any.
    pub error: Option<String>,
}

impl State {
    /// Whether the shown frame has unsaved edits.
    pub fn is_dirty(&self) -> bool {
        self.editor.is_dirty()
    }

    /// The z-slice's heights on the shown frame's grid, metres: from the bottom of its lowest
    /// voxel to the top of its highest (the whole grid before the layers are set).
    pub fn slice_heights(&self) -> Option<[f64; 2]> {
        let g = &self.frames.frame.as_ref()?.label.grid;
        let (lo, hi) = self
            .display
            .layers
            .as_ref()
            .map_or((0, g.dims[2] - 1), |l| l.z_range);
        let z = |k: usize| g.min[2] + k as f64 * g.voxel_size[2];
        Some([z(lo), z(hi + 1)])
    }

    /// How many keyframes the shown frame's scene has, when a scene edit can be planned there
    /// (every keyframe's ego pose is known), or why not.
    pub fn scene_scope(&self) -> std::result::Result<usize, &'static str> {
        let (Some(source), Some(frame)) = (&self.frames.source, &self.frames.frame) else {
            return Err("no frame loaded");
        };
        source
            .scene_keyframe_count(&frame.frame.scene)
            .ok_or("scene edits need every keyframe's ego pose (a root with annotations.json)")
    }
}
