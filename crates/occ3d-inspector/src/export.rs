//! Screenshot export (menu and Ctrl+Shift+S): the viewport's view or any camera, at a chosen
//! resolution, through the same offscreen renderer as headless mode, written as PNG.

use std::path::{Path, PathBuf};

use super::Inspector;
use occ3d_core::io::png::save_png;
use occ3d_render::View;

/// What to export.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Target {
    /// The 3D viewport's view.
    #[default]
    Viewport,
    /// Camera `i` of the frame, with the reprojection over its image.
    Camera(usize),
}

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

pub fn window(app: &mut Inspector, ctx: &egui::Context) {
    if !app.export.open {
        return;
    }
    if app.export.path.is_empty() {
        let token = app
            .frame
            .as_ref()
            .map_or("frame".into(), |f| f.frame.token.clone());
        let dir = std::env::current_dir().unwrap_or_default();
        app.export.path = dir.join(format!("occ3d-{token}.png")).display().to_string();
    }
    let cameras: Vec<String> = app
        .frame
        .as_ref()
        .map(|f| f.cameras.iter().map(|c| c.camera.name.clone()).collect())
        .unwrap_or_default();
    let mut open = true;
    let mut save = false;
    let dialog = app.file_dialog();
    let d = &mut app.export;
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
    app.export.open = open;
    if save {
        let (path, target, size) = (
            PathBuf::from(&app.export.path),
            app.export.target,
            [app.export.width, app.export.height],
        );
        app.export.message = Some(match app.export_png(&path, target, size) {
            Ok(p) => format!("wrote {}", p.display()),
            Err(e) => format!("error: {e}"),
        });
    }
}

impl Inspector {
    /// Renders `target` (the viewport's view at `size`, or a camera at its image size) and
    /// writes it to `path` as PNG; returns the path written.
    pub fn export_png(
        &mut self,
        path: &Path,
        target: Target,
        size: [u32; 2],
    ) -> occ3d_core::error::Result<PathBuf> {
        let err = |m: &str| occ3d_core::error::Error::Invalid(m.to_string());
        let (frame, scene, off) = match (&self.frame, &self.scene, &mut self.offscreen) {
            (Some(f), Some(s), Some(o)) => (f, s, o),
            _ => return Err(err("nothing to export: no frame is shown or no GPU device")),
        };
        let image = match target {
            Target::Viewport => {
                let view: View = self.orbit.view();
                off.render(scene, &view, size[0], size[1])?
            }
            Target::Camera(i) => {
                let cam = frame.cameras.get(i).ok_or_else(|| err("no such camera"))?;
                off.camera(
                    scene,
                    &cam.camera,
                    &cam.image,
                    self.settings.overlay_opacity,
                )?
            }
        };
        save_png(path, image.width, image.height, &image.rgba)?;
        Ok(path.to_path_buf())
    }
}
