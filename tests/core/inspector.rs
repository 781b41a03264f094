//! The inspector driven as a person would, through egui_kittest on the software adapter: open
//! the bundled sample, toggle a class, change layers, step frames, pick a voxel, export a
//! screenshot, and compare a snapshot of the whole window.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use egui_kittest::kittest::Queryable;
use egui_kittest::{Harness, SnapshotOptions};
use occ3d_core::io::load_label;
use occ3d_inspector::{BUNDLED_SAMPLE, ExportTarget, Inspector};
use occ3d_render::{Frame, Gpu, Layer, View, display_codes, pick};

use crate::common::{copy_dir, set_source, temp_dir};

/// The bundled sample of this checkout.
pub fn bundled_sample() -> PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(BUNDLED_SAMPLE)
}

pub fn inspector(path: PathBuf) -> Harness<'static, Inspector> {
    Harness::builder()
        .with_size(egui::vec2(1400.0, 900.0))
        .wgpu()
        .build_eframe(move |cc| Inspector::new(cc, Some(path)))
}

/// Steps the UI until `done` holds (the loader works on its own thread).
pub fn wait_for(h: &mut Harness<'_, Inspector>, what: &str, done: impl Fn(&Inspector) -> bool) {
    let start = Instant::now();
    while !done(h.state()) {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "timed out waiting for {what}"
        );
        h.step();
        std::thread::sleep(Duration::from_millis(5));
    }
    h.step();
}

/// Clicks the widget labelled `label` in a side panel, scrolled into view first (the right
/// panel scrolls once its sections are open; the scroll is animated over a few passes).
pub fn click_in_panel(h: &mut Harness<'_, Inspector>, label: &str) {
    h.get_by_label(label).scroll_to_me();
    h.run_steps(20);
    h.get_by_label(label).click();
}

