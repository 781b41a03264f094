//! What the viewport and the cameras draw: the orbit, the layer state, and the scene (the grid
//! of display codes and the palette) rebuilt from the shown frame when either changes, or
//! patched voxel by voxel after an edit; the compared label set B drawn instead (the flicker) or
//! beside (its own scene, drawn from the same orbit).

use std::sync::Arc;

use super::layer_state::{DiffMode, LayerState};
use super::settings::Settings;
use super::viewport::gpu::{Scene, SceneEdit};
use super::viewport::orbit::Orbit;
use occ3d_core::grid::Dense3;
use occ3d_core::inspect::LoadedFrame;
use occ3d_core::inspect::instances::highlight_mask;
use occ3d_core::label::OccLabel;
use occ3d_render::{display_codes, update_display_codes};

/// The display state.
#[derive(Default)]
pub struct Display {
    /// Where the viewport looks from (kept across frame switches).
    pub orbit: Orbit,
    /// Layer, classes, z-slice and diff (kept across frames of one grid).
    pub layers: Option<LayerState>,
    /// What the renderers draw.
    pub scene: Option<Scene>,
    /// The version the next scene change gets.
    version: u64,
    /// The frame or the layers changed: the scene is rebuilt before the next draw.
    pub dirty: bool,
    /// The label set compared with (B) is drawn instead of the shown labels (A): the flicker.
    pub show_b: bool,
    /// B is drawn beside A, from the same orbit.
    pub side_by_side: bool,
    /// B's scene, for the side-by-side view.
    pub b_scene: Option<Scene>,
}

impl Display {
    /// A new frame is shown: the layers are kept when the grid is alike, else made from the
    /// settings' defaults; no general object stays highlighted.
    pub fn frame_changed(&mut self, old: Option<&LoadedFrame>, new: &LoadedFrame, s: &Settings) {
        let nz = new.label.grid.dims[2];
        let keep = self.layers.as_ref().is_some_and(|l| {
            l.z_range.1 < nz && old.is_some_and(|f| f.label.grid.dims == new.label.grid.dims)
        });
        if !keep {
            let l = LayerState::new(
                s.default_layer,
                s.unobserved_floor_only,
                s.muted_background,
                nz,
            );
            self.layers = Some(l);
        }
        if let Some(l) = &mut self.layers {
            l.highlight = None;
        }
        self.dirty = true;
    }

    /// Rebuilds the scene after a change of frame or layers; `preview` (a refined region) is
    /// drawn as its difference to the frame's label. Whether the scene changed.
    pub fn refresh(&mut self, frame: Option<&LoadedFrame>, preview: Option<&OccLabel>) -> bool {
        if !self.dirty {
            return false;
        }
        self.dirty = false;
        let (Some(frame), Some(layers)) = (frame, &self.layers) else {
            return false;
        };
        self.version += 1;
        let b = frame.compare.as_ref().ok().and_then(|b| b.as_ref());
        let codes = match (preview, b.filter(|_| self.show_b)) {
            (Some(label), _) => {
                let mut options = layers.options(frame);
                options.diff_against = Some(&frame.label.semantics);
                display_codes(label, &options)
            }
            (None, Some(b)) => {
                let mut options = layers.options(frame);
                if layers.diff == DiffMode::AgainstB {
                    options.diff_against = Some(&frame.label.semantics);
                }
                display_codes(b, &options)
            }
            (None, None) => display_codes(&frame.label, &layers.options(frame)),
        };
        let palette = Arc::new(layers.palette(frame));
        self.scene = Some(Scene {
            version: self.version,
            grid: frame.label.grid,
            codes: Arc::new(codes),
            palette: palette.clone(),
            edit: None,
        });
        self.b_scene = b.filter(|_| self.side_by_side).map(|b| {
            let mut options = layers.options(frame);
            options.diff_against =
                (layers.diff == DiffMode::AgainstB).then_some(&frame.label.semantics);
            Scene {
                version: self.version,
                grid: b.grid,
                codes: Arc::new(display_codes(b, &options)),
                palette,
                edit: None,
            }
        });
        true
    }

    /// After an edit changed `voxels` of the shown label: their display codes only are
    /// recomputed, and the renderers rewrite only their bricks. A change of layers still
    /// pending rebuilds the scene instead. Whether the scene changed now.
    pub fn follow_edit(&mut self, frame: Option<&LoadedFrame>, voxels: Vec<u32>) -> bool {
        let (Some(frame), Some(layers), Some(scene)) = (frame, &self.layers, &mut self.scene)
        else {
            self.dirty = true;
            return false;
        };
        // B drawn, or drawn beside: its codes come from its own label, rebuild them all.
        if self.dirty || self.show_b || self.b_scene.is_some() {
            self.dirty = true;
            return false;
        }
        let codes = Arc::make_mut(&mut scene.codes);
        update_display_codes(codes, &frame.label, &layers.options(frame), &voxels);
        self.version += 1;
        scene.edit = Some(SceneEdit {
            since: scene.version,
            voxels: Arc::new(voxels),
        });
        scene.version = self.version;
        true
    }

    /// Highlights the voxels `voxels` (flat) of `frame`: a selection (none when empty).
    pub fn highlight_voxels(&mut self, frame: &LoadedFrame, voxels: &[u32]) {
        let Some(state) = self.layers.as_mut() else {
            return;
        };
        state.highlight = (!voxels.is_empty()).then(|| {
            let mut mask = Dense3::filled(frame.label.grid.dims, 0u8);
            let m = mask.as_mut_slice();
            for &v in voxels {
                m[v as usize] = 1;
            }
            mask
        });
        self.dirty = true;
    }

    /// Highlights general object `id` of `frame` (none for `None` or 0); the mask drawn.
    pub fn highlight(&mut self, frame: &LoadedFrame, id: Option<u16>) -> Option<&Dense3<u8>> {
        let state = self.layers.as_mut()?;
        state.highlight = id.and_then(|id| highlight_mask(&frame.label, id));
        self.dirty = true;
        state.highlight.as_ref()
    }
}
