//! The label generation pipeline end to end on the bundled synthetic scene: determinism across
//! thread counts, the bundled labels, quality against the exact truth, the quality checks and
//! failure handling.

use std::path::{Path, PathBuf};

use occ3d_core::datasets::nuscenes::NuScenes;
use occ3d_core::io::{load_label, save_label};
use occ3d_core::pipeline::{PipelineConfig, Timings, generate_keyframe, prepare};
use occ3d_core::quality::truth::TruthQuality;
use occ3d_core::visibility::CpuCameraCaster;

use crate::common::{copy_dir, run_python, studio, studio_ok, temp_dir};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("sample-scenes")
}

fn label_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let gts = dir.join("gts/synth-0001");
    for token in std::fs::read_dir(&gts).unwrap() {
        out.push(token.unwrap().path().join("labels.npz"));
    }
    out.sort();
    out
}

#[test]
fn generation_is_bit_identical_for_1_and_3_threads_and_matches_the_bundled_labels() {
    let dir = temp_dir("generate-threads");
    let scene = root().join("synth-0001");
    for threads in ["1", "3"] {
        let out = dir.path().join(threads);
        let run = studio(&[
            "generate",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--threads",
            threads,
        ]);
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
    }
    let bundled = label_files(&root().join("synth-0001-occ3d"));
    assert_eq!(bundled.len(), 4, "the bundled scene has 4 keyframes");
    for path in &bundled {
        let rel = path.strip_prefix(root().join("synth-0001-occ3d")).unwrap();
        let want = std::fs::read(path).unwrap();
        for threads in ["1", "3"] {
            let got = std::fs::read(dir.path().join(threads).join(rel)).unwrap();
            assert!(
                got == want,
                "{} with {threads} threads differs from the bundled labels: regenerate them (sample-scenes/README.md)",
                rel.display()
            );
        }
    }
    let ann: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("1/annotations.json")).unwrap())
            .unwrap();
    let frames = ann["scene_infos"]["synth-0001"].as_object().unwrap();
    assert_eq!(frames.len(), 4);
    let first = frames.values().find(|f| f["prev"] == "").unwrap();
    assert_eq!(first["camera_sensor"].as_object().unwrap().len(), 6);
    let img = first["camera_sensor"]
        .as_object()
        .unwrap()
        .values()
        .next()
        .unwrap()["img_path"]
        .as_str()
        .unwrap()
        .to_string();
    assert!(
        dir.path().join("1").join(&img).is_file(),
        "image path {img} resolves from the root"
    );
}

#[test]
fn numpy_reads_the_general_object_instances() {
    let files: Vec<String> = label_files(&root().join("synth-0001-occ3d"))
        .iter()
        .map(|p| p.display().to_string())
        .collect();
    let script = r#"
import sys, numpy as np
total = 0
for f in sys.argv[1:]:
    d = np.load(f)
    g, s = d['go_instances'], d['semantics']
    assert g.dtype == np.uint16 and g.shape == (200, 200, 16), (g.dtype, g.shape)
    assert ((g > 0) == (s == 0)).all(), 'instances cover exactly the others voxels'
    ids = np.unique(g[g > 0])
    assert (ids == np.arange(1, len(ids) + 1)).all(), 'ids are 1..n'
    total += len(ids)
print(total)
"#;
    let mut args = vec!["-c".to_string(), script.to_string()];
    args.extend(files);
    let total: usize = run_python(args).trim().parse().unwrap();
    assert!(
        total >= 4,
        "every keyframe sees general objects, got {total}"
    );
}

