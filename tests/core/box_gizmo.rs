//! The region box's 3D gizmo driven with the pointer in the perspective view (egui_kittest on
//! the software adapter): a face's handle dragged along its axis on screen resizes the box by as
//! many voxels as the drag is long, Shift moves the whole box, the centre's handle moves it over
//! the ground, a face stops at the opposite one; each release makes the box the selection's one
//! gizmo shape, whose voxels are the box's, counted here by hand. A drag off the handles orbits.

use egui_kittest::Harness;
use glam::DVec3;
use occ3d_inspector::{Inspector, SelectTool};

use crate::inspector::{bundled_sample, drag, inspector, loaded, viewport_pixel, wait_for};

/// Where point `p` (metres) is drawn in the window, from the view's own projection.
fn screen(h: &Harness<'_, Inspector>, p: DVec3) -> egui::Pos2 {
    let rect = h.state().viewport_rect().unwrap();
    let (size, _) = viewport_pixel(h, rect.min);
    let (at, _) = h
        .state()
        .orbit()
        .view()
        .rays(size[0], size[1])
        .project_segment(p, p, size[0], size[1])
        .expect("in front of the eye");
    rect.min + egui::vec2(at.x as f32, at.y as f32) / h.ctx.pixels_per_point()
}

/// The region box's outer faces, metres.
fn faces(h: &Harness<'_, Inspector>) -> (DVec3, DVec3) {
    let g = h.state().frame().unwrap().label.grid;
    let (min, max) = h.state().state().tools.region;
    let lo = DVec3::from_array(std::array::from_fn(|a| {
        g.min[a] + min[a] as f64 * g.voxel_size[a]
    }));
    let hi = DVec3::from_array(std::array::from_fn(|a| {
        g.min[a] + (max[a] + 1) as f64 * g.voxel_size[a]
    }));
    (lo, hi)
}

/// The centre of the region box's face at the low or `high` end of `axis`, metres.
fn face(h: &Harness<'_, Inspector>, axis: usize, high: bool) -> DVec3 {
    let (lo, hi) = faces(h);
    let mut at = (lo + hi) / 2.0;
    at[axis] = if high { hi[axis] } else { lo[axis] };
    at
}

/// Drags the handle of the face at the low or `high` end of `axis` by `k` voxels along the
/// axis on screen: by `k` times the screen vector of one voxel's step there.
fn drag_face(
    h: &mut Harness<'_, Inspector>,
    (axis, high): (usize, bool),
    k: f32,
    modifiers: egui::Modifiers,
) {
    let g = h.state().frame().unwrap().label.grid;
    let handle = face(h, axis, high);
    let mut step = handle;
    step[axis] += g.voxel_size[axis];
    let (a, b) = (screen(h, handle), screen(h, step));
    drag(h, a, a + (b - a) * k, modifiers);
}

/// The flat indices of the region box's voxels, by hand.
fn box_voxels(h: &Harness<'_, Inspector>) -> Vec<u32> {
    let g = h.state().frame().unwrap().label.grid;
    let (min, max) = h.state().state().tools.region;
    (0..g.len())
        .filter(|&f| {
            let ijk = g.unflat(f);
            (0..3).all(|a| (min[a]..=max[a]).contains(&ijk[a]))
        })
        .map(|f| f as u32)
        .collect()
}

/// The selection holds one shape, the gizmo's, whose voxels are the region box's.
fn selects_the_box(h: &Harness<'_, Inspector>, after: &str) {
    let s = h.state().selecting();
    assert_eq!(s.selection.shapes.len(), 1, "{after}: one gizmo shape");
    assert_eq!(*s.voxels, box_voxels(h), "{after}: the box's voxels");
}

#[test]
fn gizmo_handles_resize_and_move_the_region_box_and_select_it() {
    let mut h = inspector(bundled_sample());
    wait_for(&mut h, "the first frame", loaded(0));
    h.key_press(egui::Key::G);
    h.run_steps(2);
    assert_eq!(h.state().selecting().tool, SelectTool::Gizmo);
    h.state_mut().tools_mut().region = ([80, 80, 2], [119, 119, 9]);
    h.run_steps(2);
    let orbit = *h.state().orbit();

    // Each face drag with the box it should leave: (axis, high end), voxels, Shift.
    let none = egui::Modifiers::NONE;
    let steps = [
        (
            "the +x face, 6 further",
            (0, true),
            6.0,
            none,
            ([80, 80, 2], [125, 119, 9]),
        ),
        (
            "the -y face, 4 back",
            (1, false),
            -4.0,
            none,
            ([80, 76, 2], [125, 119, 9]),
        ),
        (
            "Shift and the top face: the whole box 2 up",
            (2, true),
            2.0,
            egui::Modifiers::SHIFT,
            ([80, 76, 4], [125, 119, 11]),
        ),
    ];
    for (what, end, k, modifiers, want) in steps {
        drag_face(&mut h, end, k, modifiers);
        assert_eq!(h.state().state().tools.region, want, "{what}");
        selects_the_box(&h, what);
    }

    // The centre, over the ground: 2.0 m along x and -1.2 m along y are 5 and -3 voxels.
    let (lo, hi) = faces(&h);
    let c = (lo + hi) / 2.0;
    let (a, b) = (screen(&h, c), screen(&h, c + DVec3::new(2.0, -1.2, 0.0)));
    drag(&mut h, a, b, none);
    assert_eq!(
        h.state().state().tools.region,
        ([85, 73, 4], [130, 116, 11])
    );
    selects_the_box(&h, "the centre");

    // The bottom face dragged past the top one stops there: one layer of voxels is left.
    drag_face(&mut h, (2, false), 10.0, none);
    let flat = ([85, 73, 11], [130, 116, 11]);
    assert_eq!(h.state().state().tools.region, flat);
    selects_the_box(&h, "the bottom face past the top");
    assert_eq!(*h.state().orbit(), orbit, "handle drags do not orbit");

    // A drag away from every handle orbits and leaves the box as it was.
    let rect = h.state().viewport_rect().unwrap();
    let corner = rect.min + egui::vec2(60.0, rect.height() - 60.0);
    drag(
        &mut h,
        corner,
        corner + egui::vec2(80.0, 0.0),
        egui::Modifiers::NONE,
    );
    assert_ne!(h.state().orbit().yaw, orbit.yaw, "the drag orbits");
    assert_eq!(h.state().state().tools.region, flat);

    // Selecting nothing drops the gizmo's shape; the next release adds a new one, from the
    // orbit the drag left.
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::D);
    h.run_steps(2);
    assert!(h.state().selecting().selection.shapes.is_empty());
    assert_eq!(h.state().selecting().gizmo_shape, None);
    drag_face(&mut h, (0, true), -3.0, none);
    assert_eq!(
        h.state().state().tools.region,
        ([85, 73, 11], [127, 116, 11])
    );
    selects_the_box(&h, "after selecting nothing");
}
