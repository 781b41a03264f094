//! The edit model: random edit sequences against undo, redo and journal replay, safe saving with
//! the original kept, recovery of an autosaved session, headless replay with `apply-edits`, and
//! a process that dies in the middle of a save (at each point of the save path, and killed).

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use occ3d_core::edit::command::instance_voxels;
use occ3d_core::edit::journal::{autosave_path, journal_path, original_path, read_journal};
use occ3d_core::edit::{Document, EditCommand, EditSession, Mask};
use occ3d_core::io::{load_label, save_label};
use occ3d_core::label::OccLabel;
use occ3d_core::rng::Rng;

use crate::common::{run_python, temp_dir};

fn bundled_label() -> std::path::PathBuf {
    let gts = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("sample-scenes/synth-0001-occ3d/gts/synth-0001/1b5536184950e8794be68f713a0b587e");
    gts.join("labels.npz")
}

fn instances(label: &OccLabel) -> Vec<u16> {
    let mut ids: Vec<u16> = label
        .go_instances
        .as_ref()
        .unwrap()
        .as_slice()
        .iter()
        .copied()
        .filter(|&v| v != 0)
        .collect();
    ids.sort_unstable();
    ids.dedup();
    ids
}

fn random_command(r: &mut Rng, label: &OccLabel) -> EditCommand {
    let n = label.grid.len() as f64;
    let voxels = |r: &mut Rng, count: usize| (0..count).map(|_| (r.f64() * n) as u32).collect();
    let ids = instances(label);
    let pick = |r: &mut Rng| ids[(r.f64() * ids.len() as f64) as usize];
    let count = 1 + (r.f64() * 3000.0) as usize;
    match (r.f64() * 6.0) as u32 {
        0 => EditCommand::SetClass {
            voxels: voxels(r, count),
            class: (r.f64() * 18.0) as u8,
        },
        1 => EditCommand::SetMask {
            voxels: voxels(r, count),
            mask: if r.f64() < 0.5 {
                Mask::Lidar
            } else {
                Mask::Camera
            },
            value: r.f64() < 0.5,
        },
        2 if !ids.is_empty() => EditCommand::RelabelInstance {
            instance: pick(r),
            class: (r.f64() * 17.0) as u8,
        },
        3 if ids.len() >= 2 => {
            let keep = pick(r);
            let merge = ids.iter().copied().find(|&i| i != keep).unwrap();
            EditCommand::MergeInstances { keep, merge }
        }
        4 if !ids.is_empty() => {
            let instance = pick(r);
            let members: Vec<u32> = instance_voxels(label, instance)
                .into_iter()
                .map(|f| f as u32)
                .step_by(2)
                .collect();
            EditCommand::SplitInstance {
                instance,
                voxels: members,
            }
        }
        _ => {
            let d = label.grid.dims;
            let min = [
                (r.f64() * (d[0] - 8) as f64) as usize,
                (r.f64() * (d[1] - 8) as f64) as usize,
                0,
            ];
            let max = [min[0] + 7, min[1] + 5, d[2] - 1];
            let len = 8 * 6 * d[2];
            EditCommand::ReplaceRegion {
                min,
                max,
                semantics: (0..len).map(|_| (r.f64() * 18.0) as u8).collect(),
                mask_lidar: (0..len).map(|_| (r.f64() < 0.5) as u8).collect(),
                mask_camera: (0..len).map(|_| (r.f64() < 0.3) as u8).collect(),
            }
        }
    }
}

fn npz_bytes(label: &OccLabel, dir: &tempfile::TempDir, name: &str) -> Vec<u8> {
    let p = dir.path().join(name);
    save_label(&p, label).unwrap();
    std::fs::read(p).unwrap()
}

#[test]
fn random_edit_sequences_undo_redo_and_replay_exactly() {
    let original = load_label(bundled_label()).unwrap();
    let dir = temp_dir("edit-property");
    let original_bytes = npz_bytes(&original, &dir, "orig.npz");
    for seed in 0..6 {
        let mut r = Rng::new(seed);
        let (mut s, mut label) = (EditSession::new(), original.clone());
        for _ in 0..25 {
            match (r.f64() * 10.0) as u32 {
                0 => {
                    s.undo(&mut label);
                }
                1 => {
                    s.redo(&mut label);
                }
                _ => {
                    let cmd = random_command(&mut r, &label);
                    s.apply(&mut label, "test", cmd).unwrap();
                }
            }
        }
        let edited = label.clone();
        assert_eq!(s.is_dirty(), !s.history().is_empty());
        // Journal replay (through JSON) gives the edited state.
        let path = dir.path().join(format!("journal-{seed}.jsonl"));
        occ3d_core::edit::journal::write_journal(&path, s.journal()).unwrap();
        let mut replayed = original.clone();
        EditSession::replay(&mut replayed, &read_journal(&path).unwrap()).unwrap();
        assert!(replayed == edited, "seed {seed}: replay differs");
        // Undo all: the original byte for byte; redo all: every command of both stacks in effect.
        let (mut ahead, mut all_applied) = (s.clone(), label.clone());
        while ahead.redo(&mut all_applied) {}
        while s.undo(&mut label) {}
        assert_eq!(
            npz_bytes(&label, &dir, "undone.npz"),
            original_bytes,
            "seed {seed}"
        );
        assert!(!s.is_dirty());
        while s.redo(&mut label) {}
        assert!(label == all_applied, "seed {seed}: redo all differs");
    }
}

