//! The quality suite (`occ3d-studio quality`, `merge`): its file's checks, the report's figures
//! against hand-made records, and three of the built-in suite's test scenes as a regression test:
//! run as two shards, merged, their truth mIoU recomputed from the records' counts and held to
//! the figures measured when the suite's defaults were set, within stated tolerances.

use std::collections::BTreeSet;

use occ3d_core::quality::suite::record::{KeyframeScore, SceneResult, StepSeconds};
use occ3d_core::quality::suite::report::SuiteReport;
use occ3d_core::quality::suite::spec::{Split, SuiteScene, SuiteSpec};
use occ3d_core::quality::truth::TruthQuality;
use serde_json::Value;

use crate::common::{miou_of_confusion_json, studio, studio_ok, temp_dir};

fn stderr_of(args: &[&str]) -> (i32, String) {
    let out = studio(args);
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_suite_file_that_tests_on_a_tuned_street_or_sets_the_seed_is_refused_in_one_line() {
    let dir = temp_dir("suite-bad");
    let cases = [
        (
            "[[condition]]\nname = \"a\"\nsynth = \"--seconds 2\"\ntune = [5]\n\
             [[condition]]\nname = \"b\"\nsynth = \"--seconds 2 --pose-noise-m 0.1\"\ntest = [5]\n",
            "seed 5 is a test seed of b and a tune seed of a",
        ),
        (
            "[[condition]]\nname = \"a\"\nsynth = \"--seed 3\"\ntest = [4]\n",
            "synth sets --seed",
        ),
        (
            "[[condition]]\nname = \"a\"\nsynth = \"\"\ntest = [4]\n[[condition]]\nname = \"a\"\nsynth = \"\"\ntest = [6]\n",
            "condition a: named twice",
        ),
        (
            "[[condition]]\nname = \"a b\"\nsynth = \"\"\ntest = [4]\n",
            "a name is letters, digits and '-'",
        ),
        (
            "[[condition]]\nname = \"a\"\nsynth = \"\"\n",
            "no tune or test seeds",
        ),
        (
            "[[condition]]\nname = \"a\"\nsynth = \"\"\ntest = [1]\nseeds = 3\n",
            "unknown field",
        ),
        ("condition = 3\n", "not a quality suite"),
        // An option synth does not know is found before any scene runs.
        (
            "[[condition]]\nname = \"a\"\nsynth = \"--sekonds 2\"\ntest = [4]\n",
            "scene a-4: synth --seed 4 --sekonds 2: unexpected argument '--sekonds'",
        ),
    ];
    for (i, (text, expected)) in cases.iter().enumerate() {
        let path = dir.path().join(format!("bad{i}.toml"));
        std::fs::write(&path, text).unwrap();
        let out = dir.path().join(format!("out{i}"));
        let (code, err) = stderr_of(&[
            "quality",
            "--suite",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 2, "case {i}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "case {i}: one line: {err}");
        assert!(
            err.contains(path.to_str().unwrap()),
            "case {i} names the file: {err}"
        );
        assert!(err.contains(expected), "case {i}: {err}");
        assert!(!out.exists(), "case {i}: nothing written");
    }
}

#[test]
fn the_built_in_suite_spans_the_conditions_with_unseen_test_streets() {
    let list = studio_ok(&["quality", "--list"]);
    let rows: Vec<(String, String, String)> = list
        .lines()
        .map(|l| {
            let mut w = l.split_whitespace();
            let name = w.next().unwrap().to_string();
            let split = w.next().unwrap().to_string();
            assert_eq!(w.next(), Some("synth"));
            (name, split, w.collect::<Vec<_>>().join(" "))
        })
        .collect();
    assert!(rows.len() >= 24, "at least 24 scenes: {}", rows.len());
    let seed = |args: &str| -> u64 {
        let mut w = args.split_whitespace();
        while let Some(x) = w.next() {
            if x == "--seed" {
                return w.next().unwrap().parse().unwrap();
            }
        }
        panic!("no --seed in {args}")
    };
    let tune: BTreeSet<u64> = rows
        .iter()
        .filter(|r| r.1 == "tune")
        .map(|r| seed(&r.2))
        .collect();
    let test: BTreeSet<u64> = rows
        .iter()
        .filter(|r| r.1 == "test")
        .map(|r| seed(&r.2))
        .collect();
    assert!(
        tune.is_disjoint(&test),
        "tune {tune:?} and test {test:?} share streets"
    );
    assert!(
        tune.contains(&1),
        "the bundled scene's street, tuned on, is a tune seed"
    );
    // Each condition the issue names has test scenes.
    for flags in [
        "--lidar-hz 10",
        "--lidar-hz 20",
        "--pose-noise-m 0.1 --pose-noise-deg 0.3",
        "--calibration-error-deg",
        "--lidar-motion",
        "--dark-dropout 0.5",
        "--unboxed-movers 6",
        "--thin-structures",
        "--camera-lag-ms 50",
        "--unboxed-movers 6 --dark-dropout 0.5 --dark-range-noise 0.1 --thin-structures --camera-lag-ms 50",
        "--seconds 10",
        "--format waymo",
    ] {
        assert!(
            rows.iter().any(|r| r.1 == "test" && r.2.contains(flags)),
            "no test scene with {flags}"
        );
    }
    // Only tune scenes, by split; unknown names refused.
    let tune_list = studio_ok(&[
        "quality",
        "--out",
        "/nonexistent",
        "--list",
        "--split",
        "tune",
    ]);
    assert_eq!(
        tune_list.lines().count(),
        rows.iter().filter(|r| r.1 == "tune").count()
    );
    let (code, err) = stderr_of(&["quality", "--out", "/x", "--list", "--scenes", "clean-9999"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("--scenes clean-9999: not a scene of the suite"),
        "{err}"
    );
}

/// A hand-made record: `hits` of `n` voxels of class 0 predicted 0 and the rest predicted 1
/// (truth all class 0), over two classes and free.
fn record(name: &str, condition: &str, split: Split, hits: usize, measure: f64) -> SceneResult {
    let n = 100;
    let gt = vec![0u8; n];
    let pred: Vec<u8> = (0..n).map(|i| u8::from(i >= hits)).collect();
    let mut truth = TruthQuality::new(3);
    truth.in_camera_mask.add(&gt, &pred, None);
    truth.overall.add(&gt, &pred, None);
    truth.geometry_in_camera_mask = [hits as u64, 0, (n - hits) as u64];
    SceneResult {
        scene: SuiteScene {
            name: name.into(),
            condition: condition.into(),
            split,
            seed: 0,
            synth_args: vec!["--seed".into(), "0".into()],
        },
        fingerprint: "f".into(),
        classes: vec!["a".into(), "b".into()],
        truth,
        keyframes: vec![KeyframeScore {
            token: "t".into(),
            truth_miou: Some(hits as f64),
            measures: [("held-out depth within 1 m".to_string(), Some(measure))].into(),
        }],
        seconds: StepSeconds {
            synth: 1.0,
            generate: 2.0,
            check: 3.0,
        },
    }
}

#[test]
fn the_report_means_worsts_and_ranks_as_computed_by_hand() {
    // Class a: IoU hits/100; class b: 0 predicted right of (100 - hits) predicted -> IoU 0;
    // scene mIoU = (hits/100 + 0) / 2 * 100 = hits / 2.
    let records = [
        record("c-1", "c", Split::Test, 80, 0.3),
        record("c-2", "c", Split::Test, 60, 0.2),
        record("c-3", "c", Split::Test, 90, 0.9),
        record("d-4", "d", Split::Test, 50, 0.1),
        record("c-5", "c", Split::Tune, 70, 0.5),
    ];
    let r = SuiteReport::of(&records).unwrap();
    let c = r
        .groups
        .iter()
        .find(|g| g.condition == "c" && g.split == Split::Test)
        .unwrap();
    assert_eq!(c.scenes, 3);
    assert!((c.mean.unwrap() - (40.0 + 30.0 + 45.0) / 3.0).abs() < 1e-9);
    assert_eq!(c.worst, Some(("c-2".to_string(), 30.0)));
    // Class a over the three scenes together: 230 hits of 300.
    assert!((c.class_iou[0].unwrap() - 230.0 / 300.0 * 100.0).abs() < 1e-9);
    assert_eq!(c.class_iou[1], Some(0.0));
    // Geometric IoU per scene = hits / 100.
    assert!((c.mean_geometric_iou.unwrap() - (80.0 + 60.0 + 90.0) / 3.0).abs() < 1e-9);
    assert_eq!(c.seconds_per_scene, 6.0);
    let all_test = r.totals.iter().find(|g| g.split == Split::Test).unwrap();
    assert_eq!(all_test.scenes, 4);
    assert_eq!(all_test.worst, Some(("d-4".to_string(), 25.0)));
    // The measure orders the four test keyframes as their truth does: rho 1.
    let (_, ranks) = r.ranking.iter().find(|(s, _)| *s == Split::Test).unwrap();
    let depth = ranks
        .iter()
        .find(|x| x.measure == "held-out depth within 1 m")
        .unwrap();
    assert_eq!((depth.keyframes, depth.scenes), (4, 4));
    assert!((depth.rho_keyframes.unwrap() - 1.0).abs() < 1e-12);
    let md = r.markdown();
    assert!(
        md.contains("| c | test | 3 | 38.33 | 30.00 (c-2) |"),
        "{md}"
    );
    // One condition scoring two class sets is refused.
    let mut odd = record("c-6", "c", Split::Test, 10, 0.0);
    odd.classes = vec!["x".into(), "y".into()];
    let err = SuiteReport::of(&[records[0].clone(), odd]).unwrap_err();
    assert!(err.to_string().contains("score different classes"), "{err}");
    // And a suite's own parse agrees with its scenes.
    let spec = SuiteSpec::parse(
        "s",
        "[[condition]]\nname = \"c\"\nsynth = \"--seconds 2\"\ntune = [5]\ntest = [1, 2]\n",
    )
    .unwrap();
    let names: Vec<String> = spec.scenes().into_iter().map(|s| s.name).collect();
    assert_eq!(names, ["c-5", "c-1", "c-2"]);
}

/// The scenes of the regression test, with their truth mIoU when the defaults were set and how
/// far a change may move it before the test fails.
const REGRESSION: [(&str, f64); 3] = [
    ("clean-201", 82.86),
    ("pose-noise-206", 83.48),
    ("realism-214", 76.24),
];
/// Truth mIoU points a scene may drop (or rise: then the figure here is updated) before the
/// regression test fails. Generation is deterministic, so a change to the figures is a change
/// of the pipeline, not noise.
const TOLERANCE: f64 = 0.5;

#[test]
fn three_suite_scenes_as_two_shards_merge_into_the_figures_of_the_defaults() {
    let dir = temp_dir("suite-ci");
    let out = dir.path().join("run");
    let out_s = out.to_str().unwrap();
    let names: Vec<&str> = REGRESSION.iter().map(|r| r.0).collect();
    let scenes = names.join(",");
    let shard = |s: &str| {
        let o = studio(&["quality", "--out", out_s, "--scenes", &scenes, "--shard", s]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    shard("0/2");
    // Merging before the other shard ran names what is missing.
    let (code, err) = stderr_of(&["merge", out_s]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("1 of 3 scenes have no current record yet (pose-noise-206)"),
        "{err}"
    );
    shard("1/2");
    studio_ok(&["merge", out_s]);
    let report: Value =
        serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let mut failures = Vec::new();
    for (name, expected) in REGRESSION {
        let record: Value = serde_json::from_slice(
            &std::fs::read(out.join("scenes").join(name).join("record.json")).unwrap(),
        )
        .unwrap();
        let miou = miou_of_confusion_json(&record["truth"]["in_camera_mask"]);
        let line = report["scenes"]
            .as_array()
            .unwrap()
            .iter()
            .find(|s| s["name"] == name)
            .unwrap();
        assert!(
            (line["miou"].as_f64().unwrap() - miou).abs() < 1e-9,
            "{name}: report and counts agree"
        );
        assert!(
            md.contains(&format!("| {name} | test | {miou:.2} |")),
            "{name} in report.md"
        );
        assert!(
            !out.join("scenes").join(name).join("data").exists(),
            "data removed"
        );
        assert!(
            out.join("scenes")
                .join(name)
                .join("labels/annotations.json")
                .is_file()
        );
        eprintln!("{name}: truth mIoU {miou:.2} (recorded {expected:.2})");
        if !(miou > expected - TOLERANCE && miou < expected + TOLERANCE) {
            failures.push(format!(
                "{name}: {miou:.2}, recorded {expected:.2} +- {TOLERANCE}"
            ));
        }
    }
    assert!(failures.is_empty(), "truth mIoU moved: {failures:?}");
    // A resubmitted shard keeps its current records, and the report is the same bytes.
    let before = std::fs::read(out.join("report.json")).unwrap();
    let again = shard("0/2");
    assert!(again.contains("kept (record current)"), "{again}");
    studio_ok(&["merge", out_s]);
    assert_eq!(std::fs::read(out.join("report.json")).unwrap(), before);
    // Another selection into the same folder is refused.
    let (code, err) = stderr_of(&["quality", "--out", out_s, "--scenes", "clean-202"]);
    assert_eq!(code, 2);
    assert!(err.contains("describes another suite run"), "{err}");
}
