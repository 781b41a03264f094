//! What the viewport shows: the layer, hidden and solo classes, the z-slice, the diff mode and
//! the palette style, turned into the renderer's `LayerOptions` and palette.

use occ3d_core::grid::Dense3;
use occ3d_core::inspect::LoadedFrame;
use occ3d_render::layers::{OFFICIAL_UNOBSERVED_FLOOR, muted_palette};
use occ3d_render::{Layer, LayerOptions, palette};

/// Which difference the viewport draws instead of the layer.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum DiffMode {
    /// None: the layer itself.
    #[default]
    Off,
    /// Generated labels against the exact truth (synthetic scenes).
    TruthVsLabels,
    /// A prediction against the ground truth.
    PredictionVsGt,
    /// The shown labels (A) against the label set they are compared with (B): A only, B only,
    /// class changed.
    AgainstB,
}

/// The viewport's display state (kept across frame switches).
#[derive(Clone, Debug, PartialEq)]
pub struct LayerState {
    /// Semantics, LiDAR mask, camera mask or flow.
    pub layer: Layer,
    /// Hidden classes by id.
    pub hidden: [bool; 32],
    /// Only this class is drawn.
    pub solo: Option<u8>,
    /// Mask layers: free unobserved voxels drawn only as the grid floor.
    pub floor_only: bool,
    /// Inclusive z index range drawn.
    pub z_range: (usize, usize),
    /// Difference mode.
    pub diff: DiffMode,
    /// Muted background classes.
    pub muted: bool,
    /// Voxels drawn highlighted (the clicked voxel's general object).
    pub highlight: Option<Dense3<u8>>,
}

impl LayerState {
    /// Defaults for a grid `nz` voxels tall.
    pub fn new(layer: Layer, floor_only: bool, muted: bool, nz: usize) -> LayerState {
        LayerState {
            layer,
            hidden: [false; 32],
            solo: None,
            floor_only,
            z_range: (0, nz.saturating_sub(1)),
            diff: DiffMode::Off,
            muted,
            highlight: None,
        }
    }

    /// Whether class `c` is drawn.
    pub fn visible(&self, c: u8) -> bool {
        match self.solo {
            Some(s) => s == c,
            None => !self.hidden.get(c as usize).copied().unwrap_or(false),
        }
    }

    /// The renderer options for `frame` (a diff whose data is missing draws the layer).
    pub fn options<'a>(&'a self, frame: &'a LoadedFrame) -> LayerOptions<'a> {
        let n = frame.label.taxonomy().num_classes() as u8;
        let diff_against = match self.diff {
            DiffMode::Off => None,
            DiffMode::TruthVsLabels => frame.truth.as_ref().map(|t| &t.semantics),
            DiffMode::PredictionVsGt => frame.prediction.as_ref(),
            DiffMode::AgainstB => frame
                .compare
                .as_ref()
                .ok()
                .and_then(|b| b.as_ref())
                .map(|b| &b.semantics),
        };
        LayerOptions {
            layer: self.layer,
            hidden_classes: (0..n).filter(|&c| !self.visible(c)).collect(),
            z_range: Some(self.z_range),
            highlight: self.highlight.as_ref(),
            diff_against,
            flow: frame.label.flow.as_deref(),
            unobserved_free_layers: self.floor_only.then_some(OFFICIAL_UNOBSERVED_FLOOR),
        }
    }

    /// The palette for `frame`.
    pub fn palette(&self, frame: &LoadedFrame) -> [[u8; 4]; 256] {
        if self.muted {
            muted_palette(&frame.label)
        } else {
            palette(&frame.label)
        }
    }
}
