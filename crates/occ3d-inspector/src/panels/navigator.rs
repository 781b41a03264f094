//! The frame navigator: scene list, previous/next, a frame slider, the frame's token, and its
//! review status with the progress of its scene and root (keys O / F / X / U set it, J jumps to
//! the next unreviewed frame).

use crate::action::Action;
use crate::panel::Panel;
use crate::review::status_text;
use crate::state::State;

/// The navigator (it keeps no state of its own).
#[derive(Default)]
pub struct Navigator;

impl Panel for Navigator {
    fn show(&mut self, ui: &mut egui::Ui, state: &State) -> Vec<Action> {
        let mut actions = Vec::new();
        ui.heading("Frames");
        let Some(source) = &state.frames.source else {
            ui.label("no source open");
            return actions;
        };
        let current = state.frames.current().unwrap_or(0);
        let scenes = source.scenes();
        if scenes.len() > 1 || scenes.first().is_some_and(|s| !s.is_empty()) {
            let scene = source
                .frames
                .get(current)
                .map(|f| f.scene.clone())
                .unwrap_or_default();
            egui::ComboBox::from_label("scene")
                .selected_text(scene.clone())
                .show_ui(ui, |ui| {
                    for s in &scenes {
                        if ui.selectable_label(*s == scene, s).clicked()
                            && let Some(i) = source.first_frame_of(s)
                        {
                            actions.push(Action::GoTo(i));
                        }
                    }
                });
        }
        ui.horizontal(|ui| {
            if ui.button("< Previous").clicked() {
                actions.push(Action::Step(-1));
            }
            if ui.button("Next >").clicked() {
                actions.push(Action::Step(1));
            }
        });
        let n = source.frames.len();
        if n > 1 {
            let mut index = current;
            let slider = egui::Slider::new(&mut index, 0..=n - 1)
                .text("frame")
                .custom_formatter(|v, _| format!("{}", v as usize + 1));
            if ui.add(slider).changed() {
                actions.push(Action::GoTo(index));
            }
        }
        if let Some(f) = source.frames.get(current) {
            ui.label(egui::RichText::new(&f.token).monospace().small());
        }
        if let (Some(review), Some(index)) = (&state.review, state.frames.shown()) {
            ui.horizontal(|ui| {
                ui.label(status_text(review, index));
                if ui.small_button("queue").clicked() {
                    actions.push(Action::OpenQueue);
                }
            });
        }
        actions
    }
}
