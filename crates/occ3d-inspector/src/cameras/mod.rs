//! The camera strip: the frame's camera images in the rig's layout (nuScenes: two rows of
//! three) with the voxel semantics reprojected over them (opacity slider), per-camera 3D-2D
//! consistency where the scene has 2D masks, a frame around the cameras that see the
//! highlighted general object, the clicked voxel's first seeing pixel and its LiDAR rays, and an
//! enlarged view of the camera clicked. Hovering or clicking a pixel of a tile or of the enlarged
//! view probes the voxel its ray meets, and the selection tools draw on the enlarged view
//! (`pointer.rs`). The strip owns its
//! state ([`CameraStrip`]); the app lends it the scene and the offscreen renderer (`offscreen.rs`)
//! to render the tiles.

use std::collections::VecDeque;

pub mod offscreen;
mod pointer;

use crate::action::Action;
use crate::panel::Panel;
use crate::select::drag::DragRect;
use crate::state::State;
use crate::viewport::gpu::Scene;
use glam::DVec3;
use occ3d_core::error::Result;
use occ3d_core::inspect::camera_layout::strip_rows;
use occ3d_core::inspect::frame::THUMBNAIL_WIDTH;
use occ3d_core::inspect::probe::SeenBy;
use occ3d_core::inspect::{LoadedFrame, Rgba};
use occ3d_core::quality::CameraConsistency;
use occ3d_render::Image;
use offscreen::Offscreen;

/// One camera of the strip.
struct CameraTile {
    texture: Option<egui::TextureHandle>,
    consistency: Consistency,
}

/// A camera's 3D-2D consistency figure.
#[derive(Clone, Debug, PartialEq)]
enum Consistency {
    /// Still being computed (or the camera has no 2D mask).
    Waiting,
    /// Computed (`None`: no class both in the mask and the label).
    Miou(Option<f64>),
    /// Could not be computed, and why.
    Failed(String),
}

/// The strip's own state: the tiles of the shown frame, which still need rendering, the
/// enlarged camera, and which cameras see the highlighted general object.
#[derive(Default)]
pub struct CameraStrip {
    tiles: Vec<CameraTile>,
    /// Every tile needs rendering again (the scene or the opacity changed).
    dirty: bool,
    /// Tiles still to render, in order.
    stale: VecDeque<usize>,
    enlarged: Option<(usize, Option<egui::TextureHandle>)>,
    sees_highlight: Vec<bool>,
    /// Scroll to the first camera that sees the highlight in the next pass.
    scroll_to_highlight: bool,
    /// The pointer was over a tile, over the enlarged image, in the last pass (leaving clears
    /// the hover).
    hovering: (bool, bool),
    /// The box being dragged and the open lasso (pixels) on the enlarged image.
    tools: (DragRect, Vec<[f64; 2]>),
    /// Where each tile's image and the enlarged image lay in the last pass (points).
    rects: (Vec<Option<egui::Rect>>, Option<egui::Rect>),
}

/// Tallest camera tile, points: two rows of them and the 3D view fit a 900-point window.
const MAX_TILE_HEIGHT: f32 = 150.0;

/// Draws a LiDAR ray given as points on screen: lime over a dark edge, seen on voxels, on the
/// white background and on camera images alike, and unlike any camera's colour.
pub fn draw_lidar_ray(painter: &egui::Painter, points: Vec<egui::Pos2>) {
    let edge = egui::Stroke::new(3.0, egui::Color32::from_black_alpha(200));
    painter.add(egui::Shape::line(points.clone(), edge));
    let line = egui::Stroke::new(1.5, LIDAR_RAY_COLOUR);
    painter.add(egui::Shape::line(points, line));
}

/// The colour of the LiDAR rays' lines and labels.
pub const LIDAR_RAY_COLOUR: egui::Color32 = egui::Color32::from_rgb(170, 255, 0);

