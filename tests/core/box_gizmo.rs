//! The region box's 3D gizmo driven with the pointer in the perspective view (egui_kittest on
//! the software adapter): a face's handle dragged along its axis on screen resizes the box by as
//! many voxels as the drag is long, Shift moves the whole box, the centre's handle moves it over
//! the ground, a face stops at the opposite one; each release makes the box the selection's one
//! gizmo shape, whose voxels are the box's, counted here by hand. A drag off the handles orbits.

use egui_kittest::Harness;
use glam::DVec3;
use occ3d_inspector::{Inspector, SelectTool};

use crate::inspector::{bundled_sample, inspector, loaded, viewport_pixel, wait_for};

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

/// A primary drag from `a` to `b` in eight moves with `modifiers` held.
fn drag(h: &mut Harness<'_, Inspector>, a: egui::Pos2, b: egui::Pos2, modifiers: egui::Modifiers) {
    h.event(egui::Event::ModifiersChanged(modifiers));
    h.hover_at(a);
    h.run_steps(1);
    let button = |pos, pressed| egui::Event::PointerButton {
        pos,
        button: egui::PointerButton::Primary,
        pressed,
        modifiers,
    };
    h.event(button(a, true));
    for n in 1..=8 {
        h.hover_at(a + (b - a) * n as f32 / 8.0);
        h.run_steps(1);
    }
    h.event(button(b, false));
    h.run_steps(1);
    h.event(egui::Event::ModifiersChanged(egui::Modifiers::NONE));
    h.run_steps(1);
}

/// Drags the handle at `handle` (metres) by `k` voxels along `axis` on screen: by `k` times the
/// screen vector of one voxel's step there.
fn drag_face(
    h: &mut Harness<'_, Inspector>,
    handle: DVec3,
    axis: usize,
    k: f32,
    modifiers: egui::Modifiers,
) {
    let g = h.state().frame().unwrap().label.grid;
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

    // The +x face, 6 voxels further along x.
    let (lo, hi) = faces(&h);
    let c = (lo + hi) / 2.0;
    drag_face(
        &mut h,
        DVec3::new(hi.x, c.y, c.z),
        0,
        6.0,
        egui::Modifiers::NONE,
    );
    assert_eq!(h.state().state().tools.region, ([80, 80, 2], [125, 119, 9]));
    selects_the_box(&h, "the +x face");

    // The -y face, 4 voxels back along y (the box grows towards -y).
    let (lo, hi) = faces(&h);
    let c = (lo + hi) / 2.0;
    drag_face(
        &mut h,
        DVec3::new(c.x, lo.y, c.z),
        1,
        -4.0,
        egui::Modifiers::NONE,
    );
    assert_eq!(h.state().state().tools.region, ([80, 76, 2], [125, 119, 9]));
    selects_the_box(&h, "the -y face");

    // Shift and the top face: the whole box 2 voxels up, its size kept.
    let (lo, hi) = faces(&h);
    let c = (lo + hi) / 2.0;
    drag_face(
        &mut h,
        DVec3::new(c.x, c.y, hi.z),
        2,
        2.0,
        egui::Modifiers::SHIFT,
    );
    assert_eq!(
        h.state().state().tools.region,
        ([80, 76, 4], [125, 119, 11])
    );
    selects_the_box(&h, "Shift and the top face");

    // The centre, over the ground: 2.0 m along x and -1.2 m along y are 5 and -3 voxels.
    let (lo, hi) = faces(&h);
    let c = (lo + hi) / 2.0;
    let (a, b) = (screen(&h, c), screen(&h, c + DVec3::new(2.0, -1.2, 0.0)));
    drag(&mut h, a, b, egui::Modifiers::NONE);
    assert_eq!(
        h.state().state().tools.region,
        ([85, 73, 4], [130, 116, 11])
    );
    selects_the_box(&h, "the centre");

    // The bottom face dragged past the top one stops there: one layer of voxels is left.
    let (lo, hi) = faces(&h);
    let c = (lo + hi) / 2.0;
    drag_face(
        &mut h,
        DVec3::new(c.x, c.y, lo.z),
        2,
        10.0,
        egui::Modifiers::NONE,
    );
    assert_eq!(
        h.state().state().tools.region,
        ([85, 73, 11], [130, 116, 11])
    );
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
    assert_eq!(
        h.state().state().tools.region,
        ([85, 73, 11], [130, 116, 11])
    );

    // Selecting nothing drops the gizmo's shape; the next release adds a new one, from the
    // orbit the drag left.
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::D);
    h.run_steps(2);
    assert!(h.state().selecting().selection.shapes.is_empty());
    assert_eq!(h.state().selecting().gizmo_shape, None);
    let (lo, hi) = faces(&h);
    let c = (lo + hi) / 2.0;
    drag_face(
        &mut h,
        DVec3::new(hi.x, c.y, c.z),
        0,
        -3.0,
        egui::Modifiers::NONE,
    );
    assert_eq!(
        h.state().state().tools.region,
        ([85, 73, 11], [127, 116, 11])
    );
    selects_the_box(&h, "after selecting nothing");
}