#[test]
fn generated_labels_are_close_to_the_truth() {
    // The bundled labels (default configuration, refinement on).
    let mut bundled = TruthQuality::new(18);
    for path in label_files(&root().join("synth-0001-occ3d")) {
        let token = path
            .parent()
            .unwrap()
            .file_name()
            .unwrap()
            .to_str()
            .unwrap();
        let truth = root()
            .join("synth-0001/truth/synth-0001")
            .join(token)
            .join("labels.npz");
        bundled
            .add(&load_label(&path).unwrap(), &load_label(&truth).unwrap())
            .unwrap();
    }
    let miou = bundled.in_camera_mask.miou().unwrap();
    let (_, geo) = bundled.geometric_iou();
    assert!(
        miou > 45.0,
        "truth mIoU in the camera mask {miou:.2} (measured 49)"
    );
    assert!(geo.unwrap() > 0.68, "geometric IoU {geo:?} (measured 0.73)");
    // Without refinement, one keyframe through the library.
    let ds = NuScenes::open(root().join("synth-0001"), None).unwrap();
    let seq = ds.sequence("synth-0001").unwrap();
    // The mesh is off by default; switched on here so that the stage keeps running end to end.
    let mut config = PipelineConfig::default();
    config.refine.enabled = false;
    config.mesh.enabled = true;
    let timings = Timings::default();
    let prep = prepare(&seq, &config, &timings).unwrap();
    let result = generate_keyframe(&prep, 2, &config, &timings, &CpuCameraCaster).unwrap();
    let truth = load_label(
        root()
            .join("synth-0001/truth/synth-0001")
            .join(&seq.keyframes[2].token)
            .join("labels.npz"),
    )
    .unwrap();
    let mut q = TruthQuality::new(18);
    q.add(&result.label, &truth).unwrap();
    let miou = q.in_camera_mask.miou().unwrap();
    assert!(
        miou > 58.0,
        "without refinement {miou:.2} (measured 66 over the scene)"
    );
    assert!(result.stats.mesh_samples > 0 && result.stats.ground_samples > 0);
    let stages: Vec<String> = timings.entries().into_iter().map(|e| e.0).collect();
    assert!(stages.iter().any(|s| s == "4 mesh"), "{stages:?}");
}

