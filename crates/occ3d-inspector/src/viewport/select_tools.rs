//! The selection tools in the viewport. In bird's-eye view a primary drag draws a box between the
//! z-slice's heights (the region tool's box follows it), and with the lasso, clicks place corners
//! that a double click or Enter closes (Esc drops them); Shift adds to the selection, Ctrl
//! subtracts. Without a tool, Ctrl-drag draws the region tool's box alone. Over any view, the
//! drawn prisms' outlines and the open lasso are drawn.

use glam::{DVec2, DVec3};

use super::Overlay;
use crate::action::Action;
use crate::select::drag::{DragRect, Dragged};
use crate::select::{SelectAction, SelectTool, combine_of};
use crate::state::State;
use occ3d_core::edit::selection::Region;
use occ3d_core::grid::GridSpec;

/// The selection's colour over the view.
const SELECTION: egui::Color32 = egui::Color32::from_rgb(220, 40, 200);

/// The ego-frame x-y under pointer position `p` of the bird's-eye view `overlay` shows.
fn ground_point(overlay: &Overlay, p: egui::Pos2) -> DVec2 {
    overlay.ray(p).0.truncate()
}

/// The box tool, the lasso or the region drag, in bird's-eye view: what the pointer asked for.
pub(super) fn bev_tool(
    state: &State,
    ui: &egui::Ui,
    (response, overlay): (&egui::Response, &Overlay),
    drag: &mut DragRect,
) -> Vec<Action> {
    let Some(frame) = &state.frames.frame else {
        return Vec::new();
    };
    let grid = &frame.label.grid;
    let modifiers = ui.input(|i| i.modifiers);
    let select = Action::Select;
    let mut actions = Vec::new();
    let tool = state.selecting.tool;
    if tool == SelectTool::Box || (tool == SelectTool::Off && modifiers.command) {
        let (a, b, done) = match drag.follow(ui, response) {
            Dragged::None => return actions,
            Dragged::Moving(a, b) => (a, b, false),
            Dragged::Done(a, b) => (a, b, true),
        };
        actions.push(region_box(state, ui, overlay, grid, (a, b)));
        if done && tool == SelectTool::Box {
            let (a, b) = (ground_point(overlay, a), ground_point(overlay, b));
            let (lo, hi) = (a.min(b), a.max(b));
            let region = Region::Prism {
                polygon: vec![[lo.x, lo.y], [hi.x, lo.y], [hi.x, hi.y], [lo.x, hi.y]],
                z: state.slice_heights().expect("a frame is shown"),
            };
            actions.push(select(SelectAction::Draw(
                Box::new(region),
                combine_of(modifiers),
            )));
        }
    }
    match tool {
        SelectTool::Off | SelectTool::Box | SelectTool::Gizmo => {}
        SelectTool::Lasso => {
            if response.double_clicked() {
                actions.push(select(SelectAction::LassoClose(combine_of(modifiers))));
            } else if response.clicked()
                && let Some(p) = response.interact_pointer_pos()
            {
                let g = ground_point(overlay, p);
                actions.push(select(SelectAction::LassoCorner([g.x, g.y])));
            }
            if !state.selecting.lasso.is_empty() {
                if ui.input(|i| i.key_pressed(egui::Key::Enter)) {
                    actions.push(select(SelectAction::LassoClose(combine_of(modifiers))));
                }
                if ui.input(|i| i.key_pressed(egui::Key::Escape)) {
                    actions.push(select(SelectAction::LassoCancel));
                }
            }
        }
    }
    actions
}

/// The dragged box `a..b`: drawn, and set as the region tool's box (columns from the drag,
/// heights from the z-slice).
fn region_box(
    state: &State,
    ui: &egui::Ui,
    overlay: &Overlay,
    grid: &GridSpec,
    (a, b): (egui::Pos2, egui::Pos2),
) -> Action {
    let cell = |p: egui::Pos2| {
        let g = ground_point(overlay, p);
        let c = |a: usize| {
            ((g[a] - grid.min[a]) / grid.voxel_size[a])
                .floor()
                .clamp(0.0, grid.dims[a] as f64 - 1.0) as usize
        };
        [c(0), c(1)]
    };
    let (ca, cb) = (cell(a), cell(b));
    let (mut min, mut max) = state.tools.region;
    for axis in 0..2 {
        min[axis] = ca[axis].min(cb[axis]);
        max[axis] = ca[axis].max(cb[axis]);
    }
    if let Some(l) = &state.display.layers {
        (min[2], max[2]) = l.z_range;
    }
    ui.painter().rect_stroke(
        egui::Rect::from_two_pos(a, b),
        0.0,
        egui::Stroke::new(2.0, SELECTION),
        egui::StrokeKind::Middle,
    );
    Action::SetRegion(min, max)
}

/// The drawn prisms' outlines (top and bottom rings and the vertical edges), carried into the
/// shown keyframe's frame, and the open lasso with a line to the pointer.
pub(super) fn draw_outlines(state: &State, ui: &egui::Ui, overlay: &Overlay) {
    let painter = ui.painter_at(overlay.rect);
    let s = &state.selecting;
    let to_here = s.pose.inverse();
    for shape in &s.selection.shapes {
        let Region::Prism { polygon, z } = &shape.region else {
            continue;
        };
        let carry = to_here.compose(&shape.ego_to_global);
        let corner = |c: &[f64; 2], h: f64| carry.transform_point(DVec3::new(c[0], c[1], h));
        let stroke = egui::Stroke::new(1.5, SELECTION);
        let ring = polygon.iter().zip(polygon.iter().cycle().skip(1));
        for (a, b) in ring {
            for h in *z {
                if let Some((p, q)) = overlay.segment(corner(a, h), corner(b, h)) {
                    painter.line_segment([p, q], stroke);
                }
            }
            if let Some((p, q)) = overlay.segment(corner(a, z[0]), corner(a, z[1])) {
                painter.line_segment([p, q], stroke);
            }
        }
    }
    let Some([_, h]) = state.slice_heights() else {
        return;
    };
    let lasso: Vec<DVec3> = s.lasso.iter().map(|c| DVec3::new(c[0], c[1], h)).collect();
    let stroke = egui::Stroke::new(2.0, SELECTION);
    for pair in lasso.windows(2) {
        if let Some((p, q)) = overlay.segment(pair[0], pair[1]) {
            painter.line_segment([p, q], stroke);
        }
    }
    for &c in &lasso {
        if let Some((p, _)) = overlay.segment(c, c) {
            painter.circle_filled(p, 3.0, SELECTION);
        }
    }
    if let (Some(&last), Some(pointer)) = (lasso.last(), ui.input(|i| i.pointer.hover_pos()))
        && let Some((p, _)) = overlay.segment(last, last)
        && overlay.rect.contains(pointer)
    {
        painter.line_segment([p, pointer], egui::Stroke::new(1.0, SELECTION));
    }
}
