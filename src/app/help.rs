//! The help overlay: every shortcut and pointer gesture.

use super::Inspector;

/// `(keys, action)` for the overlay.
pub const SHORTCUTS: [(&str, &str); 22] = [
    ("Left drag", "orbit"),
    ("Right / middle / Shift + drag", "pan"),
    ("Wheel", "zoom"),
    (
        "W A S D",
        "fly forward / left / back / right (Shift: faster)",
    ),
    ("Q / E", "fly down / up"),
    ("B", "bird's-eye view on / off"),
    ("R", "reset the view"),
    (
        "← / → or PageUp / PageDown or P / N",
        "previous / next frame",
    ),
    ("1 / 2 / 3", "semantics / LiDAR mask / camera mask"),
    (
        "Click a voxel",
        "pin it in the inspector, highlight its general object",
    ),
    ("Click a camera", "enlarge it"),
    ("Ctrl+Shift+S", "export a screenshot"),
    (
        "Ctrl+S",
        "save the edits (keeps labels.orig.npz, writes the journal)",
    ),
    ("Ctrl+Z", "undo"),
    ("Ctrl+Shift+Z or Ctrl+Y", "redo"),
    ("Click (paint / erase on)", "paint or erase with the brush"),
    (
        "Ctrl + drag in bird's-eye view",
        "draw the region tool's box",
    ),
    ("Ctrl+O", "open a file"),
    ("Ctrl+Shift+O", "open a folder"),
    ("F1 or ?", "this help"),
    ("Legend: checkbox / solo", "hide a class / show only it"),
    ("Esc", "close this help"),
];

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
                for (keys, action) in SHORTCUTS {
                    ui.label(egui::RichText::new(keys).monospace());
                    ui.label(action);
                    ui.end_row();
                }
            });
        });
    app.show_help = open;
}