#[test]
fn check_reports_consistency_per_camera_and_truth_quality() {
    let dir = temp_dir("check");
    let json = dir.path().join("check.json");
    let text = studio_ok(&[
        "check",
        root().join("synth-0001-occ3d").to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(
        text.contains("3D-2D consistency over 4 keyframes"),
        "{text}"
    );
    assert!(
        text.contains("CAM_BACK_LEFT") && text.contains("against truth"),
        "{text}"
    );
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    assert_eq!(v["rows"].as_array().unwrap().len(), 4);
    // The default 20-sweep window spans the whole 1.5 s scene: no sweep lies beyond it to cast
    // (held_out_returns_in_free_voxels_tell_eroded_labels_from_whole_ones holds the keyframe
    // sweep out instead).
    let rays: Vec<u64> = v["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["label_free"]["held_out"]["rays"].as_u64().unwrap())
        .collect();
    assert_eq!(rays, [0; 4]);
    assert_eq!(v["rank_correlation"].as_array().unwrap().len(), 6);
    assert_eq!(v["per_camera"].as_array().unwrap().len(), 6);
    // Three consecutive pairs; the static world of a clean scene agrees from frame to frame.
    let pairs = v["temporal"].as_array().unwrap();
    assert_eq!(pairs.len(), 3);
    for p in pairs {
        let a = &p["agreement"];
        let (both, either) = (
            a["static_in_both"].as_u64().unwrap(),
            a["static_in_either"].as_u64().unwrap(),
        );
        assert!(both <= either && both as f64 > 0.85 * either as f64, "{p}");
    }
    assert!(
        text.contains("temporal consistency of the static world"),
        "{text}"
    );
}

#[test]
fn held_out_returns_in_free_voxels_tell_eroded_labels_from_whole_ones() {
    let dir = temp_dir("check-held-out");
    let scene = root().join("synth-0001");
    let config = dir.path().join("hold-out.toml");
    std::fs::write(&config, "[aggregation]\nhold_out_keyframe = true\n").unwrap();
    let (whole, eroded) = (dir.path().join("whole"), dir.path().join("eroded"));
    let arg = |p: &Path| p.to_str().unwrap().to_string();
    studio_ok(&[
        "generate",
        &arg(&scene),
        "--out",
        &arg(&whole),
        "--config",
        &arg(&config),
    ]);
    copy_dir(&whole, &eroded);
    // Free every other occupied voxel.
    for path in label_files(&eroded) {
        let mut label = load_label(&path).unwrap();
        let free = label.taxonomy().free_id();
        let occupied = label
            .semantics
            .as_mut_slice()
            .iter_mut()
            .filter(|s| **s != free);
        for s in occupied.step_by(2) {
            *s = free;
        }
        save_label(&path, &label).unwrap();
    }
    let json = dir.path().join("check.json");
    let text = studio_ok(&[
        "check",
        &arg(&whole),
        &arg(&eroded),
        "--scene-root",
        &arg(&scene),
        "--json",
        &arg(&json),
    ]);
    assert!(text.contains("picks the better label"), "{text}");
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 8);
    let free_rate = |r: &serde_json::Value| {
        let h = &r["label_free"]["held_out"];
        assert!(r["label_free"]["held_out_sweeps"].as_u64().unwrap() >= 1);
        h["returns_in_free"].as_f64().unwrap() / h["rays"].as_f64().unwrap()
    };
    for (a, b) in rows[..4].iter().zip(&rows[4..]) {
        assert_eq!(a["keyframe"], b["keyframe"]);
        // Held out, the keyframe's own returns still land in occupied voxels of the whole
        // labels; erosion frees about half of them.
        assert!(free_rate(a) < 0.1, "{a}");
        assert!(free_rate(b) > free_rate(a) + 0.2, "{a} {b}");
    }
    let choice = v["paired_choice"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["measure"] == "held-out returns not in free voxels")
        .unwrap();
    assert_eq!(
        (&choice["pairs"], &choice["picks_better"]),
        (&4.into(), &4.into())
    );
}

#[test]
fn a_broken_sweep_fails_only_the_keyframes_that_need_it() {
    let dir = temp_dir("generate-broken");
    let scene = dir.path().join("scene");
    copy_dir(&root().join("synth-0001"), &scene);
    let ds = NuScenes::open(&scene, None).unwrap();
    let seq = ds.sequence("synth-0001").unwrap();
    let broken = &seq.sweeps[seq.keyframes[0].lidar].points_path;
    std::fs::write(broken, b"1234567").unwrap();
    let config = dir.path().join("narrow.toml");
    std::fs::write(&config, "[aggregation]\nstatic_window_sweeps = 1\n").unwrap();
    let out_dir = dir.path().join("out");
    let generate_with = |config: &Path| {
        studio(&[
            "generate",
            scene.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
            "--config",
            config.to_str().unwrap(),
        ])
    };
    let out = generate_with(&config);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    let first = &seq.keyframes[0].token;
    assert!(err.contains(&format!("keyframe {first}")), "{err}");
    assert!(
        err.contains("not a whole number of 20-byte points"),
        "{err}"
    );
    assert!(err.contains("1 of 4 keyframes failed"), "{err}");
    for kf in &seq.keyframes[1..] {
        let label = out_dir
            .join("gts/synth-0001")
            .join(&kf.token)
            .join("labels.npz");
        assert!(label.is_file(), "{} was not written", label.display());
    }
    // A configuration with an unknown key names the file and the key.
    std::fs::write(&config, "[knn]\nkay = 3\n").unwrap();
    let out = generate_with(&config);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("narrow.toml") && err.contains("kay"), "{err}");
}

#[test]
fn mirroring_symmetric_objects_fills_the_side_no_sensor_saw() {
    // The bundled scene's cones and barriers line the road edges and are seen from the road
    // only; their far halves enter voxels that no return reaches.
    let ds = NuScenes::open(root().join("synth-0001"), None).unwrap();
    let seq = ds.sequence("synth-0001").unwrap();
    let taxonomy = seq.flavour.taxonomy();
    let classes = [
        taxonomy.id_of("barrier").unwrap(),
        taxonomy.id_of("traffic_cone").unwrap(),
    ];
    let timings = Timings::default();
    let (mut hits, mut false_positives) = (Vec::new(), Vec::new());
    for mirror in [false, true] {
        let mut config = PipelineConfig::default();
        config.aggregation.mirror_symmetric = mirror;
        let prep = prepare(&seq, &config, &timings).unwrap();
        let (mut hit, mut false_positive) = (0, 0);
        for kf in 0..seq.keyframes.len() {
            let result = generate_keyframe(&prep, kf, &config, &timings, &CpuCameraCaster).unwrap();
            let truth = load_label(
                root()
                    .join("synth-0001/truth/synth-0001")
                    .join(&seq.keyframes[kf].token)
                    .join("labels.npz"),
            )
            .unwrap();
            let (t, g) = (
                truth.semantics.as_slice(),
                result.label.semantics.as_slice(),
            );
            let seen = truth.mask_camera.as_slice();
            for v in (0..t.len()).filter(|&v| seen[v] != 0) {
                let (truth_obj, ours) = (classes.contains(&t[v]), classes.contains(&g[v]));
                hit += (truth_obj && t[v] == g[v]) as usize;
                false_positive += (ours && t[v] != g[v]) as usize;
            }
        }
        hits.push(hit);
        false_positives.push(false_positive);
    }
    // Measured: 90 -> 114 right, 13 -> 19 wrong over the scene's keyframes.
    eprintln!("cone and barrier voxels right {hits:?}, wrong {false_positives:?} (off, on)");
    assert!(hits[1] > hits[0], "right {hits:?}");
    assert!(hits[1] - hits[0] > 2 * false_positives[1].saturating_sub(false_positives[0]));
}