/// A primary click at window point `at` with `modifiers` held: the pointer moves there, then
/// the button is pressed and released.
pub fn click_at(h: &mut Harness<'_, Inspector>, at: egui::Pos2, modifiers: egui::Modifiers) {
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

/// A primary-button drag from `a` to `b` in six moves, with `modifiers` held throughout.
pub fn drag(
    h: &mut Harness<'_, Inspector>,
    a: egui::Pos2,
    b: egui::Pos2,
    modifiers: egui::Modifiers,
) {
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
    for n in 1..=6 {
        h.hover_at(a + (b - a) * n as f32 / 6.0);
        h.run_steps(1);
    }
    h.event(button(b, false));
    h.run_steps(1);
    h.event(egui::Event::ModifiersChanged(egui::Modifiers::NONE));
    h.run_steps(1);
}

/// The viewport's size in pixels (as it draws) and window point `p` in its pixels.
pub fn viewport_pixel(h: &Harness<'_, Inspector>, p: egui::Pos2) -> ([u32; 2], egui::Vec2) {
    let rect = h.state().viewport_rect().unwrap();
    let ppp = h.ctx.pixels_per_point();
    let size = [
        (rect.width() * ppp).round() as u32,
        (rect.height() * ppp).round() as u32,
    ];
    (size, (p - rect.min) * ppp)
}

pub fn loaded(index: usize) -> impl Fn(&Inspector) -> bool {
    move |s: &Inspector| !s.is_loading() && s.frame().is_some_and(|f| f.index == index)
}

#[test]
fn open_toggle_layers_step_and_pick_on_the_bundled_sample() {
    let mut h = inspector(bundled_sample());
    wait_for(&mut h, "the first frame", loaded(0));
    let source = h.state().source().unwrap();
    assert_eq!(source.frames.len(), 4);
    let frame = h.state().frame().unwrap();
    assert_eq!(frame.cameras.len(), 6);
    assert!(frame.truth.is_some(), "the synthetic scene has truth");

    // Hide cars from the legend.
    h.get_by_label("car").click();
    h.run_steps(2);
    assert!(!h.state().layers().unwrap().visible(4));
    let codes = h.state().scene_codes().unwrap();
    assert!(
        !codes.as_slice().contains(&5),
        "no voxel drawn with the car code"
    );
    assert!(
        codes.as_slice().contains(&12),
        "driveable surface still drawn"
    );

    // Switch to the LiDAR mask layer.
    h.get_by_label("LiDAR mask  2").click();
    h.run_steps(2);
    assert_eq!(h.state().layers().unwrap().layer, Layer::LidarMask);
    h.key_press(egui::Key::Num1);
    h.run_steps(2);
    assert_eq!(h.state().layers().unwrap().layer, Layer::Semantics);

    // Step to the next frame: the view and the layer choices are kept.
    let orbit = *h.state().orbit();
    h.key_press(egui::Key::ArrowRight);
    wait_for(&mut h, "frame 2", loaded(1));
    assert_eq!(*h.state().orbit(), orbit);
    assert!(!h.state().layers().unwrap().visible(4), "cars stay hidden");
    h.get_by_label("< Previous").click();
    wait_for(&mut h, "frame 1 again", loaded(0));

    // Hover the middle of the viewport: the inspector names the voxel the renderer's ray finds.
    let edit_heading = |h: &Harness<'_, Inspector>| h.get_by_label("Edit").rect();
    let before = edit_heading(&h);
    let rect = h.state().viewport_rect().unwrap();
    let at = rect.center() + egui::vec2(-30.0, 40.0);
    h.hover_at(at);
    h.run_steps(2);
    assert_eq!(
        edit_heading(&h),
        before,
        "the Edit panel stays put when the hover text changes"
    );
    let ppp = h.ctx.pixels_per_point();
    let size = [
        (rect.width() * ppp).round() as u32,
        (rect.height() * ppp).round() as u32,
    ];
    let local = (at - rect.min) * ppp;
    let label = &h.state().frame().unwrap().label;
    let want = pick(
        &label.grid,
        h.state().scene_codes().unwrap(),
        &h.state().orbit().view().rays(size[0], size[1]),
        local.x as u32,
        local.y as u32,
    )
    .expect("a voxel under the pointer");
    let text = format!("voxel [{}, {}, {}]", want[0], want[1], want[2]);
    h.get_by_label(&text);
    let class = label.taxonomy().name(label.semantics.get(want));
    h.get_by_label(&format!("class {class}"));

    // Click it: each camera's line says why it sees the voxel or not, as the library's camera
    // visibility rays say, and a camera the mask says sees it is among those that do.
    click_at(&mut h, at, egui::Modifiers::NONE);
    h.run_steps(1);
    let frame = h.state().frame().unwrap();
    let flat = frame.label.grid.flat(want);
    let report = occ3d_core::inspect::probe::camera_report(frame, flat, 1);
    let lines = report.lines.clone();
    // The rays drawn over the view and the tiles are the library's: its seeing cameras, their
    // first pixels and ray counts.
    assert_eq!(h.state().clicked_camera_rays(), &report.seen[..]);
    assert_eq!(
        report.seen.len(),
        lines.iter().filter(|l| l.contains("seen by")).count()
    );
    assert_eq!(lines.len(), 6);
    for line in &lines {
        h.get_by_label(line);
    }
    // The camera mask is "some camera sees it" within the LiDAR mask, over this occupancy.
    let seen = lines.iter().any(|l| l.contains("seen by"));
    if frame.label.mask_lidar.as_slice()[flat] == 1 {
        assert_eq!(
            seen,
            frame.label.mask_camera.as_slice()[flat] == 1,
            "{lines:?}"
        );
    }
    // The LiDAR line and rays come from the keyframe's rays rebuilt by the library, on the
    // loader's LiDAR worker; the line agrees with the LiDAR mask.
    let observed = frame.label.mask_lidar.as_slice()[flat] == 1;
    h.get_by_label("LiDAR: casting the keyframe's rays…");
    wait_for(&mut h, "the LiDAR answer", |s| s.clicked_lidar().is_some());
    let source = h.state().source().unwrap();
    let want = occ3d_core::inspect::lidar_probe::KeyframeLidar::of_frame(source, 0)
        .unwrap()
        .unwrap()
        .report(flat)
        .unwrap();
    assert_eq!(h.state().clicked_lidar(), Some(&want));
    assert_eq!(want.observed(), observed, "{}", want.line());
    h.get_by_label(&want.line());
}

#[test]
fn export_matches_the_headless_renderer() {
    let mut h = inspector(bundled_sample());
    wait_for(&mut h, "the first frame", loaded(0));
    let dir = temp_dir("inspector-export");
    let out = dir.path().join("view.png");
    h.state_mut()
        .export_png(&out, ExportTarget::Viewport, [320, 200])
        .unwrap();
    let png = image::open(&out).unwrap().to_rgba8();
    assert_eq!(png.dimensions(), (320, 200));
    // The same label, options and view through the headless path.
    let state = h.state();
    let frame = state.frame().unwrap();
    let label = load_label(&frame.frame.label).unwrap();
    let options = state.layers().unwrap().options(frame);
    let gpu = Gpu::headless().unwrap();
    let mut r = crate::render::uploaded(&gpu, &label, &display_codes(&label, &options));
    let view: View = state.orbit().view();
    let want = r
        .render(
            &gpu,
            &Frame {
                view: &view,
                width: 320,
                height: 200,
                background: [255, 255, 255, 255],
                ego: true,
                overlay: None,
                ids: false,
            },
        )
        .unwrap();
    let differ = want
        .rgba
        .chunks(4)
        .zip(png.as_raw().chunks(4))
        .filter(|(a, b)| a.iter().zip(*b).any(|(x, y)| x.abs_diff(*y) > 24))
        .count();
    assert!(
        differ * 200 <= 320 * 200,
        "{differ} pixels differ from the headless render"
    );
}

#[test]
fn a_corrupt_file_shows_an_error_and_the_app_keeps_running() {
    let dir = temp_dir("inspector-bad");
    let junk = dir.path().join("labels.npz");
    std::fs::write(&junk, b"definitely not a zip archive").unwrap();
    let mut h = inspector(junk.clone());
    wait_for(&mut h, "the error", |s| s.error().is_some());
    let e = h.state().error().unwrap().to_string();
    assert!(e.contains("labels.npz"), "{e}");
    assert!(h.state().frame().is_none());
    // The window still works: the help overlay opens.
    h.key_press(egui::Key::F1);
    h.run_steps(2);
    h.get_by_label("bird's-eye view on / off");
}

#[test]
fn whole_window_snapshot() {
    let mut h = inspector(bundled_sample());
    wait_for(&mut h, "the first frame", loaded(0));
    wait_for(&mut h, "the camera strip", |s| s.cameras_ready());
    wait_for(&mut h, "the consistency figures", |s| s.consistency_ready());
    h.run_steps(3);
    // All six cameras fit the default window, in the rig's two rows.
    let caption = |name: &str| h.get_by_label_contains(&format!("{name} · ")).rect();
    let window = egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(1400.0, 900.0));
    for name in [
        "CAM_FRONT_LEFT",
        "CAM_FRONT",
        "CAM_FRONT_RIGHT",
        "CAM_BACK_LEFT",
        "CAM_BACK",
        "CAM_BACK_RIGHT",
    ] {
        assert!(
            window.contains_rect(caption(name)),
            "{name} is off screen: {:?}",
            caption(name)
        );
    }
    assert!(caption("CAM_FRONT_LEFT").max.x < caption("CAM_FRONT").min.x);
    assert!(caption("CAM_FRONT").max.x < caption("CAM_FRONT_RIGHT").min.x);
    assert!(caption("CAM_FRONT").max.y < caption("CAM_BACK").min.y);
    let timing = h.get_by_label_contains("loaded in").rect();
    h.mask(timing);
    // Software rendering differs slightly between Mesa versions: allow small colour noise on a
    // few pixels.
    let options = SnapshotOptions::new()
        .threshold(2.0)
        .max_failed_pixels(6300);
    h.snapshot_options("inspector_bundled_sample", &options);
}

