//! Keeping what is drawn in step with the shown frame: the scene rebuilt after a change of frame
//! or layers (or patched voxel by voxel after an edit), the camera tiles marked for rendering
//! again, the highlighted general object, and the camera strip's renders of each pass.

use super::Inspector;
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

    /// Highlights general object `id` (none for `None` or 0) in the viewport and marks the
    /// cameras that see it.
    pub(crate) fn highlight_instance(&mut self, id: Option<u16>) {
        let s = &mut self.state;
        let Some(frame) = &s.frames.frame else { return };
        // A selection's highlight stays until it is cleared.
        if s.display.layers.is_none() || !s.selecting.is_empty() {
            return;
        }
        let cameras: Vec<_> = frame.cameras.iter().map(|c| c.camera.clone()).collect();
        let sees = match s.display.highlight(frame, id) {
            Some(mask) => cameras_seeing(&frame.label.grid, mask, &cameras),
            None => vec![false; cameras.len()],
        };
        self.panels.cameras.set_highlight(sees);
    }

    /// The camera strip's renders of this pass (a tile, the enlarged camera).
    pub(crate) fn camera_renders(&mut self, ctx: &egui::Context) {
        let s = &self.state;
        let (Some(frame), Some(scene), Some(off)) =
            (&s.frames.frame, &s.display.scene, &mut self.offscreen)
        else {
            return;
        };
        let opacity = s.settings.overlay_opacity;
        let first_draw_pending = s.frames.drawn.is_some();
        let cameras = &mut self.panels.cameras;
        let tile = cameras.refresh(ctx, (frame, scene, off), opacity, first_draw_pending);
        let enlarged = cameras.enlarged_window(ctx, (frame, scene, off), opacity);
        if let Err(e) = tile.and(enlarged) {
            self.state.error = Some(e.to_string());
        }
    }
}
