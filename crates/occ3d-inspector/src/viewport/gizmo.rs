//! The region box's gizmo (the gizmo tool, `G`): the region tool's box drawn in 3D with a handle
//! at the centre of each face and one at its centre. Dragging a face's handle moves that face
//! along its axis, a whole voxel at a time, as far as the pointer went along the axis on screen;
//! with Shift the whole box moves along the axis instead. Dragging the centre moves the box over
//! the ground: the point under the pointer, on the horizontal plane through the centre, stays
//! under it. The numeric region fields follow every move, and on release the box becomes the
//! selection's gizmo shape (`app/selecting.rs`).

use glam::DVec3;

use super::Overlay;
use crate::action::Action;
use crate::select::SelectAction;
use crate::state::State;
use occ3d_core::edit::voxel_box::VoxelBox;
use occ3d_core::grid::GridSpec;

/// How near the pointer must be to a handle to grab it, points.
const GRAB: f32 = 12.0;

/// The box's colour; each axis's handles have their own.
const EDGE: egui::Color32 = egui::Color32::from_rgb(220, 40, 200);
const AXIS: [egui::Color32; 3] = [
    egui::Color32::from_rgb(215, 50, 40),
    egui::Color32::from_rgb(40, 160, 60),
    egui::Color32::from_rgb(40, 90, 220),
];

/// A part of the box the pointer can grab.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Handle {
    /// The centre of the face at the low or the high end of `axis`.
    Face { axis: usize, high: bool },
    /// The box's centre.
    Centre,
}

/// A handle held by a primary drag: the box as it was and where the press was.
#[derive(Clone, Copy, Debug)]
struct Held {
    handle: Handle,
    start: VoxelBox,
    press: egui::Pos2,
}

/// The gizmo's state across passes: the handle held, if any.
#[derive(Clone, Copy, Debug, Default)]
pub struct Gizmo {
    held: Option<Held>,
}

impl Gizmo {
    /// Whether a handle is held: the primary drag is the gizmo's, not the orbit's.
    pub fn holding(&self) -> bool {
        self.held.is_some()
    }

    /// Follows the pointer for one pass over the view `overlay` shows: grabs a handle as a
    /// primary drag starts on it, moves the region box while it is held, and on release asks
    /// for the box as the gizmo's shape.
    pub fn follow(
        &mut self,
        state: &State,
        ui: &egui::Ui,
        response: &egui::Response,
        overlay: &Overlay,
    ) -> Vec<Action> {
        let Some(frame) = &state.frames.frame else {
            self.held = None;
            return Vec::new();
        };
        let grid = &frame.label.grid;
        let primary = egui::PointerButton::Primary;
        let mut actions = Vec::new();
        if response.drag_started_by(primary)
            && let Some(press) = ui.input(|i| i.pointer.press_origin())
        {
            let start = region(state);
            self.held = nearest(overlay, grid, start, press).map(|handle| Held {
                handle,
                start,
                press,
            });
        }
        let Some(held) = self.held else {
            return actions;
        };
        if let Some(now) = response.interact_pointer_pos() {
            let shift = ui.input(|i| i.modifiers.shift);
            let moved = dragged(overlay, grid, held, now, shift);
            if moved != region(state) {
                actions.push(Action::SetRegion(moved.min, moved.max));
            }
        }
        if response.drag_stopped_by(primary) || !response.dragged_by(primary) {
            self.held = None;
            actions.push(Action::Select(SelectAction::GizmoBox));
        }
        actions
    }

    /// Draws the region box's edges and handles; the held handle, or else the one under the
    /// pointer, larger.
    pub fn draw(&self, state: &State, ui: &egui::Ui, overlay: &Overlay) {
        let Some(frame) = &state.frames.frame else {
            return;
        };
        let grid = &frame.label.grid;
        let b = region(state);
        if !b.fits(grid.dims) {
            return;
        }
        let painter = ui.painter_at(overlay.rect);
        let (lo, hi) = b.faces(grid);
        let stroke = egui::Stroke::new(2.0, EDGE);
        for axis in 0..3 {
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            for (du, dv) in [(false, false), (true, false), (false, true), (true, true)] {
                let mut a = lo;
                a[u] = if du { hi[u] } else { lo[u] };
                a[v] = if dv { hi[v] } else { lo[v] };
                let mut z = a;
                z[axis] = hi[axis];
                if let Some((p, q)) = overlay.segment(a, z) {
                    painter.line_segment([p, q], stroke);
                }
            }
        }
        let lit = self.held.map(|h| h.handle).or_else(|| {
            let p = ui.input(|i| i.pointer.hover_pos())?;
            nearest(overlay, grid, b, p)
        });
        for (handle, at) in handles(grid, b) {
            let Some(p) = overlay.point(at) else {
                continue;
            };
            let radius = if lit == Some(handle) { 7.0 } else { 5.0 };
            let fill = match handle {
                Handle::Face { axis, .. } => AXIS[axis],
                Handle::Centre => egui::Color32::WHITE,
            };
            painter.circle(p, radius, fill, egui::Stroke::new(1.5, EDGE));
        }
    }
}