#[test]
fn a_consistency_figure_that_fails_leaves_the_frame_shown() {
    let dir = temp_dir("inspector-consistency");
    let root = writable_sample(&dir);
    // A copy of the scene whose first keyframe's LiDAR sweep (the consistency ROI) is corrupt;
    // the frame itself (label, images, masks) does not need it.
    let scene = dir.path().join("scene");
    copy_dir(&bundled_sample().join("../synth-0001"), &scene);
    set_source(&root, &scene);
    let ds = occ3d_core::datasets::nuscenes::NuScenes::open(&scene, None).unwrap();
    let seq = ds.sequence(ds.scene_names()[0]).unwrap();
    std::fs::write(&seq.sweeps[seq.keyframes[0].lidar].points_path, b"1234567").unwrap();
    let mut h = inspector(root);
    wait_for(&mut h, "the first frame", loaded(0));
    wait_for(&mut h, "the consistency figures", |s| s.consistency_ready());
    h.run_steps(2);
    assert!(h.state().frame().is_some_and(|f| f.index == 0));
    assert_eq!(h.state().error(), None, "no frame load failed");
    h.get_by_label("CAM_FRONT · consistency failed");
    // The next frame loads and computes its figures as usual.
    h.key_press(egui::Key::ArrowRight);
    wait_for(&mut h, "frame 2", loaded(1));
    wait_for(&mut h, "its consistency figures", |s| s.consistency_ready());
    h.run_steps(2);
    h.get_by_label_contains("CAM_FRONT · consistency mIoU");
}

