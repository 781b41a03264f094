//! `eval --by-distance`: mIoU per band of horizontal distance from the ego vehicle, against the
//! official mIoU computed in numpy on each band's voxels of the camera mask.

use serde_json::Value;

use crate::common::{real_sample, run_python, studio_ok, temp_dir};

#[test]
fn each_distance_band_scores_as_numpy_on_its_voxels() {
    let dir = temp_dir("bands");
    let sample = real_sample();
    let pred = dir.path().join("pred.npz");
    let json = dir.path().join("report.json");
    // A prediction that is worse far away: classes scrambled with a chance growing with range.
    let script = r#"
import sys, json, numpy as np
d = np.load(sys.argv[1])
gt, cam = d["semantics"], d["mask_camera"].astype(bool)
c = (np.arange(200) + 0.5) * 0.4 - 40
dist = np.hypot(c[:, None], c[None, :])[:, :, None] * np.ones((1, 1, 16))
rng = np.random.default_rng(9)
pred = gt.copy()
flip = rng.random(gt.shape) < dist / 80
pred[flip] = rng.integers(0, 18, flip.sum())
np.savez_compressed(sys.argv[2], semantics=pred)
out = []
for lo, hi in [(0, 20), (20, 30), (30, 40), (40, np.inf)]:
    m = cam & (dist >= lo) & (dist < hi)
    hist = np.bincount(18 * gt[m].astype(int) + pred[m], minlength=324).reshape(18, 18)
    with np.errstate(divide="ignore", invalid="ignore"):
        iou = np.diag(hist) / (hist.sum(1) + hist.sum(0) - np.diag(hist))
    v = np.nanmean(iou[:17]) * 100
    out.append(None if np.isnan(v) else float(v))
print(json.dumps(out))
"#;
    let want: Vec<Option<f64>> = serde_json::from_str(&run_python([
        "-c".as_ref(),
        script.as_ref(),
        sample.as_os_str(),
        pred.as_os_str(),
    ]))
    .unwrap();
    let out = studio_ok(&[
        "eval",
        "--gt",
        sample.to_str().unwrap(),
        "--pred",
        pred.to_str().unwrap(),
        "--by-distance",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(
        out.contains("===> mIoU 0-20 m: ") && out.contains("===> mIoU 40+ m: "),
        "{out}"
    );
    let report: Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let bands = report["by_distance"].as_array().unwrap();
    assert_eq!(bands.len(), 4);
    for (band, want) in bands.iter().zip(&want) {
        match (band["miou"].as_f64(), want) {
            (Some(a), Some(b)) => assert!((a - b).abs() < 1e-9, "{band} against {b}"),
            (a, b) => assert!(a.is_none() && b.is_none(), "{band} against {b:?}"),
        }
    }
    let near = bands[0]["miou"].as_f64().unwrap();
    let far = bands[2]["miou"].as_f64().unwrap();
    assert!(
        near > far,
        "the prediction is worse far away: {near} against {far}"
    );
}