/// The colour of camera `i`'s rays, in the viewport and on its tile.
pub fn ray_colour(i: usize) -> egui::Color32 {
    const COLOURS: [egui::Color32; 6] = [
        egui::Color32::from_rgb(230, 25, 75),
        egui::Color32::from_rgb(0, 130, 200),
        egui::Color32::from_rgb(245, 130, 48),
        egui::Color32::from_rgb(145, 30, 180),
        egui::Color32::from_rgb(60, 180, 75),
        egui::Color32::from_rgb(240, 50, 230),
    ];
    COLOURS[i % COLOURS.len()]
}

/// The hover cleared when the pointer left an image in this pass (`was`: it was over it).
fn left(was: &mut bool, hovered: bool) -> Option<Action> {
    let leaving = *was && !hovered;
    *was = hovered;
    leaving.then_some(Action::Hover(None))
}

fn texture(ctx: &egui::Context, name: &str, image: &Image) -> egui::TextureHandle {
    let color = egui::ColorImage::from_rgba_unmultiplied(
        [image.width as usize, image.height as usize],
        &image.rgba,
    );
    ctx.load_texture(name, color, egui::TextureOptions::LINEAR)
}

impl CameraStrip {
    /// Empty tiles for a new frame of `cameras` cameras.
    pub fn reset(&mut self, cameras: usize) {
        *self = CameraStrip {
            tiles: (0..cameras)
                .map(|_| CameraTile {
                    texture: None,
                    consistency: Consistency::Waiting,
                })
                .collect(),
            sees_highlight: vec![false; cameras],
            ..CameraStrip::default()
        };
    }

    /// The scene changed: every tile renders again.
    pub fn mark_dirty(&mut self) {
        self.dirty = true;
    }

    /// Whether every tile shows its render.
    pub fn ready(&self) -> bool {
        !self.dirty && self.stale.is_empty() && self.tiles.iter().all(|t| t.texture.is_some())
    }

    /// Whether every camera of `frame` with a 2D mask shows its consistency figure.
    pub fn consistency_ready(&self, frame: &LoadedFrame) -> bool {
        frame
            .cameras
            .iter()
            .zip(&self.tiles)
            .all(|(c, t)| c.mask.is_none() || t.consistency != Consistency::Waiting)
    }

    /// The consistency figures of `frame`'s cameras arrived.
    pub fn set_consistency(&mut self, frame: &LoadedFrame, per_camera: &[CameraConsistency]) {
        for (tile, cam) in self.tiles.iter_mut().zip(&frame.cameras) {
            if let Some(c) = per_camera.iter().find(|c| c.camera == cam.camera.name) {
                tile.consistency = Consistency::Miou(c.hist.miou());
            }
        }
    }

    /// The consistency figures could not be computed.
    pub fn consistency_failed(&mut self, why: &str) {
        for tile in &mut self.tiles {
            tile.consistency = Consistency::Failed(why.to_string());
        }
    }

    /// Which cameras see the highlighted general object (none highlighted: all false).
    pub fn set_highlight(&mut self, sees: Vec<bool>) {
        self.scroll_to_highlight = sees.iter().any(|s| *s);
        self.sees_highlight = sees;
    }

    /// Which cameras see the highlighted general object.
    pub fn sees_highlight(&self) -> &[bool] {
        &self.sees_highlight
    }

    /// Where camera `i`'s tile image lay in the last pass (points).
    pub fn tile_rect(&self, i: usize) -> Option<egui::Rect> {
        self.rects.0.get(i).copied().flatten()
    }

    /// Where the enlarged image lay in the last pass, and whose camera it is.
    pub fn enlarged_rect(&self) -> Option<(usize, egui::Rect)> {
        self.enlarged.as_ref().map(|e| e.0).zip(self.rects.1)
    }

    /// Whether the strip has cameras to show (the bottom panel is laid out only then).
    pub fn wanted(state: &State) -> bool {
        state
            .frames
            .frame
            .as_ref()
            .is_some_and(|f| !f.cameras.is_empty())
    }
}