/// A writable copy of the bundled generated root (its scene stays where it is).
pub fn writable_sample(dir: &tempfile::TempDir) -> PathBuf {
    let root = dir.path().join("occ3d");
    let src = bundled_sample();
    copy_dir(&src, &root);
    set_source(&root, &src.join("../synth-0001").canonicalize().unwrap());
    root
}

/// A window on a writable copy of the bundled sample (in a temporary folder named by `name`),
/// its first frame shown.
pub fn opened_copy(name: &str) -> (tempfile::TempDir, Harness<'static, Inspector>) {
    let dir = temp_dir(name);
    let mut h = inspector(writable_sample(&dir));
    wait_for(&mut h, "the first frame", loaded(0));
    (dir, h)
}

/// Points the generated root `root` at the scene `scene` (its generation.json's source).

#[test]
fn relabel_a_general_object_undo_redo_save_and_reopen() {
    use occ3d_core::edit::journal::{journal_path, original_path};
    let (_dir, mut h) = opened_copy("inspector-edit");
    let path = h.state().frame().unwrap().frame.label.clone();
    let before = load_label(&path).unwrap();
    let members = occ3d_core::edit::command::instance_voxels(&before, 1);
    assert!(!members.is_empty());

    h.get_by_label("General objects").click();
    h.run_steps(2);
    // The list says which scene-level object each is and in how many keyframes it appears, as
    // the library tracks the scene's objects (asked for in the background).
    let objects = {
        let source = h.state().source().unwrap();
        let scene = &source.frames[0].scene;
        occ3d_core::inspect::tracks::SceneObjects::of_scene(source, scene)
            .unwrap()
            .unwrap()
    };
    let track = objects.track_of(0, 1).unwrap();
    let want = format!(
        "GO 1 · {} vx · {:.1} m · {}/4 kf",
        members.len(),
        h.state().frame().unwrap().stats.instances()[0].distance,
        track.members.len()
    );
    let start = Instant::now();
    while h.query_by_label(&want).is_none() {
        assert!(start.elapsed() < Duration::from_secs(60), "no row {want:?}");
        h.step();
        std::thread::sleep(Duration::from_millis(5));
    }
    h.get_by_label_contains("GO 1 ·").click();
    h.run_steps(2);
    assert_eq!(h.state().editor().go_selected, Some(1));
    h.get_by_label(&format!(
        "GO 1 is the scene's object {}: in {} of 4 keyframes",
        track.id,
        track.members.len()
    ));
    assert!(
        h.state().layers().unwrap().highlight.is_some(),
        "the instance is highlighted"
    );
    // The cameras that see it are marked, as the library's projection says.
    let frame = h.state().frame().unwrap();
    let cameras: Vec<_> = frame.cameras.iter().map(|c| c.camera.clone()).collect();
    let mask = h.state().layers().unwrap().highlight.clone().unwrap();
    let want = occ3d_core::inspect::instances::cameras_seeing(&before.grid, &mask, &cameras);
    assert!(want.iter().any(|s| *s), "some camera sees GO 1");
    assert_eq!(h.state().cameras_seeing_highlight(), &want[..]);
    let marked = h.query_all_by_label_contains("sees the object").count();
    assert_eq!(marked, want.iter().filter(|s| **s).count());
    h.state_mut().edit_panel_mut().relabel_class = 8;
    click_in_panel(&mut h, "Relabel");
    h.run_steps(2);
    let label = &h.state().frame().unwrap().label;
    assert!(members.iter().all(|&f| label.semantics.as_slice()[f] == 8));
    assert!(h.state().is_dirty());
    // The display codes followed the edit voxel by voxel: they equal a full recomputation.
    let codes_match = |h: &Harness<'_, Inspector>| {
        let frame = h.state().frame().unwrap();
        let options = h.state().layers().unwrap().options(frame);
        *h.state().scene_codes().unwrap() == occ3d_render::display_codes(&frame.label, &options)
    };
    assert!(codes_match(&h), "codes after the relabel");
    h.get_by_label_contains("go-relabel: relabel GO 1");

    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run_steps(2);
    assert!(
        h.state().frame().unwrap().label == before,
        "undo restores the label"
    );
    assert!(codes_match(&h), "codes after the undo");
    h.key_press_modifiers(
        egui::Modifiers::COMMAND | egui::Modifiers::SHIFT,
        egui::Key::Z,
    );
    h.run_steps(2);
    let edited = h.state().frame().unwrap().label.clone();
    assert!(members.iter().all(|&f| edited.semantics.as_slice()[f] == 8));
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::S);
    h.run_steps(2);
    assert!(!h.state().is_dirty());
    drop(h);

    let saved = load_label(&path).unwrap();
    assert!(saved == edited, "the saved arrays are the edited label");
    assert!(
        members
            .iter()
            .all(|&f| saved.go_instances.as_ref().unwrap().as_slice()[f] == 0)
    );
    assert!(
        load_label(original_path(&path)).unwrap() == before,
        "the original is kept"
    );
    assert!(journal_path(&path).is_file());
}

