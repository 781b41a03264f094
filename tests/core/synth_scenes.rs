//! Synthetic scenes: determinism, and our nuScenes reader reading back what the generator
//! reports.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use glam::Vec3;
use occ3d_core::datasets::nuscenes::{CAMERA_CHANNELS, NuScenes};
use occ3d_core::io::load_label;
use occ3d_synth::{SynthConfig, SynthReport, generate};

use crate::common::{files_under, temp_dir};

/// A small scene: 1 s at 10 Hz (3 keyframes, 11 sweeps), small images.
pub fn small_config(seed: u64) -> SynthConfig {
    SynthConfig {
        seed,
        seconds: 1.0,
        lidar_hz: 10,
        image_size: [160, 90],
        truth_window: 3,
        ..SynthConfig::default()
    }
}

#[test]
fn same_seed_same_bytes_other_seed_other_street() {
    let a = temp_dir("synth-a");
    let b = temp_dir("synth-b");
    let c = temp_dir("synth-c");
    generate(&small_config(3), a.path()).unwrap();
    generate(&small_config(3), b.path()).unwrap();
    generate(&small_config(4), c.path()).unwrap();
    let (fa, fb, fc) = (
        files_under(a.path()),
        files_under(b.path()),
        files_under(c.path()),
    );
    assert_eq!(fa.keys().collect::<Vec<_>>(), fb.keys().collect::<Vec<_>>());
    for (k, v) in &fa {
        assert!(v == &fb[k], "{} differs between two runs", k.display());
    }
    let scene = |f: &BTreeMap<PathBuf, Vec<u8>>| f[Path::new("v1.0-mini/scene.json")].clone();
    assert_ne!(scene(&fa), scene(&fc), "another seed gives another street");
}

#[test]
fn reader_reads_back_what_the_generator_wrote() {
    let dir = temp_dir("synth-read");
    let report: SynthReport = generate(&small_config(5), dir.path()).unwrap();
    let ds = NuScenes::open(dir.path(), None).unwrap();
    assert_eq!(ds.scene_names(), vec![report.scene.as_str()]);
    let seq = ds.sequence(&report.scene).unwrap();
    assert_eq!(seq.sweeps.len(), report.sweeps);
    assert_eq!(seq.keyframes.len(), report.keyframes.len());
    for w in seq.sweeps.windows(2) {
        assert!(w[0].timestamp < w[1].timestamp, "sweeps in time order");
    }
    for (kf, rep) in seq.keyframes.iter().zip(&report.keyframes) {
        assert_eq!(kf.token, rep.token);
        let sweep = &seq.sweeps[kf.lidar];
        assert!(sweep.is_key_frame);
        assert_eq!(sweep.token, rep.lidar_token);
        let points = sweep.load_points().unwrap();
        assert_eq!(points.len(), rep.lidar_points);
        let labels = sweep
            .load_lidarseg(points.len())
            .unwrap()
            .expect("keyframes have lidarseg");
        assert!(labels.iter().all(|&l| l < 32));
        assert_eq!(kf.boxes.len(), rep.boxes);
        let names: Vec<&str> = kf.cameras.iter().map(|c| c.camera.name.as_str()).collect();
        assert_eq!(names, CAMERA_CHANNELS.to_vec());
        let tokens: Vec<&String> = kf.cameras.iter().map(|c| &c.token).collect();
        assert_eq!(tokens, rep.camera_tokens.iter().collect::<Vec<_>>());
        for cam in &kf.cameras {
            assert!(
                cam.image_path.is_file() && cam.semantic_path.as_ref().is_some_and(|p| p.is_file())
            );
            assert_eq!((cam.camera.width, cam.camera.height), (160, 90));
        }
        let truth = load_label(
            dir.path()
                .join(format!("truth/{}/{}/labels.npz", report.scene, kf.token)),
        )
        .unwrap();
        let occupied = truth
            .semantics
            .as_slice()
            .iter()
            .filter(|&&s| s != 17)
            .count();
        assert_eq!(Some(occupied), rep.truth_occupied);
        // Road points of the keyframe sweep lie at the ground: the poses place them right.
        let pose = sweep.sensor_to_global();
        let ego = sweep.ego_to_global.inverse();
        let road: Vec<f64> = points
            .iter()
            .zip(&labels)
            .filter(|(_, l)| **l == 24)
            .map(|(p, _)| {
                ego.transform_point(pose.transform_point(Vec3::from(p.xyz).as_dvec3()))
                    .z
            })
            .collect();
        assert!(road.len() > 1000, "many road returns");
        let mean = road.iter().sum::<f64>() / road.len() as f64;
        assert!(
            mean.abs() < 0.05,
            "road at z = 0 in the ego frame, got {mean}"
        );
    }
}

