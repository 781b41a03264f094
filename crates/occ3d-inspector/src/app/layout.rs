//! One UI pass: the loader's replies and the keys first, then the panels laid out around the
//! viewport (menu and status bars, the left and right side panels, the camera strip, the
//! windows), each panel's actions applied as soon as it has been shown.

use super::Inspector;
use crate::action::Action;
use crate::cameras::CameraStrip;
use crate::edit::Pending;
use crate::keys;
use crate::panel::Panel;
use crate::panels::probe;

impl Inspector {
    /// The pass.
    pub(crate) fn pass(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        self.finish_switch();
        if ctx.input(|i| i.viewport().close_requested()) && self.state.is_dirty() {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
            self.state.editor.pending = Some(Pending::Quit);
        }
        self.receive();
        self.ask_when_idle();
        let keyed = key_actions(&ctx);
        self.apply_all(&ctx, keyed);
        self.refresh_scene();
        let (state, p) = (&self.state, &mut self.panels);
        let mut actions = p.menu.show(ui, state);
        actions.extend(p.status.show(ui, state));
        self.apply_all(&ctx, actions);
        let (state, p) = (&self.state, &mut self.panels);
        let mut actions = Vec::new();
        egui::Panel::left("navigator")
            .resizable(true)
            .default_size(250.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    actions.extend(p.navigator.show(ui, state));
                    ui.separator();
                    actions.extend(p.layers.show(ui, state));
                    ui.separator();
                    actions.extend(p.legend.show(ui, state));
                    ui.separator();
                    actions.extend(p.compare.show(ui, state));
                });
            });
        egui::Panel::right("inspector")
            .resizable(true)
            .default_size(300.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    actions.extend(p.probe.show(ui, state));
                    ui.separator();
                    actions.extend(p.selection.show(ui, state));
                    ui.separator();
                    actions.extend(p.edit.show(ui, state));
                    probe::error(ui, state);
                });
            });
        if CameraStrip::wanted(state) {
            egui::Panel::bottom("cameras")
                .resizable(true)
                .default_size(370.0)
                .show(ui, |ui| actions.extend(p.cameras.show(ui, state)));
        }
        self.apply_all(&ctx, actions);
        self.receive_requested_frame();
        let (state, viewport) = (&self.state, &mut self.viewport);
        let actions = egui::CentralPanel::default()
            .show(ui, |ui| viewport.show(ui, state))
            .inner;
        self.apply_all(&ctx, actions);
        self.refresh_scene();
        let mut actions = self.camera_renders(&ctx);
        let (state, p) = (&self.state, &mut self.panels);
        actions.extend(p.export.show(ui, state));
        actions.extend(p.queue.show(ui, state));
        actions.extend(p.help.show(ui, state));
        actions.extend(p.dialogs.show(ui, state));
        self.apply_all(&ctx, actions);
    }
}

/// The shortcuts pressed in this pass, and the flight of the held WASD / QE keys.
fn key_actions(ctx: &egui::Context) -> Vec<Action> {
    if ctx.egui_wants_keyboard_input() {
        return Vec::new();
    }
    let mut actions = Vec::new();
    let mut fly = [0.0f64; 3];
    ctx.input(|i| {
        for e in &i.events {
            if let egui::Event::Key {
                key,
                pressed: true,
                modifiers,
                ..
            } = e
            {
                actions.extend(keys::command_for(*key, *modifiers).map(Action::Command));
            }
        }
        if !i.modifiers.command {
            let speed = if i.modifiers.shift { 4.0 } else { 1.0 };
            let held = |k| if i.key_down(k) { 1.0 } else { 0.0 };
            let dt = i.stable_dt.min(0.1) as f64 * 15.0 * speed;
            fly[0] = (held(egui::Key::W) - held(egui::Key::S)) * dt;
            fly[1] = (held(egui::Key::D) - held(egui::Key::A)) * dt;
            fly[2] = (held(egui::Key::E) - held(egui::Key::Q)) * dt;
        }
    });
    if fly != [0.0; 3] {
        actions.push(Action::Fly(fly));
    }
    actions
}