#[test]
fn refine_region_previews_the_library_result_and_applies_it() {
    use occ3d_core::edit::region::refine_region;
    use occ3d_core::pipeline::config::RefineConfig;
    use occ3d_core::pipeline::refine::MaskedCamera;
    let dir = temp_dir("inspector-region");
    let mut h = inspector(writable_sample(&dir));
    wait_for(&mut h, "the first frame", loaded(0));
    let (min, max) = ([80, 80, 0], [130, 120, 15]);
    h.state_mut().tools_mut().region = (min, max);
    // The bundled labels were refined with the defaults; the paper's any-ray rule frees more.
    h.state_mut().tools_mut().refine.min_free_fraction = 0.0;
    h.get_by_label("Region").click();
    h.run_steps(2);
    click_in_panel(&mut h, "Refine region");
    h.run_steps(2);
    let counts = h
        .state()
        .editor()
        .preview
        .as_ref()
        .expect("a preview")
        .counts;
    // The library on the same label and cameras.
    let frame = h.state().frame().unwrap();
    let masked: Vec<MaskedCamera> = frame
        .cameras
        .iter()
        .map(|c| MaskedCamera {
            camera: c.camera.clone(),
            mask: c.mask.clone().unwrap(),
        })
        .collect();
    let cams: Vec<_> = frame.cameras.iter().map(|c| c.camera.clone()).collect();
    let config = RefineConfig {
        min_free_fraction: 0.0,
        ..RefineConfig::default()
    };
    let cmd = refine_region(&frame.label, &masked, &cams, &config, min, max).unwrap();
    let mut want = frame.label.clone();
    cmd.apply(&mut want).unwrap();
    let free = 17;
    let pairs = || {
        want.semantics
            .as_slice()
            .iter()
            .zip(frame.label.semantics.as_slice())
    };
    let removed = pairs().filter(|(a, b)| **a == free && **b != free).count();
    let relabelled = pairs()
        .filter(|(a, b)| **a != free && **b != free && a != b)
        .count();
    assert_eq!(
        [counts.added, counts.removed, counts.relabelled],
        [0, removed, relabelled],
        "refinement frees voxels and relabels ground, never adds"
    );
    assert!(removed > 0, "the region has misaligned voxels to free");
    h.get_by_label(&format!(
        "preview: 0 added · {removed} removed · {relabelled} relabelled"
    ));
    click_in_panel(&mut h, "Apply");
    h.run_steps(2);
    assert!(h.state().frame().unwrap().label == want);
    assert!(h.state().is_dirty());
}

