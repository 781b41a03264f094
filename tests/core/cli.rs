//! The command line as a user runs it: output, exit codes and one-line errors.

use crate::common::{real_sample, studio, studio_ok, temp_dir};

#[test]
fn info_reports_the_real_sample() {
    let sample = real_sample();
    let text = studio_ok(&["info", sample.to_str().unwrap()]);
    assert!(text.contains("free voxels:            600,908"), "{text}");
    assert!(text.contains("LiDAR-observed voxels:  56,601"), "{text}");
    assert!(text.contains("camera-observed voxels: 43,355"), "{text}");
    assert!(text.contains("driveable_surface"));
    let json = studio(&["info", "--json", sample.to_str().unwrap()]);
    let v: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    assert_eq!(v["free"], 600_908);
    assert_eq!(v["mask_camera"], 43_355);
}

#[test]
fn bad_input_is_one_line_and_exit_code_2() {
    let dir = temp_dir("cli");
    let junk = dir.path().join("junk.npz");
    std::fs::write(&junk, b"this is not a zip file at all").unwrap();
    for path in [junk, dir.path().join("missing.npz")] {
        let out = studio(&["info", path.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(2));
        let err = String::from_utf8(out.stderr).unwrap();
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(
            err.starts_with("error: ") && err.contains(path.to_str().unwrap()),
            "{err}"
        );
    }
}

#[test]
fn eval_prints_the_official_table_and_json() {
    let dir = temp_dir("cli-eval");
    let sample = real_sample();
    let json = dir.path().join("report.json");
    let text = studio_ok(&[
        "eval",
        "--gt",
        sample.to_str().unwrap(),
        "--pred",
        sample.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(text.contains("===> car - IoU = 100.00"), "{text}");
    assert!(text.contains("===> bicycle - IoU = nan"), "{text}");
    assert!(
        text.contains("===> mIoU of 1 samples (camera mask): 100.00"),
        "{text}"
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(json).unwrap()).unwrap();
    assert_eq!(v["miou"], 100.0);
    assert_eq!(v["confusion_matrix"][17][17], 20_491);
}

#[test]
fn every_subcommand_has_help() {
    let every = [
        "info",
        "eval",
        "synth",
        "render",
        "generate",
        "check",
        "ablate",
        "view",
        "apply-edits",
        "scene",
    ];
    for sub in every {
        let out = studio(&[sub, "--help"]);
        assert!(out.status.success());
        let text = String::from_utf8(out.stdout).unwrap();
        assert!(
            text.len() > 300,
            "{sub} --help is real documentation:\n{text}"
        );
    }
}

#[test]
fn render_refuses_bad_requests_in_one_line() {
    let sample = real_sample();
    let dir = temp_dir("cli-render");
    let out_png = dir.path().join("x.png");
    let cases: [&[&str]; 3] = [
        &["--view", "camera:CAM_FRONT"],
        &["--hide", "unicorn"],
        &["--size", "12by34"],
    ];
    for extra in cases {
        let mut args = vec![
            "render",
            sample.to_str().unwrap(),
            "--out",
            out_png.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let out = studio(&args);
        assert_eq!(out.status.code(), Some(2), "{extra:?}");
        let err = String::from_utf8(out.stderr).unwrap();
        assert_eq!(err.lines().count(), 1, "{extra:?}: {err}");
        assert!(!out_png.exists());
    }
}
