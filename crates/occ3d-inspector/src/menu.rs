//! The menu bar: File (open a file, a folder or predictions; export a screenshot; quit), View
//! (theme, palette, BEV, reset) and Help.

use super::{Inspector, Theme};

pub fn show(app: &mut Inspector, ui: &mut egui::Ui) {
    egui::Panel::top("menu").show(ui, |ui| {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                if ui.button("Open labels file…").clicked() {
                    ui.close();
                    if let Some(p) = app.file_dialog().add_filter("npz", &["npz"]).pick_file() {
                        app.open(p);
                    }
                }
                if ui.button("Open folder…").clicked() {
                    ui.close();
                    if let Some(p) = app.file_dialog().pick_folder() {
                        app.open(p);
                    }
                }
                let can_predict = app.source.is_some();
                if ui
                    .add_enabled(can_predict, egui::Button::new("Open predictions folder…"))
                    .clicked()
                {
                    ui.close();
                    if let (Some(dir), Some(source)) =
                        (app.file_dialog().pick_folder(), app.source.clone())
                    {
                        let index = app.frame.as_ref().map_or(0, |f| f.index);
                        app.wanted = Some((index, std::time::Instant::now()));
                        app.loader
                            .send(super::Request::Predictions(source, dir, index));
                    }
                }
                ui.separator();
                if ui.button("Export screenshot…  Ctrl+Shift+S").clicked() {
                    ui.close();
                    app.export.open = true;
                }
                ui.separator();
                if ui.button("Quit").clicked() {
                    ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
                }
            });
            ui.menu_button("View", |ui| {
                let mut theme = app.settings.theme;
                ui.radio_value(&mut theme, Theme::Dark, "Dark theme");
                ui.radio_value(&mut theme, Theme::Light, "Light theme");
                if theme != app.settings.theme {
                    app.settings.theme = theme;
                    app.apply_theme(ui.ctx());
                }
                if ui
                    .checkbox(
                        &mut app.settings.muted_background,
                        "Muted background palette",
                    )
                    .changed()
                {
                    if let Some(l) = &mut app.layers {
                        l.muted = app.settings.muted_background;
                    }
                    app.layers_changed();
                }
                ui.separator();
                ui.checkbox(&mut app.orbit.bev, "Bird's-eye view  B");
                if ui.button("Reset view  R").clicked() {
                    app.orbit = super::Orbit {
                        bev: app.orbit.bev,
                        ..Default::default()
                    };
                }
            });
            ui.menu_button("Help", |ui| {
                if ui.button("Shortcuts  F1").clicked() {
                    ui.close();
                    app.help.show();
                }
            });
        });
    });
}