#[test]
fn a_generated_waymo_root_opens_with_its_five_cameras_in_one_row() {
    let root = crate::waymo_generate::generated_root().clone();
    let mut h = inspector(root);
    wait_for(&mut h, "the first frame", loaded(0));
    wait_for(&mut h, "the camera strip", |s| s.cameras_ready());
    h.run_steps(3);
    let frame = h.state().frame().unwrap();
    assert_eq!(frame.label.flavour, occ3d_core::label::Flavour::Waymo);
    assert_eq!(frame.cameras.len(), 5);
    assert!(
        frame.truth.is_some(),
        "the synthetic segment's truth is found"
    );
    // The Occ3D-Waymo legend.
    for class in ["general_object", "vehicle", "walkable"] {
        h.get_by_label(class);
    }
    // The cameras left to right as they look, in one row.
    let rects: Vec<egui::Rect> = [
        "SIDE_LEFT",
        "FRONT_LEFT",
        "FRONT",
        "FRONT_RIGHT",
        "SIDE_RIGHT",
    ]
    .iter()
    .map(|name| h.get_by_label(name).rect())
    .collect();
    for pair in rects.windows(2) {
        assert!(pair[0].max.x < pair[1].min.x, "{pair:?}");
        assert!(
            (pair[0].center().y - pair[1].center().y).abs() < 1.0,
            "{pair:?}"
        );
    }
}

#[test]
fn review_keys_set_a_status_jump_to_the_next_unreviewed_and_persist() {
    use occ3d_core::review::state::Status;
    let dir = temp_dir("inspector-review");
    let root = writable_sample(&dir);
    let mut h = inspector(root.clone());
    wait_for(&mut h, "the first frame", loaded(0));
    h.key_press(egui::Key::F);
    h.run_steps(2);
    h.get_by_label("needs fix · reviewed 1/4 · all 1/4");
    // J skips to the next unreviewed frame; O marks it ok; J then skips the two reviewed ones.
    h.key_press(egui::Key::J);
    wait_for(&mut h, "frame 2", loaded(1));
    h.key_press(egui::Key::O);
    h.run_steps(2);
    h.key_press(egui::Key::J);
    wait_for(&mut h, "frame 3", loaded(2));
    // Saved at once: a second window on the root reads the statuses back.
    let mut again = inspector(root.clone());
    wait_for(&mut again, "the first frame", loaded(0));
    again.get_by_label("needs fix · reviewed 2/4 · all 2/4");
    let review = again.state().review().unwrap();
    assert_eq!(review.review(1).status, Status::Ok);
    // And the CLI lists the frame that needs a fix.
    let token = &again.state().source().unwrap().frames[0].token;
    let listed =
        crate::common::studio_ok(&["review", root.to_str().unwrap(), "--status", "needs_fix"]);
    assert!(listed.contains(token.as_str()), "{listed}");
}

