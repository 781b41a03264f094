//! The screenshot export dialog (menu and Ctrl+Shift+S): the viewport's view or any camera, the
//! viewport's size and the file; the app renders and writes it (`app/export.rs`).

use std::path::PathBuf;

use crate::action::{Action, ExportTarget as Target};
use crate::panel::Panel;
use crate::state::State;

/// The export dialog's state.
pub struct ExportDialog {
    /// Shown.
    pub open: bool,
    /// What.
    pub target: Target,
    /// Viewport export size.
    pub width: u32,
    /// Viewport export size.
    pub height: u32,
    /// Output file.
    pub path: String,
    /// Result of the last export.
    pub message: Option<String>,
}

impl Default for ExportDialog {
    fn default() -> Self {
        ExportDialog {
            open: false,
            target: Target::Viewport,
            width: 1920,
            height: 1080,
            path: String::new(),
            message: None,
        }
    }
}

impl Panel for ExportDialog {
    fn show(&mut self, ui: &mut egui::Ui, state: &State) -> Vec<Action> {
        if !self.open {
            return Vec::new();
        }
        window(self, ui.ctx(), state).into_iter().collect()
    }
}

/// The window; the export asked for, if any.
fn window(d: &mut ExportDialog, ctx: &egui::Context, app: &State) -> Option<Action> {
    if d.path.is_empty() {
        let token = app
            .frames
            .frame
            .as_ref()
            .map_or("frame".into(), |f| f.frame.token.clone());
        let dir = std::env::current_dir().unwrap_or_default();
        d.path = dir.join(format!("occ3d-{token}.png")).display().to_string();
    }
    let cameras: Vec<String> = app
        .frames
        .frame
        .as_ref()
        .map(|f| f.cameras.iter().map(|c| c.camera.name.clone()).collect())
        .unwrap_or_default();
    let mut open = true;
    let mut save = false;
    let dialog = app.settings.file_dialog();
    egui::Window::new("Export screenshot")
        .open(&mut open)
        .show(ctx, |ui| {
            ui.radio_value(&mut d.target, Target::Viewport, "3D view");
            for (i, name) in cameras.iter().enumerate() {
                ui.radio_value(
                    &mut d.target,
                    Target::Camera(i),
                    format!("camera {name} (image size)"),
                );
            }
            if d.target == Target::Viewport {
                ui.horizontal(|ui| {
                    ui.add(
                        egui::DragValue::new(&mut d.width)
                            .range(16..=8192)
                            .prefix("width "),
                    );
                    ui.add(
                        egui::DragValue::new(&mut d.height)
                            .range(16..=8192)
                            .prefix("height "),
                    );
                });
            }
            ui.horizontal(|ui| {
                ui.text_edit_singleline(&mut d.path);
                if ui.button("Browse…").clicked()
                    && let Some(p) = dialog.add_filter("PNG", &["png"]).save_file()
                {
                    d.path = p.display().to_string();
                }
            });
            save = ui.button("Save PNG").clicked();
            if let Some(m) = &d.message {
                ui.label(m);
            }
        });
    d.open = open;
    save.then(|| Action::Export {
        target: d.target,
        size: [d.width, d.height],
        path: PathBuf::from(&d.path),
    })
}
