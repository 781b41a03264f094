//! The help overlay: every shortcut (from the key table of `keys`) and pointer gesture. It owns
//! whether it is open ([`Help`]).

use crate::action::Action;
use crate::keys::{GESTURES, SHORTCUTS};
use crate::panel::Panel;
use crate::state::State;

/// The help overlay.
#[derive(Default)]
pub struct Help {
    open: bool,
}

impl Help {
    /// Opens it, or closes it when open (F1).
    pub fn toggle(&mut self) {
        self.open = !self.open;
    }

    /// Opens it (the Help menu).
    pub fn open(&mut self) {
        self.open = true;
    }
}

impl Panel for Help {
    /// The window, when open; Escape closes it.
    fn show(&mut self, ui: &mut egui::Ui, _: &State) -> Vec<Action> {
        let ctx = ui.ctx();
        if ctx.input(|i| i.key_pressed(egui::Key::Escape)) {
            self.open = false;
        }
        egui::Window::new("Shortcuts")
            .open(&mut self.open)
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
        Vec::new()
    }
}
