//! The help overlay: every shortcut (from the key table of `keys`) and pointer gesture.

use super::Inspector;
use super::keys::{GESTURES, SHORTCUTS};

pub fn window(app: &mut Inspector, ctx: &egui::Context) {
    if ctx.input(|i| i.key_pressed(egui::Key::Escape)) {
        app.show_help = false;
    }
    let mut open = app.show_help;
    egui::Window::new("Shortcuts")
        .open(&mut open)
        .collapsible(false)
        .resizable(false)
        .show(ctx, |ui| {
            egui::Grid::new("shortcuts").striped(true).show(ui, |ui| {
                for s in SHORTCUTS {
                    ui.label(egui::RichText::new(s.keys_text()).monospace());
                    ui.label(s.help);
                    ui.end_row();
                }
                for (keys, action) in GESTURES {
                    ui.label(egui::RichText::new(*keys).monospace());
                    ui.label(*action);
                    ui.end_row();
                }
            });
        });
    app.show_help = open;
}
