//! `eval --fscore`: the CVPR 2023 challenge's F-score, against a port of its `Metric_FScore`
//! on scikit-learn's k-d tree (`tests/python/fscore_reference.py`), on the real frame and
//! predictions moved off it, with and without the camera mask.

use std::path::Path;

use serde_json::Value;

use crate::common::{real_sample, run_python, studio_ok, temp_dir};

#[test]
fn fscore_matches_the_challenge_definition_on_the_real_frame() {
    let dir = temp_dir("fscore");
    let sample = real_sample();
    // Predictions: a twentieth of the occupied voxels moved one voxel along x or y, some
    // classes changed, scattered false voxels; and an empty prediction.
    let script = r#"
import sys, numpy as np
d = np.load(sys.argv[1])
sem = d["semantics"].copy()
rng = np.random.default_rng(3)
occ = np.argwhere(sem != 17)
moved = occ[rng.random(len(occ)) < 0.05]
sem[moved[:, 0], moved[:, 1], moved[:, 2]] = 17
axis = rng.integers(0, 2, len(moved))
shifted = moved.copy()
shifted[np.arange(len(moved)), axis] = np.clip(shifted[np.arange(len(moved)), axis] + 1, 0, 199)
sem[shifted[:, 0], shifted[:, 1], shifted[:, 2]] = 4
noise = rng.random(sem.shape) < 0.002
sem[noise] = 15
np.savez_compressed(sys.argv[2], semantics=sem)
np.savez_compressed(sys.argv[3], semantics=np.full_like(sem, 17))
"#;
    let (moved, empty) = (dir.path().join("moved.npz"), dir.path().join("empty.npz"));
    run_python([
        "-c".as_ref(),
        script.as_ref(),
        sample.as_os_str(),
        moved.as_os_str(),
        empty.as_os_str(),
    ]);
    let reference_script =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/fscore_reference.py");
    for (pred, mask) in [(&moved, "camera"), (&moved, "none"), (&empty, "camera")] {
        let json = dir.path().join("report.json");
        let args = [
            "eval",
            "--gt",
            sample.to_str().unwrap(),
            "--pred",
            pred.to_str().unwrap(),
            "--mask",
            mask,
            "--fscore",
            "--json",
            json.to_str().unwrap(),
        ];
        let out = studio_ok(&args);
        assert!(out.contains("===> F-score = "), "{out}");
        let ours: Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
        let reference: Value = serde_json::from_str(&run_python([
            reference_script.as_os_str(),
            mask.as_ref(),
            sample.as_os_str(),
            pred.as_os_str(),
        ]))
        .unwrap();
        for key in ["accuracy", "completeness", "f_score"] {
            let (a, b) = (
                ours["fscore"][key].as_f64().unwrap(),
                reference[key].as_f64().unwrap(),
            );
            assert!(
                (a - b).abs() < 1e-12,
                "{key} with mask {mask}: {a} against {b}"
            );
        }
        let f = ours["fscore"]["f_score"].as_f64().unwrap();
        if pred == &empty {
            assert_eq!(f, 0.0);
        } else {
            assert!(f > 0.5 && f < 0.999, "moved voxels cost some F-score: {f}");
        }
    }
}
