//! The hover/click inspector: the voxel under the pointer and the clicked voxel (index, metric
//! centre, class, mask states, GO instance, truth and prediction classes). Each block keeps room
//! for the most lines it can have, so that the panels below it stay put while the pointer moves.

use super::Inspector;
use occ3d_core::inspect::probe::VoxelFacts;

fn facts(ui: &mut egui::Ui, title: &str, facts: Option<&VoxelFacts>, none: &str) {
    ui.label(egui::RichText::new(title).strong());
    let lines = facts.map_or_else(|| vec![none.to_string()], VoxelFacts::lines);
    for k in 0..VoxelFacts::MAX_LINES {
        ui.label(lines.get(k).map_or(" ", String::as_str));
    }
}

pub fn show(app: &Inspector, ui: &mut egui::Ui) {
    ui.heading("Voxel");
    let (hover, selected) = app.probes();
    facts(ui, "under the pointer", hover, "—");
    ui.separator();
    facts(ui, "clicked", selected, "click a voxel");
}

/// The last error, at the foot of the panel (where its coming and going moves nothing).
pub fn error(app: &Inspector, ui: &mut egui::Ui) {
    if let Some(e) = app.error() {
        ui.separator();
        ui.colored_label(egui::Color32::from_rgb(230, 80, 80), e);
    }
}
