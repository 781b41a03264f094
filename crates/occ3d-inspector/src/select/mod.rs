//! The selection tools' state: which tool the viewport's pointer draws with (box, lasso, the
//! region box's 3D gizmo), the
//! lasso's corners so far, the drawn selection (the library's [`Selection`], anchored to the
//! global frame) and what it holds on the shown keyframe: its voxels and their count by class.
//! A dragged rectangle is followed by `drag.rs`. The selection panel (`panel.rs`) sets the filter and asks for operations, the viewport's
//! tools (`viewport/select_tools.rs`) draw the shapes; the app carries both out
//! (`app/selecting.rs`).

pub mod drag;
pub mod panel;

use std::sync::Arc;

use occ3d_core::edit::selection::{Combine, Region, SelectFilter, Selection};
use occ3d_core::edit::selection_op::SelectionOp;
use occ3d_core::geometry::Pose;

/// What a primary drag or click in the bird's-eye view draws.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SelectTool {
    /// Nothing: the pointer orbits and probes.
    #[default]
    Off,
    /// A drag draws a box, between the z-slice's heights.
    Box,
    /// Clicks place corners; a double click (or Enter) closes the polygon.
    Lasso,
    /// The region tool's box drawn in 3D with handles that move and resize it; on release it
    /// is the selection's gizmo shape (`viewport/gizmo.rs`).
    Gizmo,
}

impl SelectTool {
    /// Whether it draws shapes with the pointer (in bird's-eye view and on the enlarged camera),
    /// so that clicks there do not probe.
    pub fn draws_outlines(self) -> bool {
        matches!(self, SelectTool::Box | SelectTool::Lasso)
    }
}

/// The selection state of the shown keyframe.
#[derive(Clone, Debug)]
pub struct Selecting {
    /// The tool in use.
    pub tool: SelectTool,
    /// The lasso's corners so far, in the shown keyframe's ego frame (metres).
    pub lasso: Vec<[f64; 2]>,
    /// The drawn shapes and the filter.
    pub selection: Selection,
    /// The selected voxels of the shown keyframe (flat, ascending).
    pub voxels: Arc<Vec<u32>>,
    /// Their count by class id, ascending.
    pub counts: Vec<(u8, usize)>,
    /// The scene the selection was drawn in: it is kept across that scene's keyframes when the
    /// scope is the scene, dropped otherwise.
    pub scene: Option<String>,
    /// The shown keyframe's ego -> global pose (the identity when the source has none): shapes
    /// drawn now are anchored with it, and drawn shapes are carried into its frame.
    pub pose: Pose,
    /// How long evaluating the selection on the shown keyframe took, milliseconds.
    pub took_ms: f64,
    /// Shapes drawn on a camera image take every voxel their rays pass ("through"), not only
    /// the first one each ray meets among those drawn.
    pub through: bool,
    /// Which of the selection's shapes the gizmo's box is: its releases edit that shape in
    /// place. None until the gizmo is first released, or once that shape was dropped.
    pub gizmo_shape: Option<usize>,
}

impl Default for Selecting {
    fn default() -> Self {
        Selecting {
            tool: SelectTool::Off,
            lasso: Vec::new(),
            selection: Selection::default(),
            voxels: Arc::default(),
            counts: Vec::new(),
            scene: None,
            pose: Pose::IDENTITY,
            took_ms: 0.0,
            through: false,
            gizmo_shape: None,
        }
    }
}

impl Selecting {
    /// Whether anything is selected on the shown keyframe.
    pub fn is_empty(&self) -> bool {
        self.voxels.is_empty()
    }
}

/// A change to the selection or an operation on it.
#[derive(Clone, Debug, PartialEq)]
pub enum SelectAction {
    /// Draw with this tool.
    Tool(SelectTool),
    /// A shape drawn in the shown keyframe's ego frame.
    Draw(Box<Region>, Combine),
    /// A lasso corner (ego metres).
    LassoCorner([f64; 2]),
    /// Close the lasso into a shape.
    LassoClose(Combine),
    /// Drop the open lasso.
    LassoCancel,
    /// A polygon drawn on camera `camera`'s enlarged image (pixels): its frustum, or the voxels
    /// it covers first, as `Selecting::through` says.
    DrawOnCamera {
        /// The camera's index in the frame.
        camera: usize,
        /// Corners, image pixels.
        polygon: Vec<[f64; 2]>,
        /// How it joins the selection.
        combine: Combine,
    },
    /// Select the region tool's box.
    SelectRegionBox(Combine),
    /// The gizmo was released: the region tool's box becomes the gizmo's shape (the first time
    /// added to the selection, then edited in place).
    GizmoBox,
    /// Camera shapes select through (or first hits only).
    Through(bool),
    /// The filter changed.
    Filter(SelectFilter),
    /// Select nothing.
    Clear,
    /// Do this to the selected voxels (in the keyframe or the scene, as the scope says).
    Operate(SelectionOp),
    /// Refine inside the selection, with the region tool's parameters, as a preview.
    Refine,
}

/// The combination the held modifiers ask for: Shift adds, Ctrl (Cmd) subtracts.
pub fn combine_of(modifiers: egui::Modifiers) -> Combine {
    if modifiers.shift {
        Combine::Add
    } else if modifiers.command {
        Combine::Subtract
    } else {
        Combine::Replace
    }
}
