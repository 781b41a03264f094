//! Everything that changes the inspector's state, as one enum: what the panels, the viewport,
//! the keys and the dialogs ask for, and what tests drive. `app/apply.rs` carries each out.

use std::path::PathBuf;

use super::edit::view::EditAction;
use super::edit::{Answer, Tools};
use super::keys::Command;
use super::layer_state::LayerState;
use super::select::SelectAction;
use super::settings::Theme;
use super::viewport::orbit::Orbit;
use occ3d_core::inspect::probe::VoxelFacts;

/// A change to the inspector's state.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// What a shortcut does (the menu's entries are the same commands).
    Command(Command),
    /// Open labels, a folder of them or a root.
    Open(PathBuf),
    /// Pick a folder of predictions for the open source (a file dialog).
    PickPredictions,
    /// Show frame `index`, asking first about unsaved edits.
    GoTo(usize),
    /// Show the frame this many frames away.
    Step(isize),
    /// The layers, classes, z-slice or diff changed.
    SetLayers(LayerState),
    /// The window theme.
    SetTheme(Theme),
    /// Ground and background drawn muted.
    SetMuted(bool),
    /// Bird's-eye view on or off.
    SetBev(bool),
    /// Voxel opacity over the camera images.
    SetOpacity(f32),
    /// The viewport's orbit moved (drag, pan, zoom).
    SetOrbit(Orbit),
    /// Fly the orbit (forward, right, up; metres), the WASD/QE keys.
    Fly([f64; 3]),
    /// Open the shortcut overlay.
    ShowHelp,
    /// Open the review queue.
    OpenQueue,
    /// Close the window (asking first about unsaved edits).
    Quit,
    /// The voxel under the pointer (or none).
    Hover(Option<VoxelFacts>),
    /// A click in the viewport on voxel `flat` (or on nothing): probe it, or paint with the
    /// brush.
    Click(Option<usize>),
    /// The region tool's box, voxel indices (inclusive).
    SetRegion([usize; 3], [usize; 3]),
    /// The editing tools' options changed.
    SetTools(Box<Tools>),
    /// What the edit panel asks for.
    Edit(EditAction),
    /// Compare the shown labels with another label set, or stop.
    Compare(CompareAction),
    /// What the selection panel or a selection tool asks for.
    Select(SelectAction),
    /// The answer to a question about unsaved edits or an autosave.
    Answer(Answer),
    /// Write a screenshot of `target` (`size` for the viewport) to `path`.
    Export {
        /// The viewport or a camera.
        target: ExportTarget,
        /// Width and height for the viewport's view.
        size: [u32; 2],
        /// The PNG written.
        path: PathBuf,
    },
    /// The viewport submitted the draw of the frame switched to.
    FirstDrawSubmitted,
    /// Show this error.
    Error(String),
}

/// What the compare panel and the flicker key ask for.
#[derive(Clone, Debug, PartialEq)]
pub enum CompareAction {
    /// B: each label's original (`labels.orig.npz`, or the file itself until the first save).
    Originals,
    /// B: a root or folder picked in a file dialog.
    Pick,
    /// B: the root or folder at this path.
    Open(PathBuf),
    /// No B.
    Stop,
    /// Draw B instead of A, or A again.
    Flicker,
    /// Draw B beside A.
    SideBySide(bool),
}

/// What a screenshot shows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ExportTarget {
    /// The 3D viewport's view.
    #[default]
    Viewport,
    /// Camera `i` of the frame, with the reprojection over its image.
    Camera(usize),
}
