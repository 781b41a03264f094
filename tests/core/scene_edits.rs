//! Scene edits: one keyframe's edit made once for every keyframe of its scene. Checked against
//! independent global-frame computations on the bundled generated root: in the window (a general
//! object relabelled for the scene, undone in one step, each file replayed alone by
//! `apply-edits`) and in the library (a painted patch carried through the ego poses, against a
//! brute-force mapping of every voxel).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use egui_kittest::kittest::Queryable;
use glam::{DQuat, DVec3};
use occ3d_core::edit::EditCommand;
use occ3d_core::edit::journal::{journal_path, original_path};
use occ3d_core::edit::scene_history::SceneHistory;
use occ3d_core::inspect::Source;
use occ3d_core::inspect::scene_edit::EditedKeyframe;
use occ3d_core::io::load_label;
use occ3d_core::label::OccLabel;

use crate::common::{studio, temp_dir};
use crate::inspector::{click_in_panel, inspector, loaded, wait_for, writable_sample};

/// Ego -> global of each keyframe, read from `annotations.json` by hand (not through the
/// library's pose type): `(rotation, translation)` by token.
pub fn ego_poses(root: &Path) -> BTreeMap<String, (DQuat, DVec3)> {
    let text = std::fs::read_to_string(root.join("annotations.json")).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let mut out = BTreeMap::new();
    for scene in json["scene_infos"].as_object().unwrap().values() {
        for (token, info) in scene.as_object().unwrap() {
            let t = &info["ego_pose"]["translation"];
            let r = &info["ego_pose"]["rotation"];
            let f = |v: &serde_json::Value, i: usize| v[i].as_f64().unwrap();
            let rotation = DQuat::from_xyzw(f(r, 1), f(r, 2), f(r, 3), f(r, 0)).normalize();
            let translation = DVec3::new(f(t, 0), f(t, 1), f(t, 2));
            out.insert(token.clone(), (rotation, translation));
        }
    }
    out
}

/// Each general-object instance's voxels and centroid in the global frame.
fn global_instances(label: &OccLabel, pose: (DQuat, DVec3)) -> BTreeMap<u16, (Vec<usize>, DVec3)> {
    let mut out: BTreeMap<u16, (Vec<usize>, DVec3)> = BTreeMap::new();
    let ids = label.go_instances.as_ref().unwrap().as_slice();
    for (flat, &id) in ids.iter().enumerate().filter(|(_, id)| **id != 0) {
        let e = out.entry(id).or_default();
        e.0.push(flat);
        e.1 += label.grid.voxel_center(label.grid.unflat(flat));
    }
    for (voxels, c) in out.values_mut() {
        *c = pose.0 * (*c / voxels.len() as f64) + pose.1;
    }
    out
}

pub fn frames_of(root: &Path) -> Vec<(String, PathBuf)> {
    let source = Source::open(root).unwrap();
    source
        .frames
        .iter()
        .map(|f| (f.token.clone(), f.label.clone()))
        .collect()
}