#[test]
fn the_review_queue_fills_in_the_background_sorts_worst_first_and_shows_a_frame() {
    use occ3d_core::review::state::Status;
    let dir = temp_dir("inspector-queue");
    let root = writable_sample(&dir);
    let mut h = inspector(root.clone());
    wait_for(&mut h, "the first frame", loaded(0));
    h.get_by_label("queue").click();
    wait_for(&mut h, "the queue", |s| {
        s.queue_rows().is_some() && !s.queue_filling()
    });
    h.get_by_label("Worst first").click();
    h.run_steps(2);
    let rows = h.state().queue_rows().unwrap().to_vec();
    assert_eq!(rows.len(), 4);
    // The 20-sweep window spans the whole 1.5 s scene: no sweep is left to hold out, so worst
    // first is the lowest consistency first.
    assert!(
        rows.iter()
            .all(|r| r.quality.unwrap().returns_in_free.is_none())
    );
    let consistency: Vec<f64> = rows
        .iter()
        .map(|r| r.quality.unwrap().consistency_miou.unwrap())
        .collect();
    assert!(
        consistency.windows(2).all(|w| w[0] <= w[1]),
        "{consistency:?}"
    );
    // Worst first is the frames' own order here (and so is fewest occupied voxels first, shifted
    // by one); most occupied voxels first (two clicks on the header) is not. The frame index of
    // each row, and a row whose successor in the queue is not the next frame (so that J
    // following the queue differs from stepping through them).
    for _ in 0..2 {
        h.get_by_label("occupied").click();
        h.run_steps(2);
    }
    let rows = h.state().queue_rows().unwrap().to_vec();
    let frame_of = |row: &occ3d_core::review::queue::QueueRow| {
        let frames = &h.state().source().unwrap().frames;
        frames.iter().position(|f| f.token == row.token).unwrap()
    };
    let order: Vec<usize> = rows.iter().map(frame_of).collect();
    let at = (0..3)
        .find(|&i| order[i + 1] != (order[i] + 1) % 4)
        .unwrap_or_else(|| panic!("the queue order {order:?} is the frames order"));
    // A click on that row shows it; F marks it, and the queue shows the live status.
    let worst = &rows[at];
    let link = format!("{} / {}", worst.scene, &worst.token[..12]);
    h.get_by_label(&link).click();
    let (index, next) = (order[at], order[at + 1]);
    wait_for(&mut h, "the clicked frame", loaded(index));
    h.key_press(egui::Key::F);
    h.run_steps(2);
    h.get_by_label("needs_fix");
    // J follows the queue's order: the next row, worst first, is shown.
    h.key_press(egui::Key::J);
    wait_for(&mut h, "the next row's frame", loaded(next));
    // Reopened, the root keeps the status, and the cached measures come back the same.
    let mut again = inspector(root);
    wait_for(&mut again, "the first frame", loaded(0));
    again.get_by_label("queue").click();
    wait_for(&mut again, "the queue", |s| {
        s.queue_rows().is_some() && !s.queue_filling()
    });
    let review = again.state().review().unwrap();
    assert_eq!(review.review(index).status, Status::NeedsFix);
    let mut before: Vec<_> = rows
        .iter()
        .map(|r| (r.token.clone(), r.measures.clone()))
        .collect();
    let mut after: Vec<_> = again
        .state()
        .queue_rows()
        .unwrap()
        .iter()
        .map(|r| (r.token.clone(), r.measures.clone()))
        .collect();
    before.sort_by(|a, b| a.0.cmp(&b.0));
    after.sort_by(|a, b| a.0.cmp(&b.0));
    assert_eq!(before, after);
}
