//! The panels around the viewport, each a [`crate::panel::Panel`] in a file of its own: the menu
//! bar, the status bar, the navigator, the layers, the legend and the comparison on the left, the probe on the
//! right, and the help and export windows. With the camera strip, the selection and edit panels,
//! the dialogs and the review queue (in their own folders), [`Panels`] holds every panel's own
//! state.

pub mod compare;
pub mod export;
pub mod flow_key;
pub mod help;
pub mod layers;
pub mod legend;
pub mod menu;
pub mod navigator;
pub mod probe;
pub mod status_bar;

use crate::cameras::CameraStrip;
use crate::edit::dialogs::Dialogs;
use crate::edit::panel::EditPanel;
use crate::review::queue::QueuePanel;
use crate::select::panel::SelectionPanel;

/// Every panel, by where it sits.
#[derive(Default)]
pub struct Panels {
    /// The menu bar.
    pub menu: menu::Menu,
    /// The status bar.
    pub status: status_bar::StatusBar,
    /// Left: the frames.
    pub navigator: navigator::Navigator,
    /// Left: the layers.
    pub layers: layers::LayersPanel,
    /// Left: the classes.
    pub legend: legend::Legend,
    /// Left: the label set compared with.
    pub compare: compare::ComparePanel,
    /// Right: the probed voxels.
    pub probe: probe::ProbePanel,
    /// Right: the selection tools.
    pub selection: SelectionPanel,
    /// Right: the editing tools.
    pub edit: EditPanel,
    /// Bottom: the camera strip.
    pub cameras: CameraStrip,
    /// Window: the shortcut overlay.
    pub help: help::Help,
    /// Window: the screenshot export.
    pub export: export::ExportDialog,
    /// Window: the review queue.
    pub queue: QueuePanel,
    /// Modal: the questions about unsaved edits and autosaves.
    pub dialogs: Dialogs,
}
