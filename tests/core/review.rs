//! `occ3d-studio review` on a copy of the bundled generated root: statuses and notes persisted in
//! `review.json`, the queue filtered, sorted and exported (the CSV read back by Python's csv
//! module), measures recomputed when a label's journal changes, and review files of other roots
//! refused.

use std::path::Path;

use crate::common::{copy_dir, run_python, set_source, studio, studio_ok, temp_dir};

fn root_copy(dir: &Path) -> std::path::PathBuf {
    let root = dir.join("root");
    copy_dir(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("sample-scenes/synth-0001-occ3d"),
        &root,
    );
    root
}

fn tokens(root: &Path) -> Vec<String> {
    let mut t: Vec<String> = std::fs::read_dir(root.join("gts/synth-0001"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    t.sort();
    t
}

#[test]
fn statuses_and_notes_persist_and_the_queue_exports_and_remeasures() {
    let dir = temp_dir("review");
    let root = root_copy(dir.path());
    let r = root.to_str().unwrap();
    let t = tokens(&root);
    let note = "wall, \"left\" side";
    studio_ok(&[
        "review",
        r,
        "--set",
        &format!("{}=needs_fix", t[1]),
        "--set",
        &format!("{}=ok", t[2]),
        "--note",
        &format!("{}={note}", t[1]),
    ]);
    let file: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root.join("review.json")).unwrap()).unwrap();
    assert_eq!(file["scenes"]["synth-0001"][&t[1]]["status"], "needs_fix");
    assert_eq!(file["scenes"]["synth-0001"][&t[1]]["note"], note);
    assert_eq!(file["scenes"]["synth-0001"][&t[2]]["status"], "ok");

    // Reopened: the filter finds the keyframe that needs a fix; the JSON holds the progress.
    let json = dir.path().join("queue.json");
    let out = studio_ok(&[
        "review",
        r,
        "--status",
        "needs_fix",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(out.contains("reviewed 2 of 4 keyframes"), "{out}");
    let queue: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(queue["keyframes"].as_array().unwrap().len(), 1);
    assert_eq!(queue["keyframes"][0]["token"], t[1].as_str());
    assert_eq!(queue["progress"]["reviewed"], 2);

    // Sorted by general objects, most first, exported as CSV: Python's csv reads it back.
    let csv = dir.path().join("queue.csv");
    studio_ok(&[
        "review",
        r,
        "--sort",
        "general-objects",
        "--desc",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    let read = run_python([
        "-c",
        "import csv,json,sys; print(json.dumps(list(csv.DictReader(open(sys.argv[1], newline='')))))",
        csv.to_str().unwrap(),
    ]);
    let rows: Vec<serde_json::Map<String, serde_json::Value>> =
        serde_json::from_str(&read).unwrap();
    assert_eq!(rows.len(), 4);
    let gos: Vec<u64> = rows
        .iter()
        .map(|r| r["general_objects"].as_str().unwrap().parse().unwrap())
        .collect();
    assert!(gos.windows(2).all(|w| w[0] >= w[1]), "{gos:?}");
    let noted = rows.iter().find(|r| r["token"] == t[1].as_str()).unwrap();
    assert_eq!(noted["note"], note);
    assert_eq!(noted["status"], "needs_fix");
    assert!(rows.iter().all(|r| r["edits"] == "0"));

    // A journal appears beside one label: that row is measured again, the others come from the
    // cache.
    let cache_of = || -> serde_json::Map<String, serde_json::Value> {
        serde_json::from_str(&std::fs::read_to_string(root.join("review-cache.json")).unwrap())
            .unwrap()
    };
    let before = cache_of();
    let journal = root
        .join("gts/synth-0001")
        .join(&t[0])
        .join("labels.journal.jsonl");
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("sample-scenes/example-edits.jsonl"),
        &journal,
    )
    .unwrap();
    studio_ok(&["review", r, "--json", json.to_str().unwrap()]);
    let queue: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let edits: Vec<u64> = queue["keyframes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|k| k["edits"].as_u64().unwrap())
        .collect();
    // Three applies and one undo: two commands in effect.
    assert_eq!(edits, [2, 0, 0, 0]);
    let after = cache_of();
    assert_eq!(after.len(), 4);
    let changed: Vec<&String> = after.keys().filter(|k| after[*k] != before[*k]).collect();
    assert_eq!(changed.len(), 1, "{changed:?}");
    assert!(changed[0].contains(&t[0]));
}

#[test]
fn review_files_of_other_roots_and_unknown_keyframes_are_refused() {
    let dir = temp_dir("review-refusals");
    let root = root_copy(dir.path());
    let r = root.to_str().unwrap();
    let unknown = studio(&["review", r, "--set", "0123=ok"]);
    assert_eq!(unknown.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&unknown.stderr).contains("no keyframe 0123"));
    let bad_status = studio(&["review", r, "--set", &format!("{}=done", tokens(&root)[0])]);
    assert_eq!(bad_status.status.code(), Some(2));
    std::fs::write(
        root.join("review.json"),
        r#"{"version": 1, "scenes": {"scene-0061": {"ca9a282c9e77460f8360f564131a8af5": {"status": "ok"}}}}"#,
    )
    .unwrap();
    let foreign = studio(&["review", r]);
    assert_eq!(foreign.status.code(), Some(2));
    let err = String::from_utf8_lossy(&foreign.stderr);
    assert!(
        err.lines().count() == 1 && err.contains("review.json") && err.contains("another root"),
        "{err}"
    );
}

#[test]
fn the_quality_columns_are_checks_measures_and_sort_worst_first() {
    let dir = temp_dir("review-quality");
    let root = root_copy(dir.path());
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("sample-scenes/synth-0001");
    set_source(&root, &scene);
    let r = root.to_str().unwrap();
    let (queue, check) = (dir.path().join("queue.json"), dir.path().join("check.json"));
    studio_ok(&[
        "review",
        r,
        "--quality",
        "--sort",
        "consistency",
        "--json",
        queue.to_str().unwrap(),
    ]);
    studio_ok(&["check", r, "--json", check.to_str().unwrap()]);
    let read = |p: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
    };
    let (queue, check) = (read(&queue), read(&check));
    let rows = queue["keyframes"].as_array().unwrap();
    assert_eq!(rows.len(), 4);
    // The default 20-sweep window spans the whole 1.5 s scene, so no keyframe has held-out
    // returns (`check` agrees below) and worst first is the lowest consistency first.
    assert!(
        rows.iter()
            .all(|k| k["quality"]["returns_in_free"].is_null())
    );
    let consistency: Vec<f64> = rows
        .iter()
        .map(|k| k["quality"]["consistency_miou"].as_f64().unwrap())
        .collect();
    assert!(
        consistency.windows(2).all(|w| w[0] <= w[1]),
        "{consistency:?}"
    );
    assert_eq!(check["rows"].as_array().unwrap().len(), 4);
    for row in check["rows"].as_array().unwrap() {
        let k = rows.iter().find(|k| k["token"] == row["keyframe"]).unwrap();
        let q = &k["quality"];
        let close = |a: &serde_json::Value, b: Option<f64>| match (a.as_f64(), b) {
            (Some(a), Some(b)) => (a - b).abs() < 1e-9,
            (None, None) => true,
            _ => false,
        };
        assert!(
            close(&q["consistency_miou"], row["consistency_miou"].as_f64()),
            "{q} {row}"
        );
        let held = &row["label_free"]["held_out"];
        let rays = held["rays"].as_f64().unwrap();
        let rate = (rays > 0.0).then(|| 100.0 * held["returns_in_free"].as_f64().unwrap() / rays);
        assert!(close(&q["returns_in_free"], rate), "{q} {row}");
    }
}

/// The bundled generated root's general objects tracked across its keyframes, checked against
/// centroids computed here from the raw instance ids and the annotations' ego poses.
#[test]
fn general_objects_are_tracked_across_the_keyframes_of_a_scene() {
    use occ3d_core::inspect::tracks::{MATCH_DISTANCE_M, SceneObjects};
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("sample-scenes/synth-0001-occ3d");
    let source = occ3d_core::inspect::Source::open(&root).unwrap();
    let scene = source.scenes()[0].clone();
    let objects = SceneObjects::of_scene(&source, &scene).unwrap().unwrap();
    assert_eq!(objects.frames.len(), 4);
    assert_eq!(
        SceneObjects::of_scene(&source, &scene).unwrap().unwrap(),
        objects
    );
    let annotations = source.annotations.as_ref().unwrap();
    let mut instances = 0;
    for &f in &objects.frames {
        let frame = &source.frames[f];
        let label = occ3d_core::io::load_label(&frame.label).unwrap();
        let ids = label.go_instances.as_ref().unwrap().as_slice();
        let pose = annotations.scene_infos[&scene][&frame.token]
            .ego_pose
            .pose();
        let mut sums: std::collections::BTreeMap<u16, (glam::DVec3, f64)> = Default::default();
        for (flat, &id) in ids.iter().enumerate().filter(|(_, id)| **id != 0) {
            let centre = label.grid.voxel_center(label.grid.unflat(flat));
            let e = sums.entry(id).or_default();
            *e = (e.0 + centre, e.1 + 1.0);
        }
        for (id, (sum, n)) in sums {
            instances += 1;
            let track = objects
                .track_of(f, id)
                .expect("every instance is in a track");
            assert!(
                track
                    .members
                    .contains(&(objects.frames.iter().position(|&g| g == f).unwrap(), id))
            );
            let global = pose.transform_point(sum / n);
            assert!(
                global.distance(track.centroid) <= MATCH_DISTANCE_M,
                "frame {f} GO {id}: {global} is {:.2} m from its track's centroid",
                global.distance(track.centroid)
            );
        }
    }
    let members: usize = objects.tracks.tracks.iter().map(|t| t.members.len()).sum();
    assert_eq!(members, instances, "each instance in exactly one track");
    assert!(
        objects.tracks.tracks.iter().any(|t| t.members.len() > 1),
        "some static object is seen in more than one keyframe"
    );
    assert!(objects.tracks.tracks.len() < instances);
}

/// The prediction column: each keyframe's mIoU of a prediction folder's file against its label,
/// as a confusion over the camera mask computed here says; cached, and scored again when the
/// prediction file changes.
#[test]
fn the_prediction_column_is_each_keyframes_miou_and_follows_the_prediction_file() {
    use occ3d_core::io::{load_label, save_label};
    let dir = temp_dir("review-predictions");
    let root = root_copy(dir.path());
    let preds = dir.path().join("preds");
    std::fs::create_dir_all(&preds).unwrap();
    let tokens = tokens(&root);
    // Keyframe 0 predicted perfectly, keyframe 1 with its ground turned to vegetation, the
    // others not predicted.
    let label_of = |t: &str| root.join(format!("gts/synth-0001/{t}/labels.npz"));
    std::fs::copy(
        label_of(&tokens[0]),
        preds.join(format!("{}.npz", tokens[0])),
    )
    .unwrap();
    let truth = load_label(label_of(&tokens[1])).unwrap();
    let mut wrong = truth.clone();
    for s in wrong.semantics.as_mut_slice() {
        if *s == 11 {
            *s = 16;
        }
    }
    let wrong_path = preds.join(format!("{}.npz", tokens[1]));
    save_label(&wrong_path, &wrong).unwrap();
    // The mIoU over camera-observed voxels, by hand: per class intersection over union, the
    // classes with a union averaged, free left out.
    let miou = |gt: &occ3d_core::label::OccLabel, pred: &occ3d_core::label::OccLabel| {
        let (mut inter, mut union) = ([0u64; 18], [0u64; 18]);
        let cells = gt
            .semantics
            .as_slice()
            .iter()
            .zip(pred.semantics.as_slice());
        for ((&g, &p), &m) in cells.zip(gt.mask_camera.as_slice()) {
            if m == 0 {
                continue;
            }
            if g == p {
                inter[g as usize] += 1;
                union[g as usize] += 1;
            } else {
                union[g as usize] += 1;
                union[p as usize] += 1;
            }
        }
        let ious: Vec<f64> = (0..17)
            .filter(|&c| union[c] > 0)
            .map(|c| inter[c] as f64 / union[c] as f64)
            .collect();
        100.0 * ious.iter().sum::<f64>() / ious.len() as f64
    };
    let queue = |out: &str| -> serde_json::Value {
        let json = dir.path().join(out);
        let r = root.to_str().unwrap();
        let p = preds.to_str().unwrap();
        let args = ["review", r, "--predictions", p, "--sort", "prediction-miou"];
        studio_ok(&[&args[..], &["--json", json.to_str().unwrap()]].concat());
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap()
    };
    let rows = queue("first.json");
    let rows = rows["keyframes"].as_array().unwrap();
    let score = |t: &str| {
        let row = rows.iter().find(|k| k["token"] == t).unwrap();
        row["prediction_miou"].as_f64()
    };
    assert_eq!(score(&tokens[0]), Some(100.0));
    let want = miou(&truth, &wrong);
    assert!(want < 90.0, "{want}");
    assert!((score(&tokens[1]).unwrap() - want).abs() < 1e-9);
    assert!(score(&tokens[2]).is_none() && score(&tokens[3]).is_none());
    // Worst first: the wrong prediction, then the perfect one, then the unpredicted keyframes.
    assert_eq!(rows[0]["token"], tokens[1].as_str());
    assert_eq!(rows[1]["token"], tokens[0].as_str());
    // A changed prediction file is scored again; the label measures stay cached.
    std::fs::copy(label_of(&tokens[1]), &wrong_path).unwrap();
    let rows = queue("second.json");
    let row = rows["keyframes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|k| k["token"] == tokens[1].as_str())
        .unwrap()
        .clone();
    assert_eq!(row["prediction_miou"].as_f64(), Some(100.0));
    // Without the folder the column is empty, though the cache keeps the score.
    let csv = dir.path().join("queue.csv");
    studio_ok(&[
        "review",
        root.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines().map(|l| l.split(',').collect::<Vec<_>>());
    let header = lines.next().unwrap();
    let at = header.iter().position(|h| *h == "prediction_miou").unwrap();
    let rows: Vec<Vec<&str>> = lines.collect();
    assert_eq!(rows.len(), 4);
    assert!(rows.iter().all(|r| r[at].is_empty()), "{text}");
}
