//! The central 3D viewport: pointer and wheel control the orbit (drag rotates, right/middle or
//! Shift-drag pans, wheel zooms; in bird's-eye view the selection tools take the primary drag
//! and clicks: `select_tools.rs`; with the gizmo tool a drag on one of the region box's handles
//! moves or resizes it: `gizmo.rs`), the renderer draws through an egui-wgpu callback (with fewer
//! pixels while the view moves, when full frames are slow: `resolution.rs`), the voxel
//! under the pointer is found by the same ray the GPU casts for that pixel, and the clicked
//! voxel's camera rays are drawn over the view.

mod gizmo;
pub mod gpu;
pub mod orbit;
mod resolution;
mod select_tools;

use crate::action::Action;
use crate::cameras::{LIDAR_RAY_COLOUR, draw_lidar_ray, ray_colour};
use crate::edit::Brush;
use crate::panel::Panel;
use crate::select::SelectTool;
use crate::select::drag::DragRect;
use crate::state::State;
use gpu::{DrawTime, ViewportCallback, ViewportResources};
use occ3d_core::inspect::probe::VoxelFacts;
use occ3d_render::pick;
use resolution::AdaptiveResolution;

/// Viewport background.
const BACKGROUND: [u8; 4] = [250, 250, 250, 255];

/// The viewport's own state: where it lies, the resolution it draws at while the view moves,
/// and how long its draws take (`None` without a wgpu device: it cannot draw).
#[derive(Default)]
pub struct Viewport {
    rect: Option<egui::Rect>,
    resolution: AdaptiveResolution,
    draw_time: Option<DrawTime>,
    /// The pointer was over the viewport in the last pass.
    hovering: bool,
    /// The box being dragged in bird's-eye view.
    drag: DragRect,
    /// Where B is drawn beside A (comparing side by side).
    beside: Option<egui::Rect>,
    /// The region box's gizmo.
    gizmo: gizmo::Gizmo,
}

impl Viewport {
    /// The viewport of a window whose wgpu device is `render_state` (none: it cannot draw).
    pub fn new(render_state: Option<&eframe::egui_wgpu::RenderState>) -> Viewport {
        Viewport {
            draw_time: render_state.map(ViewportResources::install),
            ..Viewport::default()
        }
    }

    /// Whether it can draw (a wgpu device was there).
    pub fn gpu_ready(&self) -> bool {
        self.draw_time.is_some()
    }

    /// How long its last voxel draw took, milliseconds (none without a wgpu device).
    pub fn last_draw_ms(&self) -> Option<f32> {
        self.draw_time.as_ref().map(DrawTime::ms)
    }

    /// Its rectangle in the last pass (points).
    pub fn rect(&self) -> Option<egui::Rect> {
        self.rect
    }
}

impl Panel for Viewport {
    fn show(&mut self, ui: &mut egui::Ui, state: &State) -> Vec<Action> {
        let mut actions = Vec::new();
        let full = ui.available_rect_before_wrap();
        // Comparing side by side: A on the left, B on the right, from the same orbit.
        let (rect, beside) = match &state.display.b_scene {
            Some(_) => {
                let mid = full.center().x;
                let left = egui::Rect::from_min_max(full.min, egui::pos2(mid - 2.0, full.max.y));
                let right = egui::Rect::from_min_max(egui::pos2(mid + 2.0, full.min.y), full.max);
                (left, Some(right))
            }
            None => (full, None),
        };
        self.rect = Some(rect);
        self.beside = beside;
        let response = ui.allocate_rect(rect, egui::Sense::click_and_drag());
        let mut orbit = state.display.orbit;
        let shift = ui.input(|i| i.modifiers.shift);
        let drag = response.drag_delta();
        let command = ui.input(|i| i.modifiers.command);
        // In bird's-eye view a primary drag draws with the selection tool (or, Ctrl held, the
        // region box) instead of orbiting.
        let tool = state.selecting.tool;
        let overlay = Overlay::new(ui, rect, &orbit.view());
        if tool == SelectTool::Gizmo {
            actions.extend(self.gizmo.follow(state, ui, &response, &overlay));
        }
        let tool_drag = orbit.bev && (tool.draws_outlines() || command) || self.gizmo.holding();
        let primary = response.dragged_by(egui::PointerButton::Primary);
        if orbit.bev {
            actions.extend(select_tools::bev_tool(
                state,
                ui,
                (&response, &overlay),
                &mut self.drag,
            ));
        }
        if primary && !shift && !tool_drag {
            orbit.rotate(drag.x as f64, drag.y as f64);
        } else if response.dragged() && !(primary && tool_drag) {
            orbit.pan(drag.x as f64, drag.y as f64, rect.height() as f64);
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                orbit.zoom((scroll as f64 * 0.004).exp());
            }
        }
        if orbit != state.display.orbit {
            actions.push(Action::SetOrbit(orbit));
        }
        actions.extend(self.draw(ui, state, &response, &orbit.view()));
        actions
    }
}

