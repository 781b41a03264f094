//! The inspector: a native eframe/egui application to audit labels, masks and camera
//! reprojections, and to edit them. The model the panels read is [`State`] (frames and loading,
//! display, probe, editing, selection, review); every panel owns its own state and answers with
//! [`Action`]s, which the app (`app/`) alone carries out. Folders hold the parts: `viewport/`,
//! `cameras/`, `edit/`, `select/`, `review/` and `panels/`; `messages` is what the UI and the loader's
//! threads send each other. Every algorithm lives in the libraries (`occ3d_core::inspect`,
//! `occ3d_core::edit`, `occ3d_render`).

#![forbid(unsafe_code)]

mod action;
mod app;
mod cameras;
mod display;
mod edit;
mod frames;
mod keys;
mod layer_state;
mod lidar_worker;
mod loader;
mod messages;
mod panel;
mod panels;
mod probe;
mod review;
mod select;
mod settings;
mod state;
mod viewport;

use std::path::PathBuf;
use std::time::Instant;

pub use action::{Action, ExportTarget};
pub use app::Inspector;
pub use cameras::CameraStrip;
pub use edit::panel::EditPanel;
pub use edit::view::EditAction;
pub use edit::{Brush, Editor, Pending, SceneStep, Scope, Tools};
pub use keys::Command;
pub use layer_state::{DiffMode, LayerState};
pub use select::panel::SelectionPanel;
pub use select::{SelectAction, SelectTool, Selecting};
pub use settings::{Settings, Theme};
pub use state::State;
pub use viewport::orbit::Orbit;

use occ3d_core::error::{Error, Result};

/// Where the bundled sample (the bundled scene's generated labels) lies inside a checkout.
pub const BUNDLED_SAMPLE: &str = "sample-scenes/synth-0001-occ3d";

/// The labels `cargo run --release` opens with no path: `OCC3D_STUDIO_SAMPLE` if set, else the
/// bundled sample of the checkout that holds the executable (`target/<profile>/` sits in it) or
/// the current folder. An installed binary far from any checkout gets an error saying how to
/// open something.
pub fn bundled_sample() -> Result<PathBuf> {
    if let Some(p) = std::env::var_os("OCC3D_STUDIO_SAMPLE") {
        return Ok(PathBuf::from(p));
    }
    let exe = std::env::current_exe().ok();
    let cwd = std::env::current_dir().ok();
    let starts = exe.iter().chain(cwd.iter());
    starts
        .flat_map(|p| p.ancestors().take(5))
        .map(|dir| dir.join(BUNDLED_SAMPLE))
        .find(|candidate| candidate.is_dir())
        .ok_or_else(|| {
            Error::Invalid(format!(
                "no path given and no bundled sample ({BUNDLED_SAMPLE}) beside the executable or \
                 in the current folder: pass labels or a root (`occ3d-studio view PATH`), run \
                 from a clone of the repository, or set OCC3D_STUDIO_SAMPLE"
            ))
        })
}

/// Opens the inspector window on `path`; fails with a clear message where there is no display.
pub fn run(path: PathBuf) -> Result<()> {
    let started = Instant::now();
    let has_display = ["DISPLAY", "WAYLAND_DISPLAY"]
        .iter()
        .any(|v| std::env::var_os(v).is_some_and(|s| !s.is_empty()));
    if !has_display {
        return Err(Error::Invalid(
            "no display (DISPLAY and WAYLAND_DISPLAY are unset): the inspector needs a window; \
             for images without one use `occ3d-studio render` (see --help)"
                .into(),
        ));
    }
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("Occ3D Studio")
            .with_inner_size([1400.0, 900.0]),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    eframe::run_native(
        "Occ3D Studio",
        options,
        Box::new(move |cc| Ok(Box::new(Inspector::new(cc, Some(path)).started_at(started)))),
    )
    .map_err(|e| Error::Invalid(format!("could not open the inspector window: {e}")))
}
