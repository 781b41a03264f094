//! The hover/click inspector: the voxel under the pointer and the clicked voxel (index, metric
//! centre, class, mask states, GO instance, truth and prediction classes).

use super::Inspector;

pub fn show(app: &Inspector, ui: &mut egui::Ui) {
    ui.heading("Voxel");
    let (hover, selected) = app.probes();
    ui.label(egui::RichText::new("under the pointer").strong());
    match hover {
        Some(f) => {
            for line in f.lines() {
                ui.label(line);
            }
        }
        None => {
            ui.label("—");
        }
    }
    ui.separator();
    ui.label(egui::RichText::new("clicked").strong());
    match selected {
        Some(f) => {
            for line in f.lines() {
                ui.label(line);
            }
        }
        None => {
            ui.label("click a voxel");
        }
    }
    if let Some(e) = app.error() {
        ui.separator();
        ui.colored_label(egui::Color32::from_rgb(230, 80, 80), e);
    }
}