#[test]
fn bad_commands_change_nothing() {
    let original = load_label(bundled_label()).unwrap();
    let (mut s, mut label) = (EditSession::new(), original.clone());
    let bad = [
        EditCommand::SetClass {
            voxels: vec![640_000],
            class: 1,
        },
        EditCommand::SetClass {
            voxels: vec![1],
            class: 40,
        },
        EditCommand::RelabelInstance {
            instance: 9999,
            class: 4,
        },
        EditCommand::ReplaceRegion {
            min: [0; 3],
            max: [1, 1, 1],
            semantics: vec![0; 3],
            mask_lidar: vec![0; 8],
            mask_camera: vec![0; 8],
        },
    ];
    for cmd in bad {
        let e = s.apply(&mut label, "test", cmd).unwrap_err().to_string();
        assert!(!e.is_empty());
    }
    assert!(label == original && s.journal().is_empty() && !s.is_dirty());
}

#[test]
fn save_keeps_the_original_writes_the_journal_and_recovers_an_autosave() {
    let dir = temp_dir("edit-save");
    let path = dir.path().join("labels.npz");
    std::fs::copy(bundled_label(), &path).unwrap();
    let before = std::fs::read(&path).unwrap();
    let (mut doc, mut label) = Document::open(&path).unwrap();
    let id = instances(&label)[0];
    doc.session
        .apply(
            &mut label,
            "go-relabel",
            EditCommand::RelabelInstance {
                instance: id,
                class: 8,
            },
        )
        .unwrap();
    assert!(doc.session.is_dirty());
    doc.autosave().unwrap();
    assert!(Document::has_autosave(&path));
    doc.save(&label).unwrap();
    assert!(!doc.session.is_dirty() && !Document::has_autosave(&path));
    assert_eq!(
        std::fs::read(original_path(&path)).unwrap(),
        before,
        "the original is kept"
    );
    let saved = load_label(&path).unwrap();
    assert!(saved == label);
    // A second session on the saved file, then a crash before saving: recover from the autosave.
    let (mut doc, mut label) = Document::open(&path).unwrap();
    doc.session
        .apply(
            &mut label,
            "paint",
            EditCommand::SetClass {
                voxels: (0..500).collect(),
                class: 15,
            },
        )
        .unwrap();
    doc.autosave().unwrap();
    let edited = label.clone();
    drop(doc);
    let (recovered, recovered_label) = Document::recover(&path).unwrap();
    assert!(recovered_label == edited);
    assert!(recovered.session.is_dirty());
    // apply-edits replays the saved journal on the original to the saved file's arrays.
    let out = dir.path().join("replayed.npz");
    let run = Command::new(env!("CARGO_BIN_EXE_occ3d-studio"))
        .args(["apply-edits"])
        .arg(original_path(&path))
        .arg(journal_path(&path))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert_eq!(std::fs::read(&out).unwrap(), std::fs::read(&path).unwrap());
    assert!(
        autosave_path(&path).is_file(),
        "the crashed session's autosave is still there"
    );
}

