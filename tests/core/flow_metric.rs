//! The CVPR 2024 occupancy-and-flow metric on OpenOcc v2 files: `eval --rayiou` reports AVE,
//! mAVE and the Occ score as the challenge computes them (checked against a numpy port,
//! `tests/python/openocc_flow_metric.py`), and a known flow error gives a known mAVE.

use std::path::Path;

use serde_json::Value;

use crate::common::{real_sample, run_python, studio_ok, temp_dir};

/// Writes `gt/scene-0/tok/labels.npz` (OpenOcc v2 from the real Occ3D sample: int32 semantics,
/// flow on the vehicles and pedestrians, an `instances` array) and two predictions under
/// `pred-equal/` (the same semantics, flow off by (0.5, 0) m/s everywhere) and `pred-noisy/`
/// (cars shifted one voxel, flow with noise).
fn frame(dir: &Path) {
    let openocc = dir.join("converted.npz");
    studio_ok(&[
        "convert",
        real_sample().to_str().unwrap(),
        "--to",
        "openocc-v2",
        "--out",
        openocc.to_str().unwrap(),
    ]);
    let script = r#"
import os, sys, numpy as np
d = sys.argv[2]
sem = np.load(sys.argv[1])["semantics"].astype(np.int32)
rng = np.random.default_rng(11)
flow = np.zeros(sem.shape + (2,), dtype=np.float32)
moving = sem < 8
flow[moving] = rng.uniform(-1.3, 1.2, (moving.sum(), 2)).astype(np.float32)
def save(sub, **arrays):
    os.makedirs(os.path.join(d, sub, "scene-0", "tok"), exist_ok=True)
    np.savez_compressed(os.path.join(d, sub, "scene-0", "tok", "labels.npz"), **arrays)
save("gt", semantics=sem, flow=flow, instances=(sem % 5).astype(np.uint8))
save("pred-equal", semantics=sem.astype(np.uint8), flow=flow + np.float32([0.5, 0.0]))
noisy = sem.copy()
cars = np.argwhere(sem == 0)
noisy[cars[:, 0], cars[:, 1], cars[:, 2]] = 16
keep = cars[:, 0] + 1 < 200
noisy[cars[keep, 0] + 1, cars[keep, 1], cars[keep, 2]] = 0
save("pred-noisy", semantics=noisy, flow=flow + rng.normal(0, 0.3, flow.shape).astype(np.float32))
print(int(moving.sum()))
"#;
    let moving = run_python([
        "-c".as_ref(),
        script.as_ref(),
        openocc.as_os_str(),
        dir.as_os_str(),
    ]);
    assert!(moving.trim().parse::<u64>().unwrap() > 500, "{moving}");
}

/// `eval --rayiou --mask none` of `pred` against the frame's ground truth: stdout and JSON.
fn eval(dir: &Path, pred: &str) -> (String, Value) {
    let json = dir.join(format!("{pred}.json"));
    let out = studio_ok(&[
        "eval",
        "--gt",
        dir.join("gt").to_str().unwrap(),
        "--pred",
        dir.join(pred).to_str().unwrap(),
        "--rayiou",
        "--mask",
        "none",
        "--json",
        json.to_str().unwrap(),
    ]);
    (
        out,
        serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap(),
    )
}

#[test]
fn a_known_flow_error_everywhere_gives_that_mave_and_occ_score() {
    let dir = temp_dir("flow-known");
    frame(dir.path());
    let (out, report) = eval(dir.path(), "pred-equal");
    assert!(out.contains("===> RayIoU = 100.00"), "{out}");
    assert!(out.contains("===> mAVE = 0.5000 m/s"), "{out}");
    assert!(out.contains("===> Occ score = 0.9500"), "{out}");
    let flow = &report["flow"];
    assert!(
        (flow["mave"].as_f64().unwrap() - 0.5).abs() < 1e-6,
        "{flow}"
    );
    assert!(
        (flow["occ_score"].as_f64().unwrap() - 0.95).abs() < 1e-9,
        "{flow}"
    );
    assert_eq!(report["gt_format"], "openocc-v2");
}

#[test]
fn ave_mave_and_occ_score_match_the_numpy_port_of_the_challenge_metric() {
    let dir = temp_dir("flow-numpy");
    frame(dir.path());
    let (_, report) = eval(dir.path(), "pred-noisy");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/openocc_flow_metric.py");
    let labels = |sub: &str| dir.path().join(sub).join("scene-0/tok/labels.npz");
    let reference: Value = serde_json::from_str(&run_python([
        script.as_os_str(),
        labels("gt").as_os_str(),
        labels("pred-noisy").as_os_str(),
    ]))
    .unwrap();
    let counts = &report["rayiou"]["counts"];
    for key in ["tp", "gt", "pred"] {
        assert_eq!(counts[key], reference[key], "{key}");
    }
    let close = |a: &Value, b: &Value| match (a.as_f64(), b.as_f64()) {
        (Some(a), Some(b)) => (a - b).abs() <= 1e-6 * b.abs().max(1.0),
        _ => a.is_null() && b.is_null(),
    };
    let (ours, theirs) = (
        report["flow"]["ave"].as_array().unwrap(),
        reference["ave"].as_array().unwrap(),
    );
    assert_eq!(ours.len(), 17);
    for (c, (a, b)) in ours.iter().zip(theirs).enumerate() {
        assert!(close(a, b), "AVE of class {c}: {a} against {b}");
    }
    assert!(
        ours.iter().filter(|v| v.is_number()).count() >= 2,
        "{ours:?}"
    );
    for key in ["mave", "occ_score"] {
        assert!(
            close(&report["flow"][key], &reference[key]),
            "{key}: {report} against {reference}"
        );
    }
    let rayiou = report["rayiou"]["ray_iou"].as_f64().unwrap() / 100.0;
    assert!((rayiou - reference["rayiou"].as_f64().unwrap()).abs() < 1e-9);
    assert!(rayiou < 0.99, "the shifted cars cost RayIoU: {rayiou}");
}