impl Panel for CameraStrip {
    /// The strip of the shown frame, with the overlay opacity slider; on the tiles of the
    /// cameras that see the clicked voxel, the first pixel whose ray reaches it is marked, and on
    /// every tile the clicked voxel's LiDAR rays (origin, return) that reach it are drawn.
    fn show(&mut self, ui: &mut egui::Ui, state: &State) -> Vec<Action> {
        let Some(frame) = &state.frames.frame else {
            return Vec::new();
        };
        let mut opacity = state.settings.overlay_opacity;
        let mut actions = Vec::new();
        ui.horizontal(|ui| {
            ui.label("Cameras");
            let slider = egui::Slider::new(&mut opacity, 0.0..=1.0).text("voxel opacity");
            if ui.add(slider).changed() {
                self.dirty = true;
                actions.push(Action::SetOpacity(opacity));
            }
        });
        actions.extend(self.tiles_grid(ui, state, frame));
        actions
    }
}

impl CameraStrip {
    fn tiles_grid(&mut self, ui: &mut egui::Ui, state: &State, frame: &LoadedFrame) -> Vec<Action> {
        let rays: &[SeenBy] = state.probe.seen_by();
        let lidar: &[(DVec3, DVec3)] = state.probe.lidar().map_or(&[][..], |r| &r.rays);
        let mut actions = Vec::new();
        let mut hovered = false;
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
        let scroll_to = self
            .scroll_to_highlight
            .then(|| self.sees_highlight.iter().position(|s| *s))
            .flatten();
        let mut clicked = None;
        egui::ScrollArea::both().show(ui, |ui| {
            // A grid, so that the rows' tiles line up whatever their captions' widths.
            egui::Grid::new("camera-strip").show(ui, |ui| {
                for row in &rows {
                    for &i in row {
                        let (cam, tile) = (&frame.cameras[i], &self.tiles[i]);
                        let sees_go = self.sees_highlight.get(i).copied().unwrap_or(false);
                        ui.vertical(|ui| {
                            let response = match &tile.texture {
                                Some(t) => ui.add(
                                    egui::Image::new((t.id(), size)).sense(egui::Sense::click()),
                                ),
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
                            if let Some(s) = rays.iter().find(|s| s.camera == i) {
                                // The pixel's centre on the tile, as the viewport draws the ray.
                                let scale = size.x / cam.camera.width.max(1) as f32;
                                let at = response.rect.min
                                    + egui::vec2(s.pixel.0 as f32 + 0.5, s.pixel.1 as f32 + 0.5)
                                        * scale;
                                let colour = ray_colour(i);
                                ui.painter()
                                    .circle_stroke(at, 5.0, egui::Stroke::new(2.0, colour));
                            }
                            let scale = size.x / cam.camera.width.max(1) as f32;
                            let painter = ui.painter_at(response.rect);
                            for &(origin, point) in lidar {
                                let line = cam.camera.project_polyline(origin, point, 16, 0.1);
                                let to_tile = |p: &glam::DVec2| {
                                    response.rect.min + egui::vec2(p.x as f32, p.y as f32) * scale
                                };
                                if line.len() > 1 {
                                    draw_lidar_ray(&painter, line.iter().map(to_tile).collect());
                                }
                            }
                            if scroll_to == Some(i) {
                                response.scroll_to_me(None);
                            }
                            if response.clicked() {
                                clicked = Some(i);
                            }
                            if self.rects.0.len() <= i {
                                self.rects.0.resize(i + 1, None);
                            }
                            self.rects.0[i] = Some(response.rect);
                            if response.hovered() {
                                hovered = true;
                                let scale = size.x / cam.camera.width.max(1) as f32;
                                actions.extend(pointer::probe(state, i, &response, scale));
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
                            let caption = ui
                                .add(egui::Label::new(text).wrap_mode(egui::TextWrapMode::Extend));
                            if let Consistency::Failed(why) = &tile.consistency {
                                caption.on_hover_text(why);
                            }
                        });
                    }
                    ui.end_row();
                }
            });
        });
        self.scroll_to_highlight = false;
        if let Some(i) = clicked {
            self.enlarged = Some((i, None));
        }
        actions.extend(left(&mut self.hovering.0, hovered));
        actions
    }

    /// Re-renders the thumbnails after the scene or the opacity changed: one camera per UI
    /// frame, so that the viewport shows a new frame without waiting for all six. Nothing is
    /// rendered while `first_draw_pending` (a new frame's first draw goes out alone).
    pub fn refresh(
        &mut self,
        ctx: &egui::Context,
        (frame, scene, off): (&LoadedFrame, &Scene, &mut Offscreen),
        opacity: f32,
        first_draw_pending: bool,
    ) -> Result<()> {
        if self.dirty {
            self.dirty = false;
            self.stale = (0..self.tiles.len()).collect();
            if let Some(e) = &mut self.enlarged {
                e.1 = None;
            }
        }
        if first_draw_pending {
            ctx.request_repaint();
            return Ok(());
        }
        let Some(i) = self.stale.pop_front() else {
            return Ok(());
        };
        let (Some(cam), Some(tile)) = (frame.cameras.get(i), self.tiles.get_mut(i)) else {
            return Ok(());
        };
        ctx.request_repaint();
        let img = off.camera(scene, &cam.camera, &cam.thumbnail, opacity)?;
        tile.texture = Some(texture(ctx, &format!("camera-{i}"), &img));
        Ok(())
    }

    /// The enlarged camera, rendered at the image's full resolution; the pointer over it probes
    /// and selects (what it asked for is returned).
    pub fn enlarged_window(
        &mut self,
        ctx: &egui::Context,
        state: &State,
        (scene, off): (&Scene, &mut Offscreen),
    ) -> Result<Vec<Action>> {
        let Some(frame) = &state.frames.frame else {
            return Ok(Vec::new());
        };
        let opacity = state.settings.overlay_opacity;
        let Some((index, texture_slot)) = &mut self.enlarged else {
            return Ok(Vec::new());
        };
        let index = *index;
        let Some(cam) = frame.cameras.get(index) else {
            self.enlarged = None;
            return Ok(Vec::new());
        };
        if texture_slot.is_none() {
            match off.camera(scene, &cam.camera, &cam.image, opacity) {
                Ok(img) => *texture_slot = Some(texture(ctx, "camera-enlarged", &img)),
                Err(e) => {
                    self.enlarged = None;
                    return Err(e);
                }
            }
        }
        let mut open = true;
        let image: &Rgba = &cam.image;
        let size = egui::vec2(image.width as f32, image.height as f32);
        let id = texture_slot.as_ref().map(|t| t.id());
        let width = cam.camera.width.max(1) as f32;
        let mut actions = Vec::new();
        let mut hovered = false;
        let mut enlarged_rect = None;
        let tools = &mut self.tools;
        egui::Window::new(cam.camera.name.clone())
            .open(&mut open)
            .resizable(true)
            .show(ctx, |ui| {
                let Some(id) = id else { return };
                let avail = ui.available_width().min(size.x);
                let response = ui.add(
                    egui::Image::new((id, size))
                        .fit_to_exact_size(egui::vec2(avail, avail * size.y / size.x))
                        .sense(egui::Sense::click_and_drag()),
                );
                let scale = response.rect.width() / width;
                enlarged_rect = Some(response.rect);
                hovered = response.hovered();
                if hovered && !state.selecting.tool.draws_outlines() {
                    actions.extend(pointer::probe(state, index, &response, scale));
                }
                let (drag, lasso) = (&mut tools.0, &mut tools.1);
                actions.extend(pointer::select(
                    state,
                    ui,
                    index,
                    (&response, scale),
                    (drag, lasso),
                ));
            });
        if !open {
            self.enlarged = None;
        }
        self.rects.1 = enlarged_rect;
        actions.extend(left(&mut self.hovering.1, hovered));
        Ok(actions)
    }
}
