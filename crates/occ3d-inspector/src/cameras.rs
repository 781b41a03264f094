//! The camera strip: the frame's camera images in the rig's layout (nuScenes: two rows of
//! three) with the voxel semantics reprojected over them (opacity slider), per-camera 3D-2D
//! consistency where the scene has 2D masks, a frame around the cameras that see the
//! highlighted general object, and an enlarged view of the camera clicked.

use super::{CameraTile, Consistency, Inspector};
use occ3d_core::inspect::Rgba;
use occ3d_core::inspect::camera_layout::strip_rows;
use occ3d_core::inspect::frame::THUMBNAIL_WIDTH;
use occ3d_render::Image;

/// Tallest camera tile, points: two rows of them and the 3D view fit a 900-point window.
const MAX_TILE_HEIGHT: f32 = 150.0;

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
    let names: Vec<&str> = frame
        .cameras
        .iter()
        .map(|c| c.camera.name.as_str())
        .collect();
    let rows = strip_rows(&names);
    // Tiles as wide as the panel allows for the longest row, at most a thumbnail's width and
    // MAX_TILE_HEIGHT tall. Only the panel's width goes in (the side panels fix it), never its
    // height, which follows the content: sizing from it would feed back from pass to pass.
    let spacing = ui.spacing().item_spacing;
    let per_row = rows.iter().map(Vec::len).max().unwrap_or(1) as f32;
    let aspect = frame.cameras.first().map_or(9.0 / 16.0, |c| {
        c.thumbnail.height as f32 / c.thumbnail.width.max(1) as f32
    });
    let by_width = (ui.available_width() - spacing.x * (per_row - 1.0)) / per_row;
    let width = by_width
        .min(THUMBNAIL_WIDTH as f32)
        .min(MAX_TILE_HEIGHT / aspect)
        .max(40.0);
    let size = egui::vec2(width, width * aspect);
    let scroll_to = app
        .go_cameras_scroll
        .then(|| app.go_cameras.iter().position(|s| *s))
        .flatten();
    let mut clicked = None;
    egui::ScrollArea::both().show(ui, |ui| {
        // A grid, so that the rows' tiles line up whatever their captions' widths.
        egui::Grid::new("camera-strip").show(ui, |ui| {
            for row in &rows {
                for &i in row {
                    let (cam, tile) = (&frame.cameras[i], &app.tiles[i]);
                    let sees_go = app.go_cameras.get(i).copied().unwrap_or(false);
                    ui.vertical(|ui| {
                        let response = match &tile.texture {
                            Some(t) => {
                                ui.add(egui::Image::new((t.id(), size)).sense(egui::Sense::click()))
                            }
                            None => ui.add_sized(size, egui::Spinner::new()),
                        };
                        if sees_go {
                            let stroke = egui::Stroke::new(3.0, egui::Color32::YELLOW);
                            ui.painter().rect_stroke(
                                response.rect,
                                0.0,
                                stroke,
                                egui::StrokeKind::Inside,
                            );
                        }
                        if scroll_to == Some(i) {
                            response.scroll_to_me(None);
                        }
                        if response.clicked() {
                            clicked = Some(i);
                        }
                        let consistency = match (&tile.consistency, &cam.mask) {
                            (_, None) => String::new(),
                            (Consistency::Miou(m), _) => format!(
                                " · consistency mIoU {}",
                                m.map_or("-".into(), |m| format!("{m:.1}"))
                            ),
                            (Consistency::Waiting, _) => " · consistency…".to_string(),
                            (Consistency::Failed(_), _) => " · consistency failed".to_string(),
                        };
                        let seen = if sees_go { " · sees the object" } else { "" };
                        let text = format!("{}{consistency}{seen}", cam.camera.name);
                        // One line: the row height the tile size was computed for.
                        let caption =
                            ui.add(egui::Label::new(text).wrap_mode(egui::TextWrapMode::Extend));
                        if let Consistency::Failed(why) = &tile.consistency {
                            caption.on_hover_text(why);
                        }
                    });
                }
                ui.end_row();
            }
        });
    });
    app.go_cameras_scroll = false;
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
            consistency: Consistency::Waiting,
        }
    }
}
