//! RayIoU against a numpy port of SparseOcc's own code (`tests/python/sparseocc_rayiou.py`):
//! the counts of every class and threshold and the origins of every frame, on frames derived
//! from the real sample with one origin and on a nine-keyframe root with eight origins a frame;
//! and the case of a prediction occupying the LiDAR origin's voxel.

use std::path::Path;

use occ3d_core::io::npy::{DType, NpyArray};
use occ3d_core::io::npz::write_npz;
use occ3d_core::io::{load_label, save_label};
use occ3d_core::rng::Rng;
use occ3d_core::{Dense3, GridSpec, OccLabel};
use serde_json::{Value, json};

use crate::common::{perturbed, real_sample, run_python, studio_ok, temp_dir};

/// The voxel holding the nuScenes LIDAR_TOP origin (0.986, 0, 1.840) m: y = 0 is its face.
const ORIGIN_VOXEL: [usize; 3] = [102, 100, 7];
const CAR: u8 = 4;

fn write_pred(dir: &Path, token: &str, semantics: &Dense3<u8>) {
    std::fs::create_dir_all(dir).unwrap();
    let a = NpyArray::new(DType::U8, vec![200, 200, 16], semantics.as_slice().to_vec()).unwrap();
    write_npz(dir.join(format!("{token}.npz")), &[("pred", &a)]).unwrap();
}

fn write_gt(root: &Path, scene: &str, token: &str, label: &OccLabel) {
    let dir = root.join(format!("gts/{scene}/{token}"));
    std::fs::create_dir_all(&dir).unwrap();
    save_label(dir.join("labels.npz"), label).unwrap();
}

/// The real sample with the origin's voxel free, as the case takes it.
fn real_gt() -> OccLabel {
    let mut gt = load_label(real_sample()).unwrap();
    let flat = gt.grid.flat(ORIGIN_VOXEL);
    gt.semantics.as_mut_slice()[flat] = 17;
    gt
}

/// `semantics` moved by `shift` voxels along x (free fills the gap).
fn shifted(semantics: &Dense3<u8>, shift: isize) -> Dense3<u8> {
    let g = GridSpec::OCC3D_NUSCENES;
    let mut out = semantics.map(|_| 17);
    for i in 0..200isize {
        let from = i - shift;
        if !(0..200).contains(&from) {
            continue;
        }
        for j in 0..200 {
            for k in 0..16 {
                out.as_mut_slice()[g.flat([i as usize, j, k])] =
                    semantics.as_slice()[g.flat([from as usize, j, k])];
            }
        }
    }
    out
}

fn with_origin_car(semantics: &Dense3<u8>) -> Dense3<u8> {
    let mut out = semantics.clone();
    out.as_mut_slice()[GridSpec::OCC3D_NUSCENES.flat(ORIGIN_VOXEL)] = CAR;
    out
}

