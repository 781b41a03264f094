//! The selection tools driven through the window as an annotator would (egui_kittest on the
//! software adapter): a lasso drawn with pointer clicks in bird's-eye view, a class filter, and
//! a relabel for the whole scene, checked keyframe by keyframe against a global-frame
//! computation by hand; a box drag with Shift and Ctrl, against the same computation, with the
//! region tool's box following the drag; picking through a camera tile, and a box on the enlarged
//! camera image against the renderer's own picking of its pixels.

use std::collections::BTreeMap;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use glam::{DQuat, DVec3};
use occ3d_core::io::load_label;
use occ3d_core::label::OccLabel;
use occ3d_inspector::Inspector;
use occ3d_render::camera_pick::{first_hits, pick_camera};

use crate::common::temp_dir;
use crate::inspector::{
    click_at, click_in_panel, drag, inspector, loaded, viewport_pixel, wait_for, writable_sample,
};
use crate::scene_edits::{ego_poses, frames_of, replays_alone};

/// The ego-frame x-y under viewport point `p`, from the view's own pixel rays.
fn ground(h: &Harness<'_, Inspector>, p: egui::Pos2) -> [f64; 2] {
    let (size, local) = viewport_pixel(h, p);
    let (o, _) = h
        .state()
        .orbit()
        .view()
        .rays(size[0], size[1])
        .ray(local.x as f64, local.y as f64);
    [o.x, o.y]
}

/// Whether `p` is inside `polygon`, by the winding number (the library uses crossings).
fn winds_around(polygon: &[[f64; 2]], p: [f64; 2]) -> bool {
    let mut turn = 0.0f64;
    for (a, b) in polygon.iter().zip(polygon.iter().cycle().skip(1)) {
        let (ax, ay) = (a[0] - p[0], a[1] - p[1]);
        let (bx, by) = (b[0] - p[0], b[1] - p[1]);
        turn += (ax * by - ay * bx).atan2(ax * bx + ay * by);
    }
    turn.abs() > std::f64::consts::PI
}

/// The voxels of `label` (ego pose `here`) whose centre, carried into the ego frame of pose
/// `drawn`, lies inside `inside`, and whose class passes `class_ok`.
fn expected(
    label: &OccLabel,
    here: (DQuat, DVec3),
    drawn: (DQuat, DVec3),
    inside: impl Fn([f64; 2]) -> bool,
    class_ok: impl Fn(u8) -> bool,
) -> Vec<usize> {
    (0..label.grid.len())
        .filter(|&f| {
            let c = label.grid.voxel_center(label.grid.unflat(f));
            let global = here.0 * c + here.1;
            let p = drawn.0.inverse() * (global - drawn.1);
            class_ok(label.semantics.as_slice()[f]) && inside([p.x, p.y])
        })
        .collect()
}

/// Clicks the widget labelled `label` right of the viewport (the legend on the left has the
/// same class names).
fn click_right_of_viewport(h: &mut Harness<'_, Inspector>, label: &str) {
    let right = h.state().viewport_rect().unwrap().max.x;
    let pick = |h: &Harness<'_, Inspector>| {
        h.get_all_by_label(label)
            .position(|n| n.rect().min.x >= right)
            .unwrap_or_else(|| panic!("no {label} right of the viewport"))
    };
    let n = pick(h);
    h.get_all_by_label(label).nth(n).unwrap().scroll_to_me();
    h.run_steps(20);
    let n = pick(h);
    h.get_all_by_label(label).nth(n).unwrap().click();
}

