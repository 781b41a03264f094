//! The layers panel: semantics / LiDAR mask / camera mask, free-unobserved display, the
//! z-slice, and the truth and prediction diffs when their data is loaded.

use super::{DiffMode, Inspector};
use occ3d_render::Layer;

pub fn show(app: &mut Inspector, ui: &mut egui::Ui) {
    ui.heading("Layers");
    let has_truth = app.frame.as_ref().is_some_and(|f| f.truth.is_some());
    let has_prediction = app.frame.as_ref().is_some_and(|f| f.prediction.is_some());
    let Some(state) = &mut app.layers else {
        ui.label("no frame loaded");
        return;
    };
    let before = state.clone();
    ui.radio_value(&mut state.layer, Layer::Semantics, "Semantics  1");
    ui.radio_value(&mut state.layer, Layer::LidarMask, "LiDAR mask  2");
    ui.radio_value(&mut state.layer, Layer::CameraMask, "Camera mask  3");
    ui.checkbox(&mut state.floor_only, "Free unobserved as floor only");
    let nz = app.frame.as_ref().map_or(1, |f| f.label.grid.dims[2]);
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
    if state.diff != DiffMode::Off {
        ui.label("green added · red removed · yellow relabelled");
    }
    if *state != before {
        app.settings.default_layer = state.layer;
        app.settings.unobserved_floor_only = state.floor_only;
        app.layers_changed();
    }
}
