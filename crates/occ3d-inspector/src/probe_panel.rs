//! The hover/click inspector: the voxel under the pointer and the clicked voxel (index, metric
//! centre, class, mask states, GO instance, truth and prediction classes).

use super::Inspector;
use occ3d_core::inspect::probe::VoxelFacts;

fn facts(ui: &mut egui::Ui, title: &str, facts: Option<&VoxelFacts>, none: &str) {
    ui.label(egui::RichText::new(title).strong());
    match facts {
        Some(f) => {
            for line in f.lines() {
                ui.label(line);
            }
        }
        None => {
            ui.label(none);
        }
    }
}

pub fn show(app: &Inspector, ui: &mut egui::Ui) {
    ui.heading("Voxel");
    let (hover, selected) = app.probes();
    facts(ui, "under the pointer", hover, "—");
    ui.separator();
    facts(ui, "clicked", selected, "click a voxel");
    if let Some(e) = app.error() {
        ui.separator();
        ui.colored_label(egui::Color32::from_rgb(230, 80, 80), e);
    }
}