impl Viewport {
    /// Draws B's scene `b` in `rect` from the same `view` (at 1/`divisor` of its pixels while
    /// the view moves), labelled, as A's is labelled.
    fn draw_beside(
        &self,
        ui: &egui::Ui,
        b: &gpu::Scene,
        rect: egui::Rect,
        view: &occ3d_render::View,
        divisor: u32,
    ) {
        let size = pixel_size(ui, rect);
        ui.painter()
            .add(eframe::egui_wgpu::Callback::new_paint_callback(
                rect,
                ViewportCallback {
                    pane: 1,
                    scene: b.clone(),
                    view: view.clone(),
                    size: size.map(|n| n.div_ceil(divisor)),
                    background: BACKGROUND,
                    ego: true,
                },
            ));
        let label = |r: egui::Rect, text: &str| {
            ui.painter().text(
                r.min + egui::vec2(8.0, 6.0),
                egui::Align2::LEFT_TOP,
                text,
                egui::FontId::proportional(16.0),
                egui::Color32::from_rgb(60, 60, 60),
            );
        };
        label(rect, "B");
        if let Some(a) = self.rect {
            label(a, "A");
        }
    }

    /// Draws the scene from `view` with the overlays; the hover, the click and the first draw
    /// of a frame switched to.
    fn draw(
        &mut self,
        ui: &mut egui::Ui,
        app: &State,
        response: &egui::Response,
        view: &occ3d_render::View,
    ) -> Vec<Action> {
        let mut actions = Vec::new();
        let rect = response.rect;
        let ppp = ui.ctx().pixels_per_point();
        let size = pixel_size(ui, rect);
        let last_ms = self.draw_time.as_ref().map_or(0.0, DrawTime::ms);
        let divisor = self.resolution.divisor(view, last_ms);
        if app.frames.timing.log && self.resolution.moving() {
            eprintln!(
                "[timings] moving frame: the last draw took {last_ms:.1} ms; this one at 1/{divisor}"
            );
        }
        if divisor > 1 {
            // Drawn smaller while moving: once the view stays, the next pass draws it in full.
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_millis(150));
        }
        if let (Some(scene), true) = (&app.display.scene, self.gpu_ready()) {
            ui.painter()
                .add(eframe::egui_wgpu::Callback::new_paint_callback(
                    rect,
                    ViewportCallback {
                        pane: 0,
                        scene: scene.clone(),
                        view: view.clone(),
                        size: size.map(|n| n.div_ceil(divisor)),
                        background: BACKGROUND,
                        ego: true,
                    },
                ));
            if let (Some(b), Some(beside)) = (&app.display.b_scene, self.beside) {
                self.draw_beside(ui, b, beside, view, divisor);
            }
            let frames = &app.frames;
            if frames
                .wanted
                .is_some_and(|(i, _)| frames.shown() == Some(i))
            {
                actions.push(Action::FirstDrawSubmitted);
                ui.ctx().request_repaint();
            }
        } else if !self.gpu_ready() {
            ui.painter().text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "no wgpu device: the viewport cannot draw",
                egui::FontId::proportional(16.0),
                egui::Color32::RED,
            );
        }
        let hovered = response.hover_pos().and_then(|p| {
            let (frame, scene) = (app.frames.frame.as_ref()?, app.display.scene.as_ref()?);
            let local = (p - rect.min) * ppp;
            let basis = view.rays(size[0], size[1]);
            let ijk = pick(
                &scene.grid,
                &scene.codes,
                &basis,
                local.x as u32,
                local.y as u32,
            )?;
            Some(VoxelFacts::of(frame, frame.label.grid.flat(ijk)))
        });
        // A lasso's clicks place its corners instead of probing.
        let lasso = app.display.orbit.bev && app.selecting.tool == SelectTool::Lasso;
        let gizmo = app.selecting.tool == SelectTool::Gizmo;
        let clicked = (response.clicked() && !lasso).then(|| {
            let frame = app.frames.frame.as_ref();
            hovered
                .as_ref()
                .zip(frame)
                .map(|(h, f)| f.label.grid.flat(h.ijk))
        });
        // Only while the pointer is here, and once as it leaves: the cameras probe too.
        if response.hovered() || self.hovering {
            actions.push(Action::Hover(hovered));
        }
        self.hovering = response.hovered();
        actions.extend(clicked.map(Action::Click));
        let overlay = Overlay::new(ui, rect, view);
        select_tools::draw_outlines(app, ui, &overlay);
        if gizmo {
            self.gizmo.draw(app, ui, &overlay);
        }
        draw_camera_rays(app, ui, &overlay);
        draw_lidar_rays(app, ui, &overlay);
        draw_measure(app, ui, &overlay);
        if app.tools.brush != Brush::Off
            && let Some(p) = response.hover_pos()
        {
            ui.painter().text(
                p + egui::vec2(14.0, -14.0),
                egui::Align2::LEFT_BOTTOM,
                format!("brush r = {} voxels", app.tools.shape.radius),
                egui::FontId::proportional(13.0),
                egui::Color32::BLACK,
            );
        }
        if app.frames.is_loading() {
            ui.put(
                egui::Rect::from_center_size(rect.center(), egui::vec2(48.0, 48.0)),
                egui::Spinner::new().size(40.0),
            );
        }
        if let Some(e) = &app.error {
            let banner = egui::Rect::from_min_size(
                rect.min + egui::vec2(8.0, 8.0),
                egui::vec2(rect.width() - 16.0, 40.0),
            );
            ui.painter()
                .rect_filled(banner, 4.0, egui::Color32::from_rgb(120, 20, 20));
            ui.painter().text(
                banner.left_center() + egui::vec2(8.0, 0.0),
                egui::Align2::LEFT_CENTER,
                e,
                egui::FontId::proportional(14.0),
                egui::Color32::WHITE,
            );
        }
        actions
    }
}

