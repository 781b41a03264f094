//! The modal questions about edits: unsaved edits before switching frame or quitting, and
//! recovery of an autosaved session. They only ask; the app acts on the answer.

use super::Answer;
use crate::action::Action;
use crate::panel::Panel;
use crate::state::State;

/// The questions (they keep no state of their own: the editing state says which is due).
#[derive(Default)]
pub struct Dialogs;

impl Panel for Dialogs {
    fn show(&mut self, ui: &mut egui::Ui, state: &State) -> Vec<Action> {
        let (unsaved, recovery) = (state.editor.pending.is_some(), state.editor.offer_recovery);
        ask(ui.ctx(), unsaved, recovery)
            .map(Action::Answer)
            .into_iter()
            .collect()
    }
}

/// Shows the question that is due (unsaved edits first); returns the answer once given.
fn ask(ctx: &egui::Context, unsaved: bool, recovery: bool) -> Option<Answer> {
    let mut answer = None;
    let mut button = |ui: &mut egui::Ui, text: &str, a: Answer| {
        if ui.button(text).clicked() {
            answer = Some(a);
        }
    };
    if unsaved {
        egui::Modal::new(egui::Id::unique("unsaved")).show(ctx, |ui| {
            ui.heading("Unsaved edits");
            ui.label("This frame has edits that are not saved.");
            ui.horizontal(|ui| {
                button(ui, "Save", Answer::Save);
                button(ui, "Discard", Answer::Discard);
                button(ui, "Cancel", Answer::Cancel);
            });
        });
    } else if recovery {
        egui::Modal::new(egui::Id::unique("recover")).show(ctx, |ui| {
            ui.heading("Recover unsaved edits?");
            ui.label("An earlier session left unsaved edits of this frame (autosaved journal).");
            ui.horizontal(|ui| {
                button(ui, "Recover", Answer::Recover);
                button(ui, "Discard them", Answer::DiscardRecovery);
            });
        });
    }
    answer
}