/// Runs `eval --rayiou` and the numpy port on `root` and `pred`; returns both JSON reports.
fn both(root: &Path, pred: &Path, extra: &[&str]) -> (Value, Value) {
    let report = root.join("report.json");
    let mut args = vec![
        "eval",
        "--gt",
        root.to_str().unwrap(),
        "--pred",
        pred.to_str().unwrap(),
        "--mask",
        "none",
        "--json",
        report.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    studio_ok(&args);
    let ours: Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/sparseocc_rayiou.py");
    let reference: Value = serde_json::from_str(&run_python([
        script.as_os_str(),
        root.as_os_str(),
        pred.as_os_str(),
    ]))
    .unwrap();
    (ours["rayiou"].clone(), reference)
}

/// Every count and every frame's origins agree.
fn assert_same(ours: &Value, reference: &Value) {
    for key in ["tp", "gt", "pred"] {
        assert_eq!(ours["counts"][key], reference[key], "{key} counts");
    }
    let frames = ours["frames"].as_array().unwrap();
    let ref_frames = reference["frames"].as_array().unwrap();
    assert_eq!(frames.len(), ref_frames.len());
    for (f, r) in frames.iter().zip(ref_frames) {
        assert_eq!(f["token"], r["token"]);
        let origins = f["origins"].as_array().unwrap();
        let ref_origins = r["origins"].as_array().unwrap();
        assert_eq!(
            origins.len(),
            ref_origins.len(),
            "origins of {}",
            f["token"]
        );
        for ((o, ro), rk) in origins
            .iter()
            .zip(ref_origins)
            .zip(r["keyframes"].as_array().unwrap())
        {
            for k in 0..3 {
                let (a, b) = (o["position"][k].as_f64().unwrap(), ro[k].as_f64().unwrap());
                assert!((a - b).abs() < 1e-9, "origin {o} against {ro}");
            }
            let keyframe = o["keyframe"].as_str().unwrap_or("");
            assert_eq!(keyframe, rk.as_str().unwrap());
        }
        let kept: u64 = f["rays_kept"].as_u64().unwrap();
        assert!(kept > 0, "{f}");
    }
}

#[test]
fn frames_from_the_real_sample_match_sparseoccs_code_count_for_count() {
    let dir = temp_dir("rayiou-real");
    let root = dir.path().join("root");
    let pred = dir.path().join("pred");
    let gt = real_gt();
    let preds = [
        with_origin_car(&gt.semantics),
        perturbed(&gt.semantics, 0.2, 1),
        shifted(&gt.semantics, 1),
        shifted(&gt.semantics, -2),
        with_origin_car(&perturbed(&gt.semantics, 0.05, 2)),
        gt.semantics.clone(),
    ];
    for (i, p) in preds.iter().enumerate() {
        let token = format!("real{i}");
        let mut label = gt.clone();
        // The ground truths differ too: every other one moved along x.
        if i % 2 == 1 {
            label.semantics = shifted(&gt.semantics, i as isize);
        }
        write_gt(&root, "scene-real", &token, &label);
        write_pred(&pred, &token, p);
    }
    let (ours, reference) = both(&root, &pred, &["--rayiou"]);
    assert_eq!(ours["convention"], "sparseocc");
    assert_same(&ours, &reference);
}

/// nuScenes' LIDAR_TOP calibration of one log: a quarter turn about z, slightly tilted.
const LIDAR_ROTATION: [f64; 4] = [
    0.7077955119163518,
    -0.006492242056004365,
    0.010646214713995808,
    -0.7063073142877817,
];

#[test]
fn a_nine_keyframe_root_matches_sparseoccs_origins_and_counts() {
    let dir = temp_dir("rayiou-multi");
    let root = dir.path().join("root");
    let pred = dir.path().join("pred");
    let base = real_gt();
    let mut rng = Rng::new(9);
    let mut infos = serde_json::Map::new();
    for i in 0..9 {
        let token = format!("kf{i}");
        let mut label = base.clone();
        label.semantics = shifted(&base.semantics, i as isize - 4);
        // A ray that never enters the grid reports voxel (0, 0, 0): make it a class.
        label.semantics.as_mut_slice()[0] = 11;
        write_gt(&root, "scene-multi", &token, &label);
        let p = perturbed(&label.semantics, 0.1, 100 + i as u64);
        write_pred(
            &pred,
            &token,
            &if i % 3 == 0 { with_origin_car(&p) } else { p },
        );
        // The ego drives 3.4 m a keyframe along a curve and climbs 0.7 m, so that the last
        // keyframes' origins lie above the grid of the first ones.
        let yaw: f64 = 0.04 * i as f64;
        let (s, c) = (yaw / 2.0).sin_cos();
        let mut record = json!({
            "timestamp": 1_000_000 + 500_000 * i,
            "ego_pose": {
                "translation": [600.0 + 3.4 * i as f64 + rng.f64() * 0.1, 1200.0 + 0.3 * (i * i) as f64, 0.7 * i as f64],
                "rotation": [c, 0.0, 0.0, s],
            },
            "gt_path": format!("gts/scene-multi/{token}/labels.npz"),
        });
        // One keyframe records no LiDAR calibration: both sides take the default one.
        if i != 5 {
            record["lidar_extrinsic"] = json!({
                "translation": [0.985793 + 0.001 * i as f64, 0.0, 1.84019],
                "rotation": LIDAR_ROTATION,
            });
        }
        infos.insert(token, record);
    }
    let annotations = json!({"scene_infos": {"scene-multi": infos}});
    std::fs::write(root.join("annotations.json"), annotations.to_string()).unwrap();
    let (ours, reference) = both(&root, &pred, &["--rayiou"]);
    assert_same(&ours, &reference);
    let frames = ours["frames"].as_array().unwrap();
    assert!(
        frames
            .iter()
            .all(|f| f["origins"].as_array().unwrap().len() == 8),
        "9 keyframes within 39 m: 8 picked"
    );
}

#[test]
fn a_prediction_holding_the_origin_voxel_scores_zero_as_in_sparseoccs_code() {
    let dir = temp_dir("rayiou-origin");
    let root = dir.path().join("root");
    let pred = dir.path().join("pred");
    let gt = real_gt();
    write_gt(&root, "scene-real", "tok", &gt);
    write_pred(&pred, "tok", &with_origin_car(&gt.semantics));
    let score = |flag: &str| {
        let out = studio_ok(&[
            "eval",
            "--gt",
            root.to_str().unwrap(),
            "--pred",
            pred.to_str().unwrap(),
            flag,
        ]);
        let line = out
            .lines()
            .find(|l| l.starts_with("===> RayIoU = "))
            .unwrap()
            .to_string();
        line.trim_start_matches("===> RayIoU = ")
            .parse::<f64>()
            .unwrap()
    };
    // Every ray starts in the car's voxel, so every predicted ray is a car at depth 0.
    let reference = score("--rayiou");
    assert!(reference < 1.0, "{reference}");
    // Cast exactly, the rays towards -y start in voxel 99 and miss it.
    let exact = score("--rayiou-exact");
    assert!(exact > 40.0, "{exact}");
}
