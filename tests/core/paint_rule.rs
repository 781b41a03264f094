//! `unlabelled.rule`: on a scene whose lidarseg labels are deleted, the default (`auto`) paints
//! the static points from the 2D masks, says so, and scores higher against the exact truth
//! than the height rule on the same points; `scene` says which rule generation will take.

use std::path::Path;

use serde_json::Value;

use crate::common::{copy_dir, miou_of_confusion_json, studio, studio_ok, temp_dir};

/// The camera-mask truth mIoU `check` reports for a generated root.
fn truth_miou(root: &Path, json: &Path) -> f64 {
    studio_ok(&[
        "check",
        root.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    let report: Value = serde_json::from_slice(&std::fs::read(json).unwrap()).unwrap();
    miou_of_confusion_json(&report["truth"]["in_camera_mask"])
}

#[test]
fn without_lidarseg_the_masks_paint_the_static_world_better_than_the_height_rule() {
    let dir = temp_dir("paint");
    let scene = dir.path().join("scene");
    copy_dir(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("sample-scenes/synth-0001"),
        &scene,
    );
    std::fs::remove_dir_all(scene.join("lidarseg")).unwrap();
    std::fs::remove_file(scene.join("v1.0-mini/lidarseg.json")).unwrap();
    let s = scene.to_str().unwrap();

    let plan = studio_ok(&["scene", s]);
    assert!(
        plan.contains("no lidarseg labels, 2D masks")
            && plan.contains("painted with the class of the 2D mask pixel"),
        "{plan}"
    );

    let painted = dir.path().join("painted");
    let out = studio(&["generate", s, "--out", painted.to_str().unwrap()]);
    assert!(out.status.success());
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(
        said.contains(
            "painted from the 2D masks (unlabelled.rule = auto: scenes with masks and no lidarseg)"
        ),
        "{said}"
    );

    let height = dir.path().join("height");
    let config = dir.path().join("height.toml");
    std::fs::write(&config, "[unlabelled]\nrule = \"height_split\"\n").unwrap();
    let out = studio(&[
        "generate",
        s,
        "--out",
        height.to_str().unwrap(),
        "--config",
        config.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("(unlabelled.rule = height_split)"));

    let with_paint = truth_miou(&painted, &dir.path().join("p.json"));
    let by_height = truth_miou(&height, &dir.path().join("h.json"));
    eprintln!("truth mIoU without lidarseg: paint {with_paint:.2}, height rule {by_height:.2}");
    assert!(
        with_paint > by_height + 5.0,
        "paint {with_paint:.2} against the height rule {by_height:.2}"
    );
}
