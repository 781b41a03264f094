//! The probe panel: the voxel under the pointer and the clicked voxel (index, metric centre,
//! class, mask states, GO instance, truth and prediction classes), what each camera and the LiDAR
//! make of the clicked one, its height above the ground and its distance from the voxel clicked
//! before, and the last error at its foot. Each block keeps room for the most
//! lines it can have, so that the panels below it stay put while the pointer moves.

use crate::action::Action;
use crate::panel::Panel;
use crate::probe::Lidar;
use crate::state::State;
use occ3d_core::inspect::measure::GROUND_SEARCH_VOXELS;
use occ3d_core::inspect::probe::{MAX_CAMERA_LINES, VoxelFacts};

/// The probe panel (it shows the state's [`crate::probe::Probe`]).
#[derive(Default)]
pub struct ProbePanel;

impl Panel for ProbePanel {
    fn show(&mut self, ui: &mut egui::Ui, state: &State) -> Vec<Action> {
        let probe = &state.probe;
        ui.heading("Voxel");
        facts(ui, "under the pointer", probe.hover(), "—");
        ui.separator();
        facts(ui, "clicked", probe.selected(), "click a voxel");
        for k in 0..MAX_CAMERA_LINES {
            ui.label(probe.cameras.lines.get(k).map_or(" ", String::as_str));
        }
        ui.label(match &probe.lidar {
            Lidar::Nothing => " ".to_string(),
            Lidar::Waiting(_) => "LiDAR: casting the keyframe's rays…".to_string(),
            Lidar::Report(r) => r.line(),
            Lidar::Failed(e) => format!("LiDAR: {e}"),
        });
        measures(ui, state);
        Vec::new()
    }
}

/// The clicked voxel's height above the ground and its distance from the voxel clicked before
/// (two lines, always there).
fn measures(ui: &mut egui::Ui, state: &State) {
    let probe = &state.probe;
    let search = state.frames.frame.as_ref().map_or(0.0, |f| {
        GROUND_SEARCH_VOXELS as f64 * f.label.grid.voxel_size[0]
    });
    ui.label(match (probe.selected(), &probe.height) {
        (None, _) => " ".to_string(),
        (Some(_), Some(h)) if h.beside > 0.0 => format!(
            "height above ground {:.2} m ({}, {:.1} m beside)",
            h.metres, h.ground, h.beside
        ),
        (Some(_), Some(h)) => format!("height above ground {:.2} m ({})", h.metres, h.ground),
        (Some(_), None) => format!("height above ground: no ground within {search:.1} m"),
    });
    ui.label(match probe.measured() {
        Some((d, _, _)) => format!(
            "from the previous click {:.2} m (horizontal {:.2}, vertical {:+.2})",
            d.total, d.horizontal, d.vertical
        ),
        None if probe.selected().is_some() => "click another voxel to measure".to_string(),
        None => " ".to_string(),
    });
}

fn facts(ui: &mut egui::Ui, title: &str, facts: Option<&VoxelFacts>, none: &str) {
    ui.label(egui::RichText::new(title).strong());
    let lines = facts.map_or_else(|| vec![none.to_string()], VoxelFacts::lines);
    for k in 0..VoxelFacts::MAX_LINES {
        ui.label(lines.get(k).map_or(" ", String::as_str));
    }
}

/// The last error, at the foot of the side panel (where its coming and going moves nothing).
pub fn error(ui: &mut egui::Ui, state: &State) {
    if let Some(e) = &state.error {
        ui.separator();
        ui.colored_label(egui::Color32::from_rgb(230, 80, 80), e);
    }
}
