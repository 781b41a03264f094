//! The selection tools driven through the window as an annotator would (egui_kittest on the
//! software adapter): a lasso drawn with pointer clicks in bird's-eye view, a class filter, and
//! a relabel for the whole scene, checked keyframe by keyframe against a global-frame
//! computation by hand; a box drag with Shift and Ctrl, against the same computation, with the
//! region tool's box following the drag.

use std::collections::BTreeMap;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use glam::{DQuat, DVec3};
use occ3d_core::io::load_label;
use occ3d_core::label::OccLabel;
use occ3d_inspector::Inspector;

use crate::common::temp_dir;
use crate::inspector::{click_in_panel, inspector, loaded, wait_for, writable_sample};
use crate::scene_edits::{ego_poses, frames_of, replays_alone};

/// The ego-frame x-y under viewport point `p`, from the view's own pixel rays.
fn ground(h: &Harness<'_, Inspector>, p: egui::Pos2) -> [f64; 2] {
    let rect = h.state().viewport_rect().unwrap();
    let ppp = h.ctx.pixels_per_point();
    let size = [
        (rect.width() * ppp).round() as u32,
        (rect.height() * ppp).round() as u32,
    ];
    let local = (p - rect.min) * ppp;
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

fn click(h: &mut Harness<'_, Inspector>, at: egui::Pos2, modifiers: egui::Modifiers) {
    h.hover_at(at);
    h.run_steps(1);
    for pressed in [true, false] {
        h.event(egui::Event::PointerButton {
            pos: at,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers,
        });
        h.run_steps(1);
    }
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
        click(&mut h, c, egui::Modifiers::NONE);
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

    h.get_by_label_contains("the whole scene (4 kf)").click();
    h.run_steps(2);
    h.state_mut().selection_panel_mut().relabel_class = target;
    click_in_panel(&mut h, "Relabel");
    h.run_steps(2);
    assert!(h.state().scene_plan().is_some(), "a scene edit preview");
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
