//! The pointer over a camera image, the strip's tiles and the enlarged view alike: the voxel
//! drawn at the hovered pixel is probed (as a hover in 3D would be) and a click pins it; on the
//! enlarged view the selection tools draw there instead, a drag a rectangle and clicks a lasso's
//! corners (double click or Enter closes it, Esc drops it), as a polygon in the image's pixels.

use crate::action::Action;
use crate::select::drag::{DragRect, Dragged};
use crate::select::{SelectAction, SelectTool, combine_of};
use crate::state::State;
use occ3d_core::inspect::probe::VoxelFacts;
use occ3d_render::camera_pick::pick_camera;

/// The selection's colour over an image.
const SELECTION: egui::Color32 = egui::Color32::from_rgb(220, 40, 200);

/// Image pixel coordinates of pointer position `p` over an image drawn in `rect` at `scale`
/// points per pixel.
fn pixel(rect: egui::Rect, scale: f32, p: egui::Pos2) -> [f64; 2] {
    let local = (p - rect.min) / scale;
    [local.x as f64, local.y as f64]
}

/// The hover and the click of camera `camera`'s image under `response`, drawn at `scale`
/// points per image pixel: the voxel its pixel's ray meets first among those drawn.
pub(super) fn probe(
    state: &State,
    camera: usize,
    response: &egui::Response,
    scale: f32,
) -> Vec<Action> {
    let (Some(frame), Some(scene)) = (&state.frames.frame, &state.display.scene) else {
        return Vec::new();
    };
    let Some(cam) = frame.cameras.get(camera) else {
        return Vec::new();
    };
    let Some(p) = response.hover_pos() else {
        return Vec::new();
    };
    let [u, v] = pixel(response.rect, scale, p);
    let flat = pick_camera(&scene.grid, &scene.codes, &cam.camera, u, v)
        .map(|ijk| frame.label.grid.flat(ijk));
    let mut actions = vec![Action::Hover(flat.map(|f| VoxelFacts::of(frame, f)))];
    if response.clicked() {
        actions.push(Action::Click(flat));
    }
    actions
}

/// The selection tools on the enlarged image of camera `camera`: the shape asked for, with the
/// box's `drag` and the open `lasso` (image pixels) kept by the caller and drawn here.
pub(super) fn select(
    state: &State,
    ui: &egui::Ui,
    camera: usize,
    (response, scale): (&egui::Response, f32),
    (drag, lasso): (&mut DragRect, &mut Vec<[f64; 2]>),
) -> Vec<Action> {
    let rect = response.rect;
    let modifiers = ui.input(|i| i.modifiers);
    let draw = |polygon: Vec<[f64; 2]>| {
        Action::Select(SelectAction::DrawOnCamera {
            camera,
            polygon,
            combine: combine_of(modifiers),
        })
    };
    let painter = ui.painter_at(rect);
    let mut actions = Vec::new();
    match state.selecting.tool {
        SelectTool::Off | SelectTool::Gizmo => lasso.clear(),
        SelectTool::Box => {
            let (a, b, done) = match drag.follow(ui, response) {
                Dragged::None => return actions,
                Dragged::Moving(a, b) => (a, b, false),
                Dragged::Done(a, b) => (a, b, true),
            };
            painter.rect_stroke(
                egui::Rect::from_two_pos(a, b),
                0.0,
                egui::Stroke::new(2.0, SELECTION),
                egui::StrokeKind::Middle,
            );
            if done {
                let ([x0, y0], [x1, y1]) = (pixel(rect, scale, a), pixel(rect, scale, b));
                actions.push(draw(vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]]));
            }
        }
        SelectTool::Lasso => {
            let close = response.double_clicked()
                || (!lasso.is_empty() && ui.input(|i| i.key_pressed(egui::Key::Enter)));
            if close {
                let mut polygon = std::mem::take(lasso);
                polygon.dedup();
                if polygon.len() >= 3 {
                    actions.push(draw(polygon));
                }
            } else if response.clicked()
                && let Some(p) = response.interact_pointer_pos()
            {
                lasso.push(pixel(rect, scale, p));
            }
            if ui.input(|i| i.key_pressed(egui::Key::Escape)) {
                lasso.clear();
            }
            let to_screen = |c: &[f64; 2]| rect.min + egui::vec2(c[0] as f32, c[1] as f32) * scale;
            let points: Vec<egui::Pos2> = lasso.iter().map(to_screen).collect();
            for pair in points.windows(2) {
                painter.line_segment([pair[0], pair[1]], egui::Stroke::new(2.0, SELECTION));
            }
            for &p in &points {
                painter.circle_filled(p, 3.0, SELECTION);
            }
        }
    }
    actions
}
