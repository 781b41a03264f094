//! Saves that fail, driven through the window: a full disk and a read-only root, injected on
//! the UI thread for the root's folder only (`io::write_faults`). The window says what
//! happened, the label file and its journal stay byte for byte as they were, the edits stay in
//! the window and in an autosave (outside the root when the root cannot take it), from which
//! they are recovered; once the fault is gone the same save succeeds and replays. And a root
//! open in another inspector (its lock file held by a live process) opens read-only, while a
//! stale lock is taken over.

use occ3d_core::edit::journal::{autosave_path, fallback_autosave_path, original_path};
use occ3d_core::edit::{Document, EditCommand};
use occ3d_core::io::load_label;
use occ3d_core::io::write_faults::fail_writes_under;
use occ3d_inspector::Inspector;

use crate::common::{files_under, temp_dir};
use crate::inspector::{inspector, loaded, wait_for, writable_sample};
use crate::scene_edits::replays_alone;

fn edit(h: &mut egui_kittest::Harness<'_, Inspector>) {
    let label = &h.state().frame().unwrap().label;
    let voxels: Vec<u32> = (0..label.grid.len() as u32)
        .step_by(997)
        .take(200)
        .collect();
    let command = EditCommand::SetClass { voxels, class: 16 };
    h.state_mut().apply_edit("paint", command).unwrap();
    h.run_steps(1);
}

fn save(h: &mut egui_kittest::Harness<'_, Inspector>) {
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::S);
    h.run_steps(2);
}

#[test]
fn a_save_on_a_full_disk_or_a_read_only_root_changes_nothing_and_keeps_the_edits() {
    for (errno, what) in [
        (28, "No space left on device"),
        (30, "Read-only file system"),
    ] {
        let dir = temp_dir("save-failure");
        let root = writable_sample(&dir);
        let gts = root.join("gts");
        let mut h = inspector(root.clone());
        wait_for(&mut h, "the first frame", loaded(0));
        let path = h.state().frame().unwrap().frame.label.clone();
        let before = files_under(&gts);
        // The root's folder refuses writes from the first edit on: its autosave too.
        fail_writes_under(Some((&gts, errno)));
        edit(&mut h);
        assert!(h.state().error().is_none(), "{:?}", h.state().error());
        let fallback = fallback_autosave_path(&path).expect("HOME is set");
        assert!(!autosave_path(&path).exists() && fallback.is_file());
        save(&mut h);
        let error = h
            .state()
            .error()
            .expect("the window says the save failed")
            .to_string();
        assert!(error.starts_with("not saved: "), "{error}");
        assert!(error.contains(what), "{error}");
        assert!(error.contains(&fallback.display().to_string()), "{error}");
        assert!(h.state().is_dirty(), "the edits stay in the window");
        assert_eq!(
            files_under(&gts),
            before,
            "{what}: nothing under the root changed"
        );
        assert!(!original_path(&path).exists());
        // The autosave outside the root recovers the edits.
        let edited = h.state().frame().unwrap().label.clone();
        let (_, recovered) = Document::recover(&path).unwrap();
        assert!(
            recovered == edited,
            "the autosave replays to the edited label"
        );
        // The fault gone, the same save goes through and replays from its journal.
        fail_writes_under(None);
        save(&mut h);
        assert!(!h.state().is_dirty(), "{:?}", h.state().error());
        assert!(load_label(&path).unwrap() == edited);
        assert!(
            !fallback.exists(),
            "the save drops the autosave outside the root too"
        );
        drop(h);
        replays_alone(dir.path(), &[&path]);
    }
}

#[test]
fn a_root_open_in_another_inspector_opens_read_only_and_a_stale_lock_is_taken_over() {
    use occ3d_core::inspect::root_lock::{Holder, LOCK_FILE};
    let dir = temp_dir("root-lock");
    let root = writable_sample(&dir);
    let lock = root.join(LOCK_FILE);
    // Pid 1 always runs on this host: a live inspector elsewhere.
    let live = Holder {
        pid: 1,
        ..Holder::this_process()
    };
    std::fs::write(&lock, serde_json::to_string(&live).unwrap()).unwrap();
    let before = files_under(&root.join("gts"));
    let mut h = inspector(root.clone());
    wait_for(&mut h, "the first frame", loaded(0));
    let error = h.state().error().expect("a warning").to_string();
    assert!(
        error.contains("open in another inspector") && error.contains("pid 1)"),
        "{error}"
    );
    let command = EditCommand::SetClass {
        voxels: vec![0],
        class: 16,
    };
    let refused = h.state_mut().apply_edit("paint", command.clone());
    assert!(refused.unwrap_err().to_string().starts_with("read-only"));
    assert!(!h.state().is_dirty());
    drop(h);
    assert_eq!(files_under(&root.join("gts")), before, "nothing written");
    assert!(lock.is_file(), "the other inspector's lock is left alone");

    // A lock whose process is gone is stale: taken over, and removed on closing.
    let dead = Holder {
        pid: u32::MAX - 7,
        ..Holder::this_process()
    };
    std::fs::write(&lock, serde_json::to_string(&dead).unwrap()).unwrap();
    let mut h = inspector(root.clone());
    wait_for(&mut h, "the first frame", loaded(0));
    assert!(h.state().error().is_none(), "{:?}", h.state().error());
    let holder: Holder = serde_json::from_str(&std::fs::read_to_string(&lock).unwrap()).unwrap();
    assert_eq!(holder.pid, std::process::id());
    assert_eq!(h.state_mut().apply_edit("paint", command).unwrap(), 1);
    drop(h);
    assert!(!lock.exists(), "closing lets the lock go");
}
