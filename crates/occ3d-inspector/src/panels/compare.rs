//! The compare panel: which label set B the shown labels (A) are compared with (the originals
//! the first save kept, or another root or folder of the same frames), and how: B drawn instead
//! of A (the flicker, key V), B beside A from the same orbit, or the A vs B diff layer (in the
//! layers panel).

use crate::action::{Action, CompareAction};
use crate::panel::Panel;
use crate::state::State;

/// The compare panel (it keeps no state of its own).
#[derive(Default)]
pub struct ComparePanel;

impl Panel for ComparePanel {
    fn show(&mut self, ui: &mut egui::Ui, state: &State) -> Vec<Action> {
        let (Some(source), Some(frame)) = (&state.frames.source, &state.frames.frame) else {
            return Vec::new();
        };
        let mut asked = Vec::new();
        ui.heading("Compare");
        ui.horizontal_wrapped(|ui| {
            if ui.button("with originals").clicked() {
                asked.push(CompareAction::Originals);
            }
            if ui.button("with…").clicked() {
                asked.push(CompareAction::Pick);
            }
            if source.compare.is_some() && ui.button("stop").clicked() {
                asked.push(CompareAction::Stop);
            }
        });
        let Some(with) = &source.compare else {
            ui.weak("B: none");
            return asked.into_iter().map(Action::Compare).collect();
        };
        ui.label(format!("B: {}", with.name()));
        match &frame.compare {
            Ok(Some(_)) => {
                let d = &state.display;
                let mut show_b = d.show_b;
                if ui.checkbox(&mut show_b, "show B instead of A  V").changed() {
                    asked.push(CompareAction::Flicker);
                }
                let mut beside = d.side_by_side;
                if ui.checkbox(&mut beside, "A and B side by side").changed() {
                    asked.push(CompareAction::SideBySide(beside));
                }
            }
            Ok(None) => {
                ui.weak("B has no labels for this frame");
            }
            Err(e) => {
                ui.colored_label(egui::Color32::from_rgb(200, 60, 60), e);
            }
        }
        asked.into_iter().map(Action::Compare).collect()
    }
}