/// The region tool's box.
fn region(state: &State) -> VoxelBox {
    let (min, max) = state.tools.region;
    VoxelBox { min, max }
}

/// Each handle and where it lies, metres.
fn handles(grid: &GridSpec, b: VoxelBox) -> Vec<(Handle, DVec3)> {
    let (lo, hi) = b.faces(grid);
    let centre = (lo + hi) / 2.0;
    let mut all = vec![(Handle::Centre, centre)];
    for axis in 0..3 {
        for high in [false, true] {
            let mut at = centre;
            at[axis] = if high { hi[axis] } else { lo[axis] };
            all.push((Handle::Face { axis, high }, at));
        }
    }
    all
}

/// The handle nearest pointer position `p` on screen, within [`GRAB`].
fn nearest(overlay: &Overlay, grid: &GridSpec, b: VoxelBox, p: egui::Pos2) -> Option<Handle> {
    if !b.fits(grid.dims) {
        return None;
    }
    handles(grid, b)
        .into_iter()
        .filter_map(|(handle, at)| Some((handle, overlay.point(at)?.distance(p))))
        .filter(|&(_, d)| d <= GRAB)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(handle, _)| handle)
}

/// The box after `held`'s handle went from the press to pointer position `now`.
fn dragged(
    overlay: &Overlay,
    grid: &GridSpec,
    held: Held,
    now: egui::Pos2,
    shift: bool,
) -> VoxelBox {
    let VoxelBox { mut min, mut max } = held.start;
    let handles = handles(grid, held.start);
    let at = |h: Handle| handles.iter().find(|(k, _)| *k == h).map(|(_, p)| *p);
    match held.handle {
        Handle::Face { axis, high } => {
            let Some(steps) = at(held.handle).and_then(|p| {
                let mut step = p;
                step[axis] += grid.voxel_size[axis];
                voxels_along(overlay, (p, step), now - held.press)
            }) else {
                return held.start;
            };
            if shift {
                shift_axis(&mut min, &mut max, axis, steps, grid.dims[axis]);
            } else if high {
                max[axis] = offset(max[axis], steps).clamp(min[axis], grid.dims[axis] - 1);
            } else {
                min[axis] = offset(min[axis], steps).clamp(0, max[axis]);
            }
        }
        Handle::Centre => {
            let Some(centre) = at(Handle::Centre) else {
                return held.start;
            };
            let on_plane = |p: egui::Pos2| {
                let (origin, direction) = overlay.ray(p);
                let t = (centre.z - origin.z) / direction.z;
                (direction.z.abs() > 1e-9 && t > 0.0).then(|| origin + direction * t)
            };
            let (Some(from), Some(to)) = (on_plane(held.press), on_plane(now)) else {
                return held.start;
            };
            for axis in 0..2 {
                let steps = ((to[axis] - from[axis]) / grid.voxel_size[axis]).round() as i64;
                shift_axis(&mut min, &mut max, axis, steps, grid.dims[axis]);
            }
        }
    }
    VoxelBox { min, max }
}

/// How many voxels pointer motion `moved` covers along the on-screen direction of the segment
/// `step` (one voxel along an axis), rounded; none when that axis points at the eye.
fn voxels_along(overlay: &Overlay, step: (DVec3, DVec3), moved: egui::Vec2) -> Option<i64> {
    let (a, b) = (overlay.point(step.0)?, overlay.point(step.1)?);
    let per_voxel = b - a;
    let length2 = per_voxel.length_sq();
    (length2 >= 0.25).then(|| (moved.dot(per_voxel) / length2).round() as i64)
}

/// `i + steps`, stopped at 0.
fn offset(i: usize, steps: i64) -> usize {
    (i as i64 + steps).max(0) as usize
}

/// Moves `min..=max` along `axis` by `steps`, as far as the grid's `dims` voxels allow.
fn shift_axis(min: &mut [usize; 3], max: &mut [usize; 3], axis: usize, steps: i64, dims: usize) {
    let steps = steps.clamp(-(min[axis] as i64), (dims - 1 - max[axis]) as i64);
    min[axis] = offset(min[axis], steps);
    max[axis] = offset(max[axis], steps);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shift_stops_at_the_grid_and_keeps_the_size() {
        let (mut min, mut max) = ([3, 0, 0], [7, 0, 0]);
        shift_axis(&mut min, &mut max, 0, -10, 10);
        assert_eq!((min[0], max[0]), (0, 4));
        shift_axis(&mut min, &mut max, 0, 100, 10);
        assert_eq!((min[0], max[0]), (5, 9));
        shift_axis(&mut min, &mut max, 0, -2, 10);
        assert_eq!((min[0], max[0]), (3, 7));
    }
}
