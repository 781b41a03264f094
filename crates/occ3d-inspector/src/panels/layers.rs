//! The layers panel: semantics / LiDAR mask / camera mask / flow, free-unobserved display, the
//! z-slice, and the truth and prediction diffs when their data is loaded.

use super::legend::changed;
use crate::action::Action;
use crate::layer_state::DiffMode;
use crate::panel::Panel;
use crate::state::State;
use occ3d_render::Layer;

/// The layers panel (it keeps no state of its own).
#[derive(Default)]
pub struct LayersPanel;

impl Panel for LayersPanel {
    fn show(&mut self, ui: &mut egui::Ui, app: &State) -> Vec<Action> {
        ui.heading("Layers");
        let frame = app.frames.frame.as_ref();
        let has_truth = frame.is_some_and(|f| f.truth.is_some());
        let has_prediction = frame.is_some_and(|f| f.prediction.is_some());
        let has_b = frame.is_some_and(|f| matches!(f.compare, Ok(Some(_))));
        let has_flow = frame.is_some_and(|f| f.label.flow.is_some());
        let Some(before) = &app.display.layers else {
            ui.label("no frame loaded");
            return Vec::new();
        };
        let mut state = before.clone();
        ui.radio_value(&mut state.layer, Layer::Semantics, "Semantics  1");
        ui.radio_value(&mut state.layer, Layer::LidarMask, "LiDAR mask  2");
        ui.radio_value(&mut state.layer, Layer::CameraMask, "Camera mask  3");
        ui.add_enabled_ui(has_flow, |ui| {
            ui.radio_value(&mut state.layer, Layer::Flow, "Flow  4")
                .on_disabled_hover_text("this label has no flow");
        });
        if let Some(f) = frame.filter(|f| !f.masks_from_file) {
            ui.label(format!(
                "{} files have no visibility masks: every voxel not ignored is shown observed",
                f.format
            ));
        }
        ui.checkbox(&mut state.floor_only, "Free unobserved as floor only");
        let nz = frame.map_or(1, |f| f.label.grid.dims[2]);
        let (mut lo, mut hi) = state.z_range;
        ui.add(egui::Slider::new(&mut lo, 0..=nz - 1).text("z from"));
        ui.add(egui::Slider::new(&mut hi, 0..=nz - 1).text("z to"));
        state.z_range = (lo.min(hi), hi.max(lo));
        ui.label("Diff");
        ui.radio_value(&mut state.diff, DiffMode::Off, "off");
        ui.add_enabled_ui(has_truth, |ui| {
            ui.radio_value(&mut state.diff, DiffMode::TruthVsLabels, "labels vs truth")
                .on_disabled_hover_text("no truth for this frame");
        });
        ui.add_enabled_ui(has_prediction, |ui| {
            ui.radio_value(
                &mut state.diff,
                DiffMode::PredictionVsGt,
                "prediction vs GT",
            )
            .on_disabled_hover_text("File > Open predictions folder");
        });
        ui.add_enabled_ui(has_b, |ui| {
            ui.radio_value(&mut state.diff, DiffMode::AgainstB, "A vs B")
                .on_disabled_hover_text("Compare: choose a label set B");
        });
        match state.diff {
            DiffMode::Off => {}
            DiffMode::AgainstB => {
                ui.label("green A only · red B only · yellow class changed");
            }
            _ => {
                ui.label("green added · red removed · yellow relabelled");
            }
        }
        changed(before, state)
    }
}