/// Replays each file's journal on its original with `apply-edits`: the result must be the saved
/// file, byte for byte.
pub fn replays_alone(dir: &Path, paths: &[&PathBuf]) {
    for (n, path) in paths.iter().enumerate() {
        let out = dir.join(format!("replayed-{n}.npz"));
        let run = studio(&[
            "apply-edits",
            original_path(path).to_str().unwrap(),
            journal_path(path).to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        assert_eq!(
            std::fs::read(&out).unwrap(),
            std::fs::read(path).unwrap(),
            "{}",
            path.display()
        );
    }
}

#[test]
fn a_general_object_relabelled_for_the_scene_changes_every_keyframe_that_holds_it() {
    let dir = temp_dir("scene-edit-go");
    let root = writable_sample(&dir);
    let frames = frames_of(&root);
    let poses = ego_poses(&root);
    let before: Vec<OccLabel> = frames.iter().map(|f| load_label(&f.1).unwrap()).collect();
    let instances: Vec<_> = frames
        .iter()
        .zip(&before)
        .map(|(f, l)| global_instances(l, poses[&f.0]))
        .collect();
    // The expectation, in the global frame: a general object of the first keyframe seen in
    // others, each keyframe's instance being the one whose centroid is nearest and within 1.5 m.
    let matches = |id: u16| -> BTreeMap<usize, u16> {
        let c = instances[0][&id].1;
        let mut out = BTreeMap::new();
        for (k, inst) in instances.iter().enumerate() {
            let nearest = inst
                .iter()
                .map(|(&i, (_, g))| (g.distance(c), i))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            if let Some((d, i)) = nearest.filter(|n| n.0 <= 1.5) {
                assert!(
                    d < 1.0,
                    "keyframe {k}: GO {i} is {d:.2} m off, not a clear match"
                );
                out.insert(k, i);
            }
        }
        out
    };
    let (id, want) = instances[0]
        .keys()
        .map(|&id| (id, matches(id)))
        .find(|(_, m)| m.len() >= 3)
        .expect("a general object seen in three keyframes");

    let mut h = inspector(root.clone());
    wait_for(&mut h, "the first frame", loaded(0));
    h.get_by_label("General objects").click();
    h.run_steps(2);
    h.get_by_label_contains("the whole scene (4 kf)").click();
    h.run_steps(2);
    // Once the scene's objects are tracked, the row says in how many keyframes GO `id` is.
    let info = h.state().frame().unwrap().stats.instances();
    let info = info.iter().find(|i| i.id == id).unwrap();
    let row = format!(
        "GO {id} · {} vx · {:.1} m · {}/4 kf",
        info.voxels,
        info.distance,
        want.len()
    );
    let start = std::time::Instant::now();
    while h.query_by_label(&row).is_none() {
        assert!(start.elapsed().as_secs() < 60, "no row {row}");
        h.step();
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    h.get_by_label(&row).click();
    h.run_steps(2);
    h.state_mut().edit_panel_mut().relabel_class = 8;
    click_in_panel(&mut h, "Relabel");
    h.run_steps(2);
    // The preview lists one part per keyframe that holds the object, with its voxel count; the
    // files are untouched until it is applied.
    let plan = h
        .state()
        .scene_plan()
        .expect("a scene edit preview")
        .clone();
    let planned: BTreeMap<usize, usize> = plan
        .parts
        .iter()
        .map(|p| {
            (
                frames.iter().position(|f| f.1 == p.path).unwrap(),
                p.changes,
            )
        })
        .collect();
    let counts: BTreeMap<usize, usize> = want
        .iter()
        .map(|(&k, i)| (k, instances[k][i].0.len()))
        .collect();
    assert_eq!(planned, counts);
    for (f, b) in frames.iter().zip(&before) {
        assert!(
            load_label(&f.1).unwrap() == *b,
            "nothing saved before Apply"
        );
    }
    h.get_by_label_contains("(shown)");
    click_in_panel(&mut h, "Apply to the scene");
    h.run_steps(2);
    wait_for(&mut h, "the shown frame read again", loaded(0));
    let after: Vec<OccLabel> = frames.iter().map(|f| load_label(&f.1).unwrap()).collect();
    for (k, (a, b)) in after.iter().zip(&before).enumerate() {
        let changed: Vec<usize> = (0..b.grid.len())
            .filter(|&v| a.semantics.as_slice()[v] != b.semantics.as_slice()[v])
            .collect();
        match want.get(&k) {
            Some(i) => {
                assert_eq!(changed, instances[k][i].0, "keyframe {k}: exactly GO {i}");
                assert!(changed.iter().all(|&v| a.semantics.as_slice()[v] == 8));
            }
            None => assert!(changed.is_empty(), "keyframe {k} does not hold the object"),
        }
    }
    // The shown frame was read again from disk.
    assert!(h.state().frame().unwrap().label == after[0]);
    assert!(!h.state().is_dirty());

    // One undo restores every keyframe.
    click_in_panel(&mut h, "Undo scene edit");
    h.run_steps(2);
    wait_for(&mut h, "the shown frame read again", loaded(0));
    for (f, b) in frames.iter().zip(&before) {
        assert!(load_label(&f.1).unwrap() == *b, "{} restored", f.0);
    }
    assert!(h.state().frame().unwrap().label == before[0]);
    click_in_panel(&mut h, "Redo scene edit");
    h.run_steps(2);
    wait_for(&mut h, "the shown frame read again", loaded(0));
    for (f, a) in frames.iter().zip(&after) {
        assert!(load_label(&f.1).unwrap() == *a, "{} redone", f.0);
    }
    drop(h);
    // Every changed keyframe's journal replays alone to its saved file.
    let changed: Vec<&PathBuf> = want.keys().map(|&k| &frames[k].1).collect();
    replays_alone(dir.path(), &changed);
}

#[test]
fn a_painted_patch_is_carried_through_the_ego_poses_as_a_brute_force_mapping_says() {
    let dir = temp_dir("scene-edit-paint");
    let root = writable_sample(&dir);
    let source = Source::open(&root).unwrap();
    let poses = ego_poses(&root);
    let labels: Vec<OccLabel> = source
        .frames
        .iter()
        .map(|f| load_label(&f.label).unwrap())
        .collect();
    // Vegetation painted over every static voxel of a 9x9 column patch beside the road of the
    // first keyframe, at every height.
    let first = &labels[0];
    let grid = first.grid;
    let tax = first.taxonomy();
    let painted: Vec<u32> = (0..grid.len())
        .filter(|&v| {
            let [i, j, _] = grid.unflat(v);
            (120..129).contains(&i) && (60..69).contains(&j)
        })
        .map(|v| v as u32)
        .collect();
    let command = EditCommand::SetClass {
        voxels: painted.clone(),
        class: 16,
    };
    let edit = EditedKeyframe {
        source: &source,
        frame: 0,
        label: first,
        objects: None,
    }
    .plan("paint", &command)
    .unwrap();
    assert!(
        edit.parts.len() >= 2,
        "the patch is in other keyframes' grids"
    );
    let mut history = SceneHistory::default();
    history.apply(edit.clone()).unwrap();

    // Brute force: every voxel of every other keyframe, its centre carried to the first
    // keyframe's frame; it must now be vegetation exactly when it falls in the patch on a voxel
    // whose class was static there and is static here, and is occupied here unless it was free
    // there.
    let p0 = poses[&source.frames[0].token];
    let free = tax.free_id();
    let painted: BTreeMap<u32, bool> = painted
        .into_iter()
        .map(|v| (v, first.semantics.as_slice()[v as usize]))
        .filter(|&(_, c)| tax.is_unboxed_static(c))
        .map(|(v, c)| (v, c == free))
        .collect();
    for (k, f) in source.frames.iter().enumerate().skip(1) {
        let pk = poses[&f.token];
        let now = load_label(&f.label).unwrap();
        let was = &labels[k];
        let mut want = 0;
        for v in 0..was.grid.len() {
            let global = pk.0 * was.grid.voxel_center(was.grid.unflat(v)) + pk.1;
            let in_first = p0.0.inverse() * (global - p0.1);
            let hit = grid
                .voxel_of(in_first)
                .and_then(|ijk| painted.get(&(grid.flat(ijk) as u32)));
            let before = was.semantics.as_slice()[v];
            let reaches = hit.is_some_and(|&was_free| was_free || before != free);
            let expected = if reaches && tax.is_unboxed_static(before) {
                16
            } else {
                before
            };
            want += usize::from(expected != before);
            assert_eq!(
                now.semantics.as_slice()[v],
                expected,
                "keyframe {k} voxel {v}"
            );
        }
        let part = edit.parts.iter().find(|p| p.path == f.label);
        assert_eq!(part.map_or(0, |p| p.changes), want, "keyframe {k}'s count");
    }
    let paths: Vec<&PathBuf> = edit.parts.iter().map(|p| &p.path).collect();
    replays_alone(dir.path(), &paths);
    history.undo().unwrap();
    for (f, l) in source.frames.iter().zip(&labels) {
        assert!(load_label(&f.label).unwrap() == *l);
    }
}

#[test]
fn marking_an_object_reviewed_for_the_scene_marks_its_instance_in_every_keyframe() {
    use occ3d_core::edit::Document;
    use occ3d_core::inspect::tracks::SceneObjects;
    let dir = temp_dir("scene-edit-review");
    let root = writable_sample(&dir);
    let source = Source::open(&root).unwrap();
    let objects = SceneObjects::of_scene(&source, &source.frames[0].scene)
        .unwrap()
        .unwrap();
    let label = load_label(&source.frames[0].label).unwrap();
    let track = objects
        .tracks
        .tracks
        .iter()
        .find(|t| t.members.len() > 1 && t.members[0].0 == 0)
        .expect("an object of the first keyframe seen again");
    let shown = EditedKeyframe {
        source: &source,
        frame: 0,
        label: &label,
        objects: Some(&objects),
    };
    let command = EditCommand::MarkReviewed {
        instance: track.members[0].1,
        reviewed: true,
    };
    let edit = shown.plan("go-review", &command).unwrap();
    assert_eq!(edit.parts.len(), track.members.len());
    SceneHistory::default().apply(edit).unwrap();
    for &(k, id) in &track.members {
        let path = &source.frames[objects.frames[k]].label;
        let reviewed = Document::saved_reviewed(path).unwrap();
        assert_eq!(
            reviewed.into_iter().collect::<Vec<_>>(),
            vec![id],
            "keyframe {k}"
        );
    }
    // Masks and splits stay per keyframe; a lone label file has no scene to carry edits to.
    let mask = EditCommand::SetMask {
        voxels: vec![0],
        mask: occ3d_core::edit::Mask::Camera,
        value: true,
    };
    let e = shown.plan("mask", &mask).unwrap_err().to_string();
    assert!(e.contains("an edit of one keyframe"), "{e}");
    let lone = Source::open(&source.frames[0].label).unwrap();
    let e = EditedKeyframe {
        source: &lone,
        frame: 0,
        label: &label,
        objects: None,
    }
    .plan(
        "paint",
        &EditCommand::SetClass {
            voxels: vec![0],
            class: 15,
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("ego pose"), "{e}");
}
