//! Screenshot export: the viewport's view or any camera, at a chosen resolution, through the
//! same offscreen renderer as headless mode, written as PNG.

use std::path::{Path, PathBuf};

use super::Inspector;
use crate::action::ExportTarget as Target;
use occ3d_core::io::png::save_png;
use occ3d_render::View;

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
        let (frame, scene, off) = match (
            &self.state.frames.frame,
            &self.state.display.scene,
            &mut self.offscreen,
        ) {
            (Some(f), Some(s), Some(o)) => (f, s, o),
            _ => return Err(err("nothing to export: no frame is shown or no GPU device")),
        };
        let image = match target {
            Target::Viewport => {
                let view: View = self.state.display.orbit.view();
                off.render(scene, &view, size[0], size[1])?
            }
            Target::Camera(i) => {
                let cam = frame.cameras.get(i).ok_or_else(|| err("no such camera"))?;
                off.camera(
                    scene,
                    &cam.camera,
                    &cam.image,
                    self.state.settings.overlay_opacity,
                )?
            }
        };
        save_png(path, image.width, image.height, &image.rgba)?;
        Ok(path.to_path_buf())
    }
}
