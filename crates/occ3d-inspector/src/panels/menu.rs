//! The menu bar: File (open a file, a folder or predictions; export a screenshot; quit), View
//! (theme, palette, BEV, reset) and Help.

use crate::action::Action;
use crate::keys::Command;
use crate::panel::Panel;
use crate::settings::Theme;
use crate::state::State;

/// The menu bar (it keeps no state of its own).
#[derive(Default)]
pub struct Menu;

impl Panel for Menu {
    fn show(&mut self, ui: &mut egui::Ui, state: &State) -> Vec<Action> {
        let mut actions = Vec::new();
        egui::Panel::top("menu").show(ui, |ui| {
            egui::MenuBar::new().ui(ui, |ui| {
                ui.menu_button("File", |ui| file(ui, state, &mut actions));
                ui.menu_button("View", |ui| view(ui, state, &mut actions));
                ui.menu_button("Help", |ui| {
                    if ui.button("Shortcuts  F1").clicked() {
                        ui.close();
                        actions.push(Action::ShowHelp);
                    }
                });
            });
        });
        actions
    }
}

fn file(ui: &mut egui::Ui, state: &State, actions: &mut Vec<Action>) {
    let mut entry = |ui: &mut egui::Ui, enabled: bool, text: &str, action: Action| {
        if ui.add_enabled(enabled, egui::Button::new(text)).clicked() {
            ui.close();
            actions.push(action);
        }
    };
    entry(
        ui,
        true,
        "Open labels file…",
        Action::Command(Command::OpenFile),
    );
    entry(
        ui,
        true,
        "Open folder…",
        Action::Command(Command::OpenFolder),
    );
    let can_predict = state.frames.source.is_some();
    entry(
        ui,
        can_predict,
        "Open predictions folder…",
        Action::PickPredictions,
    );
    ui.separator();
    let export = Action::Command(Command::Screenshot);
    entry(ui, true, "Export screenshot…  Ctrl+Shift+S", export);
    ui.separator();
    entry(ui, true, "Quit", Action::Quit);
}

fn view(ui: &mut egui::Ui, state: &State, actions: &mut Vec<Action>) {
    let settings = &state.settings;
    let mut theme = settings.theme;
    ui.radio_value(&mut theme, Theme::Dark, "Dark theme");
    ui.radio_value(&mut theme, Theme::Light, "Light theme");
    if theme != settings.theme {
        actions.push(Action::SetTheme(theme));
    }
    let mut muted = settings.muted_background;
    if ui
        .checkbox(&mut muted, "Muted background palette")
        .changed()
    {
        actions.push(Action::SetMuted(muted));
    }
    ui.separator();
    let mut bev = state.display.orbit.bev;
    if ui.checkbox(&mut bev, "Bird's-eye view  B").changed() {
        actions.push(Action::SetBev(bev));
    }
    if ui.button("Reset view  R").clicked() {
        actions.push(Action::Command(Command::ResetView));
    }
}