#[test]
fn reader_rejects_broken_datasets() {
    let dir = temp_dir("synth-broken");
    let report = generate(&small_config(6), dir.path()).unwrap();
    // A point file whose size is not a whole number of points.
    let ds = NuScenes::open(dir.path(), None).unwrap();
    let seq = ds.sequence(&report.scene).unwrap();
    let sweep = &seq.sweeps[1];
    let mut bytes = std::fs::read(&sweep.points_path).unwrap();
    bytes.truncate(bytes.len() - 7);
    std::fs::write(&sweep.points_path, &bytes).unwrap();
    let e = sweep.load_points().unwrap_err().to_string();
    assert!(
        e.contains("20-byte") && e.contains(&sweep.points_path.display().to_string()),
        "{e}"
    );
    // A lidarseg file of the wrong length.
    let kf = &seq.sweeps[seq.keyframes[0].lidar];
    let n = kf.load_points().unwrap().len();
    let e = kf.load_lidarseg(n + 1).unwrap_err().to_string();
    assert!(e.contains("labels for a cloud of"), "{e}");
    // A dangling token.
    let sd = dir.path().join("v1.0-mini/sample_data.json");
    let text = std::fs::read_to_string(&sd).unwrap();
    let calib = &text[text.find("\"calibrated_sensor_token\": \"").unwrap() + 28..][..32];
    std::fs::write(&sd, text.replace(calib, "ffffffffffffffffffffffffffffffff")).unwrap();
    let e = NuScenes::open(dir.path(), None)
        .unwrap()
        .sequence(&report.scene)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("missing calibrated_sensor") && e.contains("sample_data.json"),
        "{e}"
    );
    // A missing table.
    std::fs::remove_file(dir.path().join("v1.0-mini/ego_pose.json")).unwrap();
    let e = NuScenes::open(dir.path(), None).err().unwrap().to_string();
    assert!(e.contains("ego_pose.json"), "{e}");
}

#[test]
fn the_official_devkit_reads_a_generated_scene() {
    let dir = temp_dir("synth-devkit");
    generate(&small_config(7), dir.path()).unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/devkit_check.py");
    let text = crate::common::run_python([script.as_os_str(), dir.path().as_os_str()]);
    assert_eq!(text.lines().count(), 3, "one line per keyframe:\n{text}");
}

