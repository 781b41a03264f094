//! The class legend: colour, name and voxel count in this frame, show/hide and solo per class;
//! with the flow layer on, the flow key above them.

use super::flow_key::flow_key;
use crate::action::Action;
use crate::panel::Panel;
use crate::state::State;
use occ3d_core::format::thousands;
use occ3d_render::Layer;

/// The legend (it keeps no state of its own).
#[derive(Default)]
pub struct Legend;

impl Panel for Legend {
    fn show(&mut self, ui: &mut egui::Ui, app: &State) -> Vec<Action> {
        ui.heading("Classes");
        let (Some(frame), Some(before)) = (&app.frames.frame, &app.display.layers) else {
            return Vec::new();
        };
        let mut state = before.clone();
        let tax = frame.label.taxonomy();
        let counts = frame.stats.class_counts(tax.num_classes());
        let palette = state.palette(frame);
        if state.layer == Layer::Flow {
            flow_key(ui, &palette, frame.label.flow.is_some());
            ui.separator();
        }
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
        changed(before, state)
    }
}

/// The action of a legend or layers panel that edited a copy of the layer state.
pub fn changed(
    before: &crate::layer_state::LayerState,
    after: crate::layer_state::LayerState,
) -> Vec<Action> {
    if *before == after {
        Vec::new()
    } else {
        vec![Action::SetLayers(after)]
    }
}