/// Segments of the 3D view drawn over the viewport: projected by the view's pixel rays (cut just
/// in front of the eye), in the viewport's points.
struct Overlay {
    basis: occ3d_render::RayBasis,
    rect: egui::Rect,
    pixels_per_point: f32,
    size: [u32; 2],
}

/// The size in pixels the view drawn in `rect` has.
fn pixel_size(ui: &egui::Ui, rect: egui::Rect) -> [u32; 2] {
    let ppp = ui.ctx().pixels_per_point();
    [
        (rect.width() * ppp).round().max(1.0) as u32,
        (rect.height() * ppp).round().max(1.0) as u32,
    ]
}

impl Overlay {
    fn new(ui: &egui::Ui, rect: egui::Rect, view: &occ3d_render::View) -> Self {
        let size = pixel_size(ui, rect);
        Overlay {
            basis: view.rays(size[0], size[1]),
            rect,
            pixels_per_point: ui.ctx().pixels_per_point(),
            size,
        }
    }

    /// The segment from `a` to `b` (metres, the label's frame) on screen, if any of it is in
    /// front of the eye.
    fn segment(&self, a: glam::DVec3, b: glam::DVec3) -> Option<(egui::Pos2, egui::Pos2)> {
        let (from, to) = self
            .basis
            .project_segment(a, b, self.size[0], self.size[1])?;
        let to_points = |p: glam::DVec2| {
            self.rect.min + egui::vec2(p.x as f32, p.y as f32) / self.pixels_per_point
        };
        Some((to_points(from), to_points(to)))
    }