#[test]
fn every_object_kind_of_the_street_is_there() {
    let dir = temp_dir("synth-kinds");
    let report = generate(&small_config(8), dir.path()).unwrap();
    let read = |t: &str| -> Vec<serde_json::Value> {
        serde_json::from_str(
            &std::fs::read_to_string(dir.path().join(format!("v1.0-mini/{t}.json"))).unwrap(),
        )
        .unwrap()
    };
    let names: BTreeMap<String, String> = read("category")
        .iter()
        .map(|c| {
            (
                c["token"].as_str().unwrap().to_string(),
                c["name"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    let kinds: std::collections::BTreeSet<String> = read("instance")
        .iter()
        .map(|i| names[i["category_token"].as_str().unwrap()].clone())
        .collect();
    for k in [
        "vehicle.car",
        "vehicle.truck",
        "vehicle.bus.rigid",
        "vehicle.trailer",
        "vehicle.construction",
        "vehicle.motorcycle",
        "vehicle.bicycle",
        "human.pedestrian.adult",
        "movable_object.barrier",
        "movable_object.trafficcone",
    ] {
        assert!(kinds.contains(k), "no {k} annotated: {kinds:?}");
    }
    // Stuff and general objects (others) are in the truth.
    let kf = &report.keyframes[1];
    let truth = load_label(
        dir.path()
            .join(format!("truth/{}/{}/labels.npz", report.scene, kf.token)),
    )
    .unwrap();
    let hist = truth.class_histogram();
    for (id, name) in [
        (0, "others"),
        (11, "driveable_surface"),
        (12, "other_flat"),
        (13, "sidewalk"),
        (14, "terrain"),
        (15, "manmade"),
        (16, "vegetation"),
    ] {
        assert!(hist[id] > 0, "no {name} voxels in the truth");
    }
}

/// The options of the bundled scene; `sample-scenes/README.md` gives the same as a command.
fn bundled_config() -> SynthConfig {
    SynthConfig {
        seed: 1,
        seconds: 1.5,
        lidar_hz: 10,
        ..SynthConfig::default()
    }
}

#[test]
fn bundled_sample_scene_regenerates_byte_identically() {
    let bundled = Path::new(env!("CARGO_MANIFEST_DIR")).join("sample-scenes/synth-0001");
    let dir = temp_dir("synth-bundled");
    generate(&bundled_config(), dir.path()).unwrap();
    let (want, got) = (files_under(&bundled), files_under(dir.path()));
    let generated: Vec<&PathBuf> = got.keys().collect();
    assert_eq!(
        want.keys().filter(|k| got.contains_key(*k)).count(),
        generated.len(),
        "every generated file is bundled"
    );
    for (k, v) in &got {
        assert!(
            want[k] == *v,
            "{} differs from the bundled scene: regenerate it (sample-scenes/README.md)",
            k.display()
        );
    }
}

#[test]
fn a_lagging_camera_changes_the_images_and_nothing_else() {
    let (base, lagged) = (temp_dir("synth-base"), temp_dir("synth-lag"));
    generate(&small_config(3), base.path()).unwrap();
    let mut config = small_config(3);
    config.realism.camera_lag_ms = 200.0;
    generate(&config, lagged.path()).unwrap();
    let (a, b) = (files_under(base.path()), files_under(lagged.path()));
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    let is_camera = |k: &Path| k.to_string_lossy().contains("CAM_");
    let (mut images, mut changed) = (0, 0);
    for (k, v) in &a {
        if is_camera(k) {
            images += 1;
            changed += usize::from(v != &b[k]);
        } else if k != Path::new("synth-report.json") {
            assert!(v == &b[k], "{} changed with the camera lag", k.display());
        }
    }
    assert!(
        changed * 10 >= images * 9,
        "{changed} of {images} images changed"
    );
}

#[test]
fn a_scene_without_truth_is_the_same_scene_with_no_truth_folder() {
    let (with, without) = (temp_dir("synth-truth"), temp_dir("synth-no-truth"));
    generate(&small_config(4), with.path()).unwrap();
    let config = SynthConfig {
        truth: false,
        ..small_config(4)
    };
    let report = generate(&config, without.path()).unwrap();
    assert!(report.keyframes.iter().all(|k| k.truth_occupied.is_none()));
    let (a, b) = (files_under(with.path()), files_under(without.path()));
    let in_truth = |k: &Path| k.starts_with("truth");
    assert!(a.keys().any(|k| in_truth(k)) && !b.keys().any(|k| in_truth(k)));
    let rest = |files: &std::collections::BTreeMap<std::path::PathBuf, Vec<u8>>| {
        files
            .iter()
            .filter(|(k, _)| !in_truth(k) && *k != Path::new("synth-report.json"))
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect::<Vec<_>>()
    };
    assert!(rest(&a) == rest(&b), "more than the truth differs");
    let report: serde_json::Value =
        serde_json::from_slice(&b[Path::new("synth-report.json")]).unwrap();
    assert_eq!(report["config"]["truth"], false, "{report}");
}