#[test]
fn a_lasso_with_a_class_filter_relabels_the_object_in_every_keyframe_of_the_scene() {
    let dir = temp_dir("select-lasso");
    let root = writable_sample(&dir);
    let frames = frames_of(&root);
    let poses = ego_poses(&root);
    let before: Vec<OccLabel> = frames.iter().map(|f| load_label(&f.1).unwrap()).collect();
    let mut h = inspector(root.clone());
    wait_for(&mut h, "the first frame", loaded(0));
    h.key_press(egui::Key::B);
    h.key_press(egui::Key::L);
    h.run_steps(2);
    assert!(h.state().orbit().bev);
    // A pentagon around a point left of the ego, clicked corner by corner, closed with Enter.
    let rect = h.state().viewport_rect().unwrap();
    let centre = rect.center() + egui::vec2(-60.0, -40.0);
    let corners: Vec<egui::Pos2> = (0..5)
        .map(|n| {
            let a = n as f32 * std::f32::consts::TAU / 5.0;
            centre + 70.0 * egui::vec2(a.cos(), a.sin())
        })
        .collect();
    for &c in &corners {
        click_at(&mut h, c, egui::Modifiers::NONE);
    }
    assert_eq!(h.state().selecting().lasso.len(), 5);
    h.key_press(egui::Key::Enter);
    h.run_steps(2);
    assert!(h.state().selecting().lasso.is_empty(), "Enter closes it");
    let polygon: Vec<[f64; 2]> = corners.iter().map(|&c| ground(&h, c)).collect();
    let shown = (frames[0].0.clone(), poses[&frames[0].0]);
    let all = expected(
        &before[0],
        shown.1,
        shown.1,
        |p| winds_around(&polygon, p),
        |_| true,
    );
    assert_eq!(
        h.state().selecting().voxels.as_slice(),
        all.iter().map(|&f| f as u32).collect::<Vec<_>>()
    );

    // Filter on the static class the lasso holds most of; relabel it to another static class.
    let tax = before[0].taxonomy();
    let mut by_class = BTreeMap::<u8, usize>::new();
    for &f in &all {
        *by_class
            .entry(before[0].semantics.as_slice()[f])
            .or_default() += 1;
    }
    let (&class, _) = by_class
        .iter()
        .filter(|(c, _)| {
            tax.is_unboxed_static(**c) && **c != tax.free_id() && **c != tax.general_object
        })
        .max_by_key(|(_, n)| **n)
        .expect("a static class inside the lasso");
    let target = if tax.name(class) == "vegetation" {
        15
    } else {
        16
    };
    click_in_panel(&mut h, "only these classes:");
    h.run_steps(2);
    click_right_of_viewport(&mut h, tax.name(class));
    h.run_steps(2);
    let want0 = expected(
        &before[0],
        shown.1,
        shown.1,
        |p| winds_around(&polygon, p),
        |c| c == class,
    );
    assert!(
        want0.len() > 20,
        "the lasso holds {} voxels of {}",
        want0.len(),
        tax.name(class)
    );
    assert_eq!(h.state().selecting().voxels.len(), want0.len());
    h.get_by_label_contains(&format!("{} voxels selected", want0.len()));

    h.get_by_label_contains("the whole scene (4 kf)")
        .scroll_to_me();
    h.run_steps(20);
    h.get_by_label_contains("the whole scene (4 kf)").click();
    h.run_steps(2);
    h.state_mut().selection_panel_mut().relabel_class = target;
    click_in_panel(&mut h, "Relabel");
    h.run_steps(2);
    assert!(
        h.state().scene_plan().is_some(),
        "a scene edit preview: {:?}",
        h.state().editor().message
    );
    click_in_panel(&mut h, "Apply to the scene");
    h.run_steps(2);
    wait_for(&mut h, "the shown frame read again", loaded(0));
    // Every keyframe: exactly its voxels of the class inside the lasso, carried through the
    // poses, took the new class.
    let mut changed_files = Vec::new();
    for (k, (f, b)) in frames.iter().zip(&before).enumerate() {
        let after = load_label(&f.1).unwrap();
        let want = expected(
            b,
            poses[&f.0],
            shown.1,
            |p| winds_around(&polygon, p),
            |c| c == class,
        );
        let changed: Vec<usize> = (0..b.grid.len())
            .filter(|&v| after.semantics.as_slice()[v] != b.semantics.as_slice()[v])
            .collect();
        assert_eq!(changed, want, "keyframe {k}");
        assert!(
            changed
                .iter()
                .all(|&v| after.semantics.as_slice()[v] == target)
        );
        assert!(k > 0 || !want.is_empty());
        if !want.is_empty() {
            changed_files.push(f.1.clone());
        }
    }
    assert!(
        changed_files.len() >= 2,
        "the object is in several keyframes"
    );
    drop(h);
    replays_alone(dir.path(), &changed_files.iter().collect::<Vec<_>>());
}

