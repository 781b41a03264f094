//! The class legend: colour, name and voxel count in this frame, show/hide and solo per class.

use super::Inspector;
use occ3d_core::format::thousands;

pub fn show(app: &mut Inspector, ui: &mut egui::Ui) {
    ui.heading("Classes");
    let (Some(frame), Some(state)) = (&app.frame, &mut app.layers) else {
        return;
    };
    let tax = frame.label.taxonomy();
    let counts = frame.stats.class_counts(tax.num_classes());
    let palette = state.palette(frame);
    let before = state.clone();
    egui::Grid::new("legend")
        .num_columns(4)
        .striped(true)
        .show(ui, |ui| {
            for class in tax.classes.iter().take(tax.num_scored()) {
                let id = class.id as usize;
                let [r, g, b, _] = palette[id + 1];
                let (rect, _) =
                    ui.allocate_exact_size(egui::vec2(14.0, 14.0), egui::Sense::hover());
                ui.painter()
                    .rect_filled(rect, 2.0, egui::Color32::from_rgb(r, g, b));
                let mut shown = !state.hidden[id];
                ui.checkbox(&mut shown, class.name);
                state.hidden[id] = !shown;
                ui.label(thousands(counts[id]));
                let solo = state.solo == Some(class.id);
                if ui.selectable_label(solo, "solo").clicked() {
                    state.solo = if solo { None } else { Some(class.id) };
                }
                ui.end_row();
            }
        });
    ui.horizontal(|ui| {
        if ui.button("Show all").clicked() {
            state.hidden = [false; 32];
            state.solo = None;
        }
        if ui.button("Hide all").clicked() {
            state.hidden = [true; 32];
            state.solo = None;
        }
    });
    if *state != before {
        app.layers_changed();
    }
}
