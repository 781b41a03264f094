//! The camera strip: the frame's camera images with the voxel semantics reprojected over them
//! (opacity slider), per-camera 3D-2D consistency where the scene has 2D masks, and an enlarged
//! view of the camera clicked.

use super::{CameraTile, Inspector};
use occ3d_core::inspect::Rgba;
use occ3d_render::Image;

fn texture(ctx: &egui::Context, name: &str, image: &Image) -> egui::TextureHandle {
    let color = egui::ColorImage::from_rgba_unmultiplied(
        [image.width as usize, image.height as usize],
        &image.rgba,
    );
    ctx.load_texture(name, color, egui::TextureOptions::LINEAR)
}

pub fn show(app: &mut Inspector, ui: &mut egui::Ui) {
    ui.horizontal(|ui| {
        ui.label("Cameras");
        if ui
            .add(
                egui::Slider::new(&mut app.settings.overlay_opacity, 0.0..=1.0)
                    .text("voxel opacity"),
            )
            .changed()
        {
            app.tiles_dirty = true;
            if let Some(e) = &mut app.enlarged {
                e.1 = None;
            }
        }
    });
    let Some(frame) = &app.frame else { return };
    let mut clicked = None;
    egui::ScrollArea::horizontal().show(ui, |ui| {
        ui.horizontal(|ui| {
            for (i, (cam, tile)) in frame.cameras.iter().zip(&app.tiles).enumerate() {
                ui.vertical(|ui| {
                    let size = egui::vec2(cam.thumbnail.width as f32, cam.thumbnail.height as f32);
                    let response = match &tile.texture {
                        Some(t) => {
                            ui.add(egui::Image::new((t.id(), size)).sense(egui::Sense::click()))
                        }
                        None => ui.add_sized(size, egui::Spinner::new()),
                    };
                    if response.clicked() {
                        clicked = Some(i);
                    }
                    let consistency = match (tile.consistency_miou, &cam.mask) {
                        (Some(m), _) => format!(" · consistency mIoU {m:.1}"),
                        (None, Some(_)) => " · consistency…".to_string(),
                        (None, None) => String::new(),
                    };
                    ui.label(format!("{}{consistency}", cam.camera.name));
                });
            }
        });
    });
    if let Some(i) = clicked {
        app.enlarged = Some((i, None));
    }
}

/// Re-renders the thumbnails after the scene or the opacity changed: one camera per UI frame,
/// so that the viewport shows a new frame without waiting for all six.
pub fn refresh_tiles(app: &mut Inspector, ctx: &egui::Context) {
    if app.tiles_dirty {
        app.tiles_dirty = false;
        app.tiles_stale = (0..app.tiles.len()).collect();
        if let Some(e) = &mut app.enlarged {
            e.1 = None;
        }
    }
    let (Some(frame), Some(scene), Some(off)) = (&app.frame, &app.scene, &mut app.offscreen) else {
        return;
    };
    // A new frame's first draw goes out alone; the tiles follow in the next passes.
    if app.drawn.is_some() {
        ctx.request_repaint();
        return;
    }
    let Some(i) = app.tiles_stale.pop_front() else {
        return;
    };
    let (Some(cam), Some(tile)) = (frame.cameras.get(i), app.tiles.get_mut(i)) else {
        return;
    };
    match off.camera(
        scene,
        &cam.camera,
        &cam.thumbnail,
        app.settings.overlay_opacity,
    ) {
        Ok(img) => tile.texture = Some(texture(ctx, &format!("camera-{i}"), &img)),
        Err(e) => app.error = Some(e.to_string()),
    }
    ctx.request_repaint();
}

/// The enlarged camera, rendered at the image's full resolution.
pub fn enlarged_window(app: &mut Inspector, ctx: &egui::Context) {
    let Some((index, texture_slot)) = &mut app.enlarged else {
        return;
    };
    let (Some(frame), Some(scene), Some(off)) = (&app.frame, &app.scene, &mut app.offscreen) else {
        return;
    };
    let Some(cam) = frame.cameras.get(*index) else {
        app.enlarged = None;
        return;
    };
    if texture_slot.is_none() {
        match off.camera(scene, &cam.camera, &cam.image, app.settings.overlay_opacity) {
            Ok(img) => *texture_slot = Some(texture(ctx, "camera-enlarged", &img)),
            Err(e) => {
                app.error = Some(e.to_string());
                app.enlarged = None;
                return;
            }
        }
    }
    let mut open = true;
    let title = cam.camera.name.clone();
    let image: &Rgba = &cam.image;
    let size = egui::vec2(image.width as f32, image.height as f32);
    let id = texture_slot.as_ref().map(|t| t.id());
    egui::Window::new(title)
        .open(&mut open)
        .resizable(true)
        .show(ctx, |ui| {
            if let Some(id) = id {
                let avail = ui.available_width().min(size.x);
                ui.add(
                    egui::Image::new((id, size))
                        .fit_to_exact_size(egui::vec2(avail, avail * size.y / size.x)),
                );
            }
        });
    if !open {
        app.enlarged = None;
    }
}

impl CameraTile {
    /// An empty tile.
    pub fn empty() -> CameraTile {
        CameraTile {
            texture: None,
            consistency_miou: None,
        }
    }
}