/// A point of camera `camera`'s tile whose pixel shows a voxel of `class`, with that voxel, by
/// picking through the image on a grid of tile points.
fn tile_point_showing(
    h: &Harness<'_, Inspector>,
    camera: usize,
    class: u8,
) -> Option<(egui::Pos2, usize)> {
    let app = h.state();
    let (frame, codes) = (app.frame()?, app.scene_codes()?);
    let rect = app.camera_strip().tile_rect(camera)?;
    let cam = &frame.cameras[camera].camera;
    let scale = rect.width() / cam.width as f32;
    let grid = &frame.label.grid;
    for y in (2..rect.height() as i32 - 2).step_by(3) {
        for x in (2..rect.width() as i32 - 2).step_by(3) {
            let at = rect.min + egui::vec2(x as f32 + 0.25, y as f32 + 0.25);
            let local = (at - rect.min) / scale;
            let hit = pick_camera(grid, codes, cam, local.x as f64, local.y as f64);
            if let Some(ijk) = hit
                && frame.label.semantics.get(ijk) == class
            {
                return Some((at, grid.flat(ijk)));
            }
        }
    }
    None
}

#[test]
fn clicking_a_car_in_a_camera_tile_highlights_its_voxels_and_a_camera_box_selects_what_it_covers() {
    let mut h = crate::inspector::inspector(crate::inspector::bundled_sample());
    wait_for(&mut h, "the first frame", loaded(0));
    wait_for(&mut h, "the camera tiles", |s| s.cameras_ready());
    let car = 4;
    let (camera, (at, flat)) = (0..6)
        .find_map(|c| tile_point_showing(&h, c, car).map(|p| (c, p)))
        .expect("a car in some camera");
    h.hover_at(at);
    h.run_steps(2);
    let ijk = h.state().frame().unwrap().label.grid.unflat(flat);
    assert_eq!(
        h.state().probes().0.map(|f| f.ijk),
        Some(ijk),
        "the hover is the pixel's voxel"
    );
    h.get_by_label(&format!("voxel [{}, {}, {}]", ijk[0], ijk[1], ijk[2]));
    click_at(&mut h, at, egui::Modifiers::NONE);
    h.run_steps(2);
    // The car's voxels: the 26-connected voxels of its class, by the brute-force growth of
    // the component test (here the library's flood fill, itself checked against it).
    let label = &h.state().frame().unwrap().label;
    let component = occ3d_core::edit::component::connected_component(&label.semantics, flat);
    let highlight = h
        .state()
        .layers()
        .unwrap()
        .highlight
        .clone()
        .expect("a highlight");
    let lit: Vec<u32> = (0..label.grid.len())
        .filter(|&v| highlight.as_slice()[v] != 0)
        .map(|v| v as u32)
        .collect();
    assert_eq!(lit, component);
    assert!(component.len() > 5, "a whole car, not a voxel");
    assert_eq!(
        h.state().probes().1.map(|f| f.ijk),
        Some(ijk),
        "the click pins the voxel"
    );

    // The click enlarged the camera: a box dragged there selects the voxels its pixels show.
    wait_for(&mut h, "the enlarged camera", |s| {
        s.camera_strip().enlarged_rect().is_some()
    });
    h.key_press(egui::Key::M);
    h.run_steps(2);
    let (shown, rect) = h.state().camera_strip().enlarged_rect().unwrap();
    assert_eq!(shown, camera);
    let (a, b) = (rect.min + rect.size() * 0.3, rect.min + rect.size() * 0.6);
    drag(&mut h, a, b, egui::Modifiers::NONE);
    let app = h.state();
    let frame = app.frame().unwrap();
    let cam = &frame.cameras[camera].camera;
    let scale = rect.width() / cam.width as f32;
    let px = |p: egui::Pos2| {
        let l = (p - rect.min) / scale;
        [l.x as f64, l.y as f64]
    };
    let ([x0, y0], [x1, y1]) = (px(a), px(b));
    let polygon = [[x0, y0], [x1, y0], [x1, y1], [x0, y1]];
    let want = first_hits(&frame.label.grid, app.scene_codes().unwrap(), cam, &polygon);
    // (Highlighting the selection changes no voxel's being drawn, so the codes now serve.)
    assert!(!want.is_empty());
    assert_eq!(app.selecting().voxels.as_slice(), &want[..]);
}

