//! Edits never go on a stale copy of a label. A frame the loader read ahead of time is shown as
//! its file is now, not as it was read: after this window saved it (the next-unreviewed frame,
//! which is prefetched, can be the shown frame itself) and after another program wrote it. And
//! while a scene edit's keyframe is read again, edits wait for it. Made on the copy from before,
//! they were saved as a label that the file's journal does not replay to, which the monkey found.

use std::time::{Duration, Instant};

use egui_kittest::Harness;
use occ3d_core::io::{load_label, save_label};
use occ3d_inspector::{Action, EditAction, Inspector, SceneStep, Scope};

use crate::inspector::{loaded, opened_copy, wait_for};
use crate::scene_edits::replays_alone;

/// Shows frame `index` and lets the loader prefetch after it (the sample's frames take tens of
/// milliseconds each).
fn show(h: &mut Harness<'_, Inspector>, index: usize) {
    h.state_mut().go_to(index);
    wait_for(h, "the frame", loaded(index));
    let started = Instant::now();
    while started.elapsed() < Duration::from_secs(2) {
        h.run_steps(1);
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// An occupied voxel of the shown frame, and a class it does not have.
fn target(h: &Harness<'_, Inspector>, nth: usize) -> (usize, u8) {
    let label = &h.state().frame().unwrap().label;
    let free = label.taxonomy().free_id();
    let flat = (0..label.grid.len())
        .filter(|&f| label.semantics.as_slice()[f] != free)
        .nth(nth)
        .expect("occupied voxels");
    let class = (label.semantics.as_slice()[flat] + 1) % free;
    (flat, class)
}

#[test]
fn a_prefetched_frame_whose_file_changed_since_is_read_again() {
    let (dir, mut h) = opened_copy("stale-prefetch");
    // Frames 2 to 4 reviewed: after frame 1, the next unreviewed frame is frame 1 itself.
    for i in 1..4 {
        show(&mut h, i);
        h.key_press(egui::Key::O);
    }
    show(&mut h, 0);

    // An edit of frame 1, saved; away to frame 2 and back: frame 1 as saved.
    let path = h.state().frame().unwrap().frame.label.clone();
    let (flat, class) = target(&h, 0);
    h.state_mut().tools_mut().class = class;
    assert!(h.state_mut().paint_at(flat).unwrap() > 0);
    h.state_mut().save().unwrap();
    show(&mut h, 1);
    show(&mut h, 0);
    assert!(
        h.state().frame().unwrap().label == load_label(&path).unwrap(),
        "frame 1 is shown as saved"
    );
    // Another edit and save: the journal replays to the saved file.
    let (flat, class) = target(&h, 5000);
    h.state_mut().tools_mut().class = class;
    assert!(h.state_mut().paint_at(flat).unwrap() > 0);
    h.state_mut().save().unwrap();
    replays_alone(dir.path(), &[&path]);

    // Another program rewrites frame 2 while frame 1 is shown and frame 2 is prefetched.
    let other = h.state().source().unwrap().frames[1].label.clone();
    let mut written = load_label(&other).unwrap();
    let free = written.taxonomy().free_id();
    let changed: Vec<usize> = (0..written.grid.len())
        .filter(|&f| written.semantics.as_slice()[f] != free)
        .take(100)
        .collect();
    for &f in &changed {
        written.semantics.as_mut_slice()[f] = free;
    }
    save_label(&other, &written).unwrap();
    show(&mut h, 1);
    assert!(
        h.state().frame().unwrap().label.semantics == written.semantics,
        "frame 2 is shown as the other program wrote it"
    );
}

#[test]
fn edits_wait_while_a_scene_edit_reads_the_shown_frame_again() {
    let (dir, mut h) = opened_copy("scene-reread");
    let path = h.state().frame().unwrap().frame.label.clone();
    // A scene edit planned from a manmade voxel (a static class, carried to every keyframe).
    let label = &h.state().frame().unwrap().label;
    let manmade = label.taxonomy().id_of("manmade").unwrap();
    let vegetation = label.taxonomy().id_of("vegetation").unwrap();
    let flat = (0..label.grid.len())
        .find(|&f| label.semantics.as_slice()[f] == manmade)
        .unwrap();
    h.state_mut().tools_mut().scope = Scope::Scene;
    h.state_mut().tools_mut().class = vegetation;
    assert!(h.state_mut().paint_at(flat).unwrap() > 0, "planned");
    let ctx = h.ctx.clone();
    h.state_mut()
        .apply(&ctx, Action::Edit(EditAction::Scene(SceneStep::Apply)));
    assert!(h.state().state().frames.rereading);

    // Before the shown frame is read again, a keyframe edit is refused: it would be made on the
    // label from before the scene edit.
    h.state_mut().tools_mut().scope = Scope::Keyframe;
    let (other, class) = target(&h, 3000);
    h.state_mut().tools_mut().class = class;
    let refused = h.state_mut().paint_at(other).unwrap_err().to_string();
    assert!(refused.contains("being read again"), "{refused}");
    assert!(!h.state().is_dirty());

    // Once it is shown again, the edit goes on the label as saved, and the save replays.
    wait_for(&mut h, "the frame read again", |s| {
        !s.state().frames.rereading
    });
    assert!(h.state().frame().unwrap().label == load_label(&path).unwrap());
    assert!(h.state_mut().paint_at(other).unwrap() > 0);
    h.state_mut().save().unwrap();
    replays_alone(dir.path(), &[&path]);
}
