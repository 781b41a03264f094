//! Keeping what is drawn in step with the shown frame: the scene rebuilt after a change of frame
//! or layers (or patched voxel by voxel after an edit), the camera tiles marked for rendering
//! again, the highlighted object (a general object or a boxed object's voxels), and the camera strip's renders of each pass.

use super::Inspector;
use crate::action::Action;
use occ3d_core::edit::component::connected_component;
use occ3d_core::inspect::LoadedFrame;
use occ3d_core::inspect::instances::cameras_seeing;

impl Inspector {
    /// Rebuilds the display codes after a change of frame or layers.
    pub(crate) fn refresh_scene(&mut self) {
        let s = &mut self.state;
        let preview = s.editor.preview.as_ref().map(|p| &p.label);
        if s.display.refresh(s.frames.frame.as_ref(), preview) {
            self.panels.cameras.mark_dirty();
        }
    }

    /// After an edit changed `voxels` of the shown label: only their display codes and bricks
    /// are rewritten.
    pub(crate) fn scene_follow_edit(&mut self, voxels: Vec<u32>) {
        let s = &mut self.state;
        if s.display.follow_edit(s.frames.frame.as_ref(), voxels) {
            self.panels.cameras.mark_dirty();
        }
    }

    /// Highlights the object of voxel `flat` (none for `None`) in the viewport and marks the
    /// cameras that see it: its general object, or for a voxel of a boxed class (a car, a
    /// pedestrian) the 26-connected voxels of its class; the background classes highlight
    /// nothing.
    pub(crate) fn highlight_object(&mut self, flat: Option<usize>) {
        let Some(frame) = &self.state.frames.frame else {
            return;
        };
        let label = &frame.label;
        let go = flat.and_then(|f| label.go_instances.as_ref().map(|g| g.as_slice()[f]));
        match (go, flat) {
            (Some(id), _) if id != 0 => self.highlight_instance(Some(id)),
            (_, Some(f))
                if !label
                    .taxonomy()
                    .is_unboxed_static(label.semantics.as_slice()[f]) =>
            {
                let voxels = connected_component(&label.semantics, f);
                self.highlight(|display, frame| {
                    display.highlight_voxels(frame, &voxels);
                })
            }
            _ => self.highlight_instance(None),
        }
    }

    /// Highlights general object `id` (none for `None` or 0) in the viewport and marks the
    /// cameras that see it.
    pub(crate) fn highlight_instance(&mut self, id: Option<u16>) {
        self.highlight(|display, frame| {
            display.highlight(frame, id);
        })
    }

    /// Sets the highlight with `set` and marks the cameras that see it; a selection's highlight
    /// stays until it is cleared.
    fn highlight(&mut self, set: impl FnOnce(&mut crate::display::Display, &LoadedFrame)) {
        let s = &mut self.state;
        let Some(frame) = &s.frames.frame else { return };
        if s.display.layers.is_none() || !s.selecting.is_empty() {
            return;
        }
        set(&mut s.display, frame);
        let cameras: Vec<_> = frame.cameras.iter().map(|c| c.camera.clone()).collect();
        let sees = match s.display.layers.as_ref().and_then(|l| l.highlight.as_ref()) {
            Some(mask) => cameras_seeing(&frame.label.grid, mask, &cameras),
            None => vec![false; cameras.len()],
        };
        self.panels.cameras.set_highlight(sees);
    }

    /// The camera strip's renders of this pass (a tile, the enlarged camera, whose pointer's
    /// actions are returned).
    pub(crate) fn camera_renders(&mut self, ctx: &egui::Context) -> Vec<Action> {
        let s = &self.state;
        let (Some(frame), Some(scene), Some(off)) =
            (&s.frames.frame, &s.display.scene, &mut self.offscreen)
        else {
            return Vec::new();
        };
        let opacity = s.settings.overlay_opacity;
        let first_draw_pending = s.frames.drawn.is_some();
        let cameras = &mut self.panels.cameras;
        let tile = cameras.refresh(ctx, (frame, scene, off), opacity, first_draw_pending);
        let enlarged = cameras.enlarged_window(ctx, s, (scene, off));
        match tile.and(enlarged) {
            Ok(actions) => actions,
            Err(e) => vec![Action::Error(e.to_string())],
        }
    }
}