    /// Point `p` (metres) on screen, if it is in front of the eye.
    fn point(&self, p: glam::DVec3) -> Option<egui::Pos2> {
        self.segment(p, p).map(|(at, _)| at)
    }

    /// The view's ray through screen position `p`: origin and direction (metres).
    fn ray(&self, p: egui::Pos2) -> (glam::DVec3, glam::DVec3) {
        let local = (p - self.rect.min) * self.pixels_per_point;
        self.basis.ray(local.x as f64, local.y as f64)
    }
}

/// For the clicked voxel, the ray of each camera that sees it, from the camera's centre to the
/// voxel's, with the camera's name and how many of its pixel rays reach the voxel (the library's
/// camera visibility, `inspect::probe::camera_report`).
fn draw_camera_rays(app: &State, ui: &egui::Ui, overlay: &Overlay) {
    let (Some(frame), Some(clicked)) = (&app.frames.frame, app.probe.selected()) else {
        return;
    };
    let painter = ui.painter_at(overlay.rect);
    for seen in app.probe.seen_by() {
        let Some(camera) = frame.cameras.get(seen.camera).map(|c| &c.camera) else {
            continue;
        };
        let Some((from, to)) = overlay.segment(camera.center(), clicked.center) else {
            continue;
        };
        let colour = ray_colour(seen.camera);
        painter.line_segment([from, to], egui::Stroke::new(2.0, colour));
        painter.circle_filled(to, 3.5, colour);
        painter.text(
            from,
            egui::Align2::LEFT_BOTTOM,
            format!("{} · {} rays", camera.name, seen.rays),
            egui::FontId::proportional(12.0),
            colour,
        );
    }
}

/// The line from the voxel clicked before to the clicked one, with its length.
fn draw_measure(app: &State, ui: &egui::Ui, overlay: &Overlay) {
    let Some((d, a, b)) = app.probe.measured() else {
        return;
    };
    let Some((from, to)) = overlay.segment(a.center, b.center) else {
        return;
    };
    let painter = ui.painter_at(overlay.rect);
    let colour = egui::Color32::from_rgb(20, 20, 20);
    painter.line_segment([from, to], egui::Stroke::new(2.0, colour));
    painter.circle_filled(from, 3.5, colour);
    painter.circle_filled(to, 3.5, colour);
    painter.text(
        from + (to - from) * 0.5 + egui::vec2(6.0, -6.0),
        egui::Align2::LEFT_BOTTOM,
        format!("{:.2} m", d.total),
        egui::FontId::proportional(14.0),
        colour,
    );
}

/// For the clicked voxel, some of the LiDAR rays that end in it or cross it, from their sensor
/// origin to their return, with the counts (the library's `inspect::lidar_probe`).
fn draw_lidar_rays(app: &State, ui: &egui::Ui, overlay: &Overlay) {
    let Some(report) = app.probe.lidar() else {
        return;
    };
    let painter = ui.painter_at(overlay.rect);
    let colour = LIDAR_RAY_COLOUR;
    for (n, &(origin, point)) in report.rays.iter().enumerate() {
        let Some((from, to)) = overlay.segment(origin, point) else {
            continue;
        };
        draw_lidar_ray(&painter, vec![from, to]);
        painter.circle_filled(to, 2.5, colour);
        if n == 0 {
            painter.text(
                from,
                egui::Align2::LEFT_TOP,
                format!("LiDAR · {} in · {} crossing", report.hits, report.passes),
                egui::FontId::proportional(12.0),
                colour,
            );
        }
    }
}
