//! Comparing two label sets in the window: the edited labels (A) against the `labels.orig.npz`
//! the first save kept (B). The diff layer, the flicker key and the side-by-side view are
//! checked voxel by voxel against the renderer's own display codes of each file as read from
//! disk, and the side-by-side window is compared with a snapshot.

use egui_kittest::SnapshotOptions;
use egui_kittest::kittest::Queryable;
use occ3d_core::edit::EditCommand;
use occ3d_core::edit::diff::{VoxelChange, classify};
use occ3d_core::edit::journal::original_path;
use occ3d_core::io::load_label;
use occ3d_inspector::DiffMode;
use occ3d_render::display_codes;
use occ3d_render::layers::code;

use crate::inspector::{click_in_panel, opened_copy, wait_for};

#[test]
fn the_edited_labels_against_their_originals_as_diff_flicker_and_side_by_side() {
    let (dir, mut h) = opened_copy("compare-originals");
    let path = h.state().frame().unwrap().frame.label.clone();
    let before = load_label(&path).unwrap();
    // Relabel the first 300 occupied voxels to vegetation, and save: the original is kept.
    let free = before.taxonomy().free_id();
    let voxels: Vec<u32> = (0..before.grid.len() as u32)
        .filter(|&v| ![free, 16].contains(&before.semantics.as_slice()[v as usize]))
        .take(300)
        .collect();
    let command = EditCommand::SetClass {
        voxels: voxels.clone(),
        class: 16,
    };
    assert_eq!(h.state_mut().apply_edit("paint", command).unwrap(), 300);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::S);
    h.run_steps(2);
    assert!(original_path(&path).is_file());
    let a = load_label(&path).unwrap();
    let b = load_label(original_path(&path)).unwrap();
    assert!(b == before, "the original is the file as it was");

    click_in_panel(&mut h, "with originals");
    h.run_steps(2);
    h.get_by_label_contains("B: originals (labels.orig.npz)");
    let shown_b = h.state().frame().unwrap().compare.clone().unwrap().unwrap();
    assert!(shown_b == b, "B is the original read from disk");

    // The diff layer: exactly the relabelled voxels, drawn as relabelled.
    click_in_panel(&mut h, "A vs B");
    h.run_steps(2);
    assert_eq!(h.state().layers().unwrap().diff, DiffMode::AgainstB);
    let codes = h.state().scene_codes().unwrap().clone();
    for v in 0..a.grid.len() {
        let (sa, sb) = (a.semantics.as_slice()[v], b.semantics.as_slice()[v]);
        let want = match classify(sa, sb, free) {
            Some(VoxelChange::Relabelled) => code::RELABELLED,
            Some(VoxelChange::Added) => code::ADDED,
            Some(VoxelChange::Removed) => code::REMOVED,
            None => code::EMPTY,
        };
        assert_eq!(codes.as_slice()[v], want, "voxel {v}");
    }
    let relabelled = codes
        .as_slice()
        .iter()
        .filter(|&&c| c == code::RELABELLED)
        .count();
    assert_eq!(relabelled, 300);
    click_in_panel(&mut h, "off");
    h.run_steps(2);

    // The flicker: V draws B's codes instead of A's, V again A's.
    let options = |h: &egui_kittest::Harness<'_, occ3d_inspector::Inspector>| {
        h.state().layers().unwrap().clone()
    };
    let layers = options(&h);
    let frame = h.state().frame().unwrap();
    let codes_of = |l: &occ3d_core::label::OccLabel| display_codes(l, &layers.options(frame));
    let (codes_a, codes_b) = (codes_of(&a), codes_of(&b));
    assert!(codes_a != codes_b);
    assert!(h.state().scene_codes().unwrap() == &codes_a);
    h.key_press(egui::Key::V);
    h.run_steps(2);
    assert!(h.state().scene_codes().unwrap() == &codes_b, "V shows B");
    h.key_press(egui::Key::V);
    h.run_steps(2);
    assert!(
        h.state().scene_codes().unwrap() == &codes_a,
        "V again shows A"
    );

    // Side by side: A's scene and B's, from one orbit.
    click_in_panel(&mut h, "A and B side by side");
    h.run_steps(3);
    let b_scene = h
        .state()
        .state()
        .display
        .b_scene
        .clone()
        .expect("B beside A");
    assert!(*b_scene.codes == codes_b);
    assert!(h.state().scene_codes().unwrap() == &codes_a);
    wait_for(&mut h, "the camera strip", |s| s.cameras_ready());
    h.run_steps(3);
    // The run's own temporary paths (status bar, save message) and the load time vary.
    let tmp = dir.path().to_string_lossy().into_owned();
    let varying: Vec<egui::Rect> = h
        .get_all_by_label_contains(&tmp)
        .chain(h.get_all_by_label_contains("loaded in"))
        .map(|n| n.rect())
        .collect();
    for r in varying {
        h.mask(r);
    }
    let options = SnapshotOptions::new()
        .threshold(2.0)
        .max_failed_pixels(6300);
    h.snapshot_options("inspector_compare_side_by_side", &options);
}