#[test]
fn a_save_that_dies_midway_leaves_the_old_or_the_new_file() {
    let dir = temp_dir("edit-kill");
    let original = load_label(bundled_label()).unwrap();
    let (mut s, mut label) = (EditSession::new(), original.clone());
    let mut r = Rng::new(11);
    for _ in 0..10 {
        let cmd = random_command(&mut r, &label);
        s.apply(&mut label, "test", cmd).unwrap();
    }
    let orig_path = dir.path().join("orig.npz");
    save_label(&orig_path, &original).unwrap();
    let journal = dir.path().join("edits.jsonl");
    occ3d_core::edit::journal::write_journal(&journal, s.journal()).unwrap();
    let target = dir.path().join("labels.npz");
    let old = std::fs::read(&orig_path).unwrap();
    let new = npz_bytes(&label, &dir, "new.npz");
    let replay = |crash_at: Option<&str>| {
        std::fs::write(&target, &old).unwrap();
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_occ3d-studio"));
        cmd.arg("apply-edits")
            .arg(&orig_path)
            .arg(&journal)
            .arg("--out")
            .arg(&target);
        if let Some(point) = crash_at {
            cmd.env("OCC3D_STUDIO_CRASH_AT", point);
        }
        cmd
    };
    // Deterministic: the process dies at each point of the save path.
    for (point, want_new) in [
        ("partial-write", false),
        ("before-rename", false),
        ("after-rename", true),
    ] {
        let status = replay(Some(point)).status().unwrap();
        assert!(!status.success(), "the process was to die at {point}");
        let got = std::fs::read(&target).unwrap();
        let want = if want_new { &new } else { &old };
        assert!(
            got == *want,
            "crash at {point}: the file is not the {} label",
            if want_new { "new" } else { "old" }
        );
    }
    // Real kills at arbitrary moments: whenever they land, no torn file.
    for i in 0..16u64 {
        let mut child = replay(None).spawn().unwrap();
        std::thread::sleep(Duration::from_millis(5 + i * 9));
        let _ = child.kill();
        let _ = child.wait();
        let got = std::fs::read(&target).unwrap();
        assert!(
            got == old || got == new,
            "kill {i}: the file is neither the old nor the new label"
        );
    }
    let check = "import numpy as np, sys\nfor f in sys.argv[1:]:\n    d = np.load(f)\n    assert d['semantics'].shape == (200, 200, 16)\nprint('ok')";
    let out = run_python([
        "-c",
        check,
        orig_path.to_str().unwrap(),
        dir.path().join("new.npz").to_str().unwrap(),
        target.to_str().unwrap(),
    ]);
    assert_eq!(out.trim(), "ok");
}

#[test]
fn the_readme_apply_edits_example_replays_the_bundled_journal() {
    let dir = temp_dir("edit-example");
    let out = dir.path().join("edited.npz");
    let journal = Path::new(env!("CARGO_MANIFEST_DIR")).join("sample-scenes/example-edits.jsonl");
    let text = crate::common::studio_ok(&[
        "apply-edits",
        bundled_label().to_str().unwrap(),
        journal.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        text.contains("replayed 4 journal entries (2 commands in effect"),
        "{text}"
    );
    let before = load_label(bundled_label()).unwrap();
    let after = load_label(&out).unwrap();
    for f in instance_voxels(&before, 3) {
        assert_eq!(after.semantics.as_slice()[f], 1, "GO 3 is barrier now");
        assert_eq!(after.go_instances.as_ref().unwrap().as_slice()[f], 0);
    }
    for f in instance_voxels(&before, 7) {
        assert_eq!(
            after.go_instances.as_ref().unwrap().as_slice()[f],
            6,
            "GO 7 merged into 6"
        );
    }
    for f in [320008, 320009, 320010] {
        assert_eq!(
            after.semantics.get(before.grid.unflat(f)),
            before.semantics.as_slice()[f],
            "the paint was undone"
        );
    }
}

#[test]
fn reviewed_marks_are_journaled_undoable_and_persist() {
    let dir = temp_dir("edit-reviewed");
    let path = dir.path().join("labels.npz");
    std::fs::copy(bundled_label(), &path).unwrap();
    let (mut doc, mut label) = Document::open(&path).unwrap();
    let mark = |instance, reviewed| EditCommand::MarkReviewed { instance, reviewed };
    assert_eq!(
        doc.session
            .apply(&mut label, "go-review", mark(2, true))
            .unwrap(),
        0
    );
    doc.session
        .apply(&mut label, "go-review", mark(5, true))
        .unwrap();
    doc.session.undo(&mut label);
    assert_eq!(doc.reviewed().iter().copied().collect::<Vec<_>>(), vec![2]);
    assert!(doc.session.is_dirty(), "a mark is an edit to save");
    doc.save(&label).unwrap();
    let (mut doc, mut label) = Document::open(&path).unwrap();
    assert_eq!(
        doc.reviewed().iter().copied().collect::<Vec<_>>(),
        vec![2],
        "persisted"
    );
    doc.session
        .apply(&mut label, "go-review", mark(2, false))
        .unwrap();
    assert!(doc.reviewed().is_empty());
    assert!(
        doc.session
            .apply(&mut label, "go-review", mark(999, true))
            .is_err(),
        "no such instance"
    );
}