#[test]
fn boxes_dragged_with_shift_and_ctrl_add_and_subtract_and_the_region_box_follows() {
    let mut h = crate::inspector::inspector(crate::inspector::bundled_sample());
    wait_for(&mut h, "the first frame", loaded(0));
    h.key_press(egui::Key::B);
    h.key_press(egui::Key::M);
    h.run_steps(2);
    let rect = h.state().viewport_rect().unwrap();
    let c = rect.center();
    let boxes = [
        (
            c + egui::vec2(-120.0, -80.0),
            c + egui::vec2(10.0, 30.0),
            egui::Modifiers::NONE,
        ),
        (
            c + egui::vec2(40.0, -60.0),
            c + egui::vec2(140.0, 90.0),
            egui::Modifiers::SHIFT,
        ),
        (
            c + egui::vec2(-60.0, -20.0),
            c + egui::vec2(80.0, 10.0),
            egui::Modifiers::COMMAND,
        ),
    ];
    let mut drawn = Vec::new();
    for (a, b, m) in boxes {
        drag(&mut h, a, b, m);
        let (ga, gb) = (ground(&h, a), ground(&h, b));
        drawn.push((
            [ga[0].min(gb[0]), ga[1].min(gb[1])],
            [ga[0].max(gb[0]), ga[1].max(gb[1])],
            m,
        ));
        // The region tool's box follows the drag: the columns under its corners, every height.
        let label = &h.state().frame().unwrap().label;
        let g = &label.grid;
        let cell = |p: [f64; 2], a: usize| ((p[a] - g.min[a]) / g.voxel_size[a]).floor() as usize;
        let want = (
            [
                cell(ga, 0).min(cell(gb, 0)),
                cell(ga, 1).min(cell(gb, 1)),
                0,
            ],
            [
                cell(ga, 0).max(cell(gb, 0)),
                cell(ga, 1).max(cell(gb, 1)),
                g.dims[2] - 1,
            ],
        );
        assert_eq!(h.state().state().tools.region, want);
    }
    assert_eq!(h.state().selecting().selection.shapes.len(), 3);
    let label = h.state().frame().unwrap().label.clone();
    let inside = |p: [f64; 2], (lo, hi): ([f64; 2], [f64; 2])| {
        (lo[0]..=hi[0]).contains(&p[0]) && (lo[1]..=hi[1]).contains(&p[1])
    };
    let want: Vec<u32> = (0..label.grid.len())
        .filter(|&f| {
            let c = label.grid.voxel_center(label.grid.unflat(f));
            let p = [c.x, c.y];
            let (one, two, three) = (
                inside(p, (drawn[0].0, drawn[0].1)),
                inside(p, (drawn[1].0, drawn[1].1)),
                inside(p, (drawn[2].0, drawn[2].1)),
            );
            (one || two) && !three
        })
        .map(|f| f as u32)
        .collect();
    assert!(!want.is_empty());
    assert_eq!(h.state().selecting().voxels.as_slice(), &want[..]);
    let mut counts = BTreeMap::<u8, usize>::new();
    for &v in &want {
        *counts
            .entry(label.semantics.as_slice()[v as usize])
            .or_default() += 1;
    }
    assert_eq!(
        h.state().selecting().counts,
        counts.into_iter().collect::<Vec<_>>()
    );
    h.get_by_label_contains(&format!("{} voxels selected", want.len()));
    // Ctrl+D selects nothing.
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::D);
    h.run_steps(2);
    assert!(h.state().selecting().voxels.is_empty());
    assert!(h.state().layers().unwrap().highlight.is_none());
}
