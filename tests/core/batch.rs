//! Sharded, resumable generation over a multi-scene root: three shards (from `--shard`, a Slurm
//! array's environment and a Kubernetes Indexed Job's) and a merge write the bytes of a single
//! run; a killed task is simply run again; unchanged scenes are kept; merges that mix runs or
//! miss scenes are refused.

use std::path::Path;
use std::time::SystemTime;

use occ3d_core::datasets::nuscenes::NuScenes;
use occ3d_synth::{SynthConfig, generate_scenes};
use serde_json::Value;

use crate::common::{files_under, studio, studio_ok, temp_dir};

/// Three small synthetic scenes (`synth-0005` to `synth-0007`) in one dataroot.
fn three_scene_root(root: &Path) -> Vec<String> {
    let config = SynthConfig {
        seed: 5,
        seconds: 0.5,
        lidar_hz: 4,
        image_size: [160, 90],
        truth_window: 1,
        ..SynthConfig::default()
    };
    let reports = generate_scenes(&config, 3, root).unwrap();
    reports.into_iter().map(|r| r.scene).collect()
}

/// `generate ROOT --out OUT` with `extra` arguments and environment; its output.
fn generate(root: &Path, out: &Path, extra: &[&str], env: &[(&str, &str)]) -> std::process::Output {
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_occ3d-studio"));
    cmd.args([
        "generate",
        root.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
    .args(extra)
    .env_remove("SLURM_ARRAY_TASK_ID")
    .env_remove("JOB_COMPLETION_INDEX");
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.output().unwrap()
}

/// Environment variables of a task.
type Env<'a> = &'a [(&'a str, &'a str)];

fn json_lines(out: &std::process::Output) -> Vec<Value> {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("not JSON: {l}: {e}")))
        .collect()
}

/// The `status` of each `scene` end event, by scene.
fn scene_statuses(lines: &[Value]) -> Vec<(String, String)> {
    lines
        .iter()
        .filter(|l| l["event"] == "scene" && l["status"] != "started")
        .map(|l| {
            (
                l["scene"].as_str().unwrap().into(),
                l["status"].as_str().unwrap().into(),
            )
        })
        .collect()
}

fn label_times(out: &Path) -> Vec<SystemTime> {
    files_under(&out.join("gts"))
        .keys()
        .map(|k| {
            std::fs::metadata(out.join("gts").join(k))
                .unwrap()
                .modified()
                .unwrap()
        })
        .collect()
}

#[test]
fn three_shards_and_a_merge_write_the_bytes_of_a_single_run_and_a_killed_task_is_rerun() {
    let dir = temp_dir("shards");
    let root = dir.path().join("root");
    let scenes = three_scene_root(&root);
    let single = dir.path().join("single");
    assert!(generate(&root, &single, &[], &[]).status.success());
    let want = files_under(&single);
    assert!(want.contains_key(Path::new("annotations.json")));
    assert_eq!(
        want.keys().filter(|k| k.starts_with("scenes")).count(),
        3,
        "one record per scene"
    );

    let sharded = dir.path().join("sharded");
    let tasks: [(&[&str], Env); 3] = [
        (&["--shard", "0/3"], &[]),
        // A Slurm array submitted as --array=3-5: task 4 is the second.
        (
            &[],
            &[
                ("SLURM_ARRAY_TASK_ID", "4"),
                ("SLURM_ARRAY_TASK_MIN", "3"),
                ("SLURM_ARRAY_TASK_COUNT", "3"),
            ],
        ),
        (
            &[],
            &[("JOB_COMPLETION_INDEX", "2"), ("OCC3D_SHARD_COUNT", "3")],
        ),
    ];
    for (i, (args, env)) in tasks.iter().enumerate() {
        let mut args = args.to_vec();
        args.push("--json");
        let lines = json_lines(&generate(&root, &sharded, &args, env));
        assert_eq!(lines[0]["event"], "shard");
        assert_eq!(lines[0]["scenes"], serde_json::json!([scenes[i]]));
        assert_eq!(
            scene_statuses(&lines),
            [(scenes[i].clone(), "generated".into())]
        );
        assert_eq!(lines.last().unwrap()["event"], "summary");
        if i == 0 {
            // The other shards have not run yet: the merge names what is missing.
            let early = studio(&["merge", sharded.to_str().unwrap()]);
            assert_eq!(early.status.code(), Some(2));
            let err = String::from_utf8_lossy(&early.stderr);
            assert!(err.contains("2 of 3 scenes have no record"), "{err}");
            assert!(
                err.contains(&scenes[1]) && err.contains(&scenes[2]),
                "{err}"
            );
        }
    }
    assert!(
        !sharded.join("annotations.json").exists(),
        "shards leave the index to the merge"
    );
    studio_ok(&["merge", sharded.to_str().unwrap()]);
    assert!(
        files_under(&sharded) == want,
        "3 shards + merge differ from a single run"
    );

    // A task killed as it wrote its first label leaves no record; run again, it completes.
    let killed = dir.path().join("killed");
    let crash = generate(
        &root,
        &killed,
        &[],
        &[("OCC3D_STUDIO_CRASH_AT", "after-rename")],
    );
    assert!(!crash.status.success());
    assert!(!killed.join("scenes").exists() || files_under(&killed.join("scenes")).is_empty());
    // A thread that was writing another label when the process died leaves its temporary file.
    let stale = killed.join("gts").join(&scenes[0]).join("left-by-the-kill");
    std::fs::create_dir_all(&stale).unwrap();
    std::fs::write(stale.join(".labels.npz.tmp-99999"), b"partial").unwrap();
    let rerun = generate(&root, &killed, &["--json"], &[]);
    let statuses = scene_statuses(&json_lines(&rerun));
    assert!(
        statuses.iter().all(|(_, s)| s == "generated"),
        "{statuses:?}"
    );
    assert!(
        files_under(&killed) == want,
        "the rerun differs from a single run"
    );

    // Run once more: every scene is kept and no label is rewritten.
    let before = label_times(&killed);
    let again = json_lines(&generate(&root, &killed, &["--json"], &[]));
    assert!(
        scene_statuses(&again)
            .iter()
            .all(|(_, s)| s == "unchanged, kept")
    );
    assert_eq!(label_times(&killed), before);
    assert!(files_under(&killed) == want);

    // One changed LiDAR sweep: only its scene is generated again.
    let ds = NuScenes::open(&root, None).unwrap();
    let sweep = &ds.sequence(&scenes[1]).unwrap().sweeps[1].points_path;
    let mut bytes = std::fs::read(sweep).unwrap();
    bytes[0] ^= 1;
    std::fs::write(sweep, bytes).unwrap();
    let changed = json_lines(&generate(&root, &killed, &["--json"], &[]));
    let expect: Vec<(String, String)> = [
        (0, "unchanged, kept"),
        (1, "generated"),
        (2, "unchanged, kept"),
    ]
    .iter()
    .map(|&(i, s)| (scenes[i].clone(), s.to_string()))
    .collect();
    assert_eq!(scene_statuses(&changed), expect);
}

#[test]
fn merges_of_different_runs_and_bad_shards_are_refused() {
    let dir = temp_dir("shard-refusals");
    let root = dir.path().join("root");
    let scenes = three_scene_root(&root);
    let out = dir.path().join("out");
    let narrow = dir.path().join("narrow.toml");
    std::fs::write(&narrow, "[aggregation]\nstatic_window_sweeps = 1\n").unwrap();
    let two = ["--scene", &scenes[0], "--scene", &scenes[1]];
    let with = |shard: &str, config: Option<&Path>| {
        let mut args = two.to_vec();
        args.extend(["--shard", shard, "--json"]);
        if let Some(c) = config {
            args.extend(["--config", c.to_str().unwrap()]);
        }
        json_lines(&generate(&root, &out, &args, &[]))
    };
    with("0/2", None);
    with("1/2", Some(&narrow));
    let merged = studio(&["merge", out.to_str().unwrap()]);
    assert_eq!(merged.status.code(), Some(2));
    let err = String::from_utf8_lossy(&merged.stderr);
    assert!(
        err.contains(&format!("{}.json", scenes[1])) && err.contains("pipeline configuration"),
        "{err}"
    );
    // The scene made with the other configuration is regenerated, not kept.
    assert_eq!(
        scene_statuses(&with("1/2", None)),
        [(scenes[1].clone(), "generated".into())]
    );
    studio_ok(&["merge", out.to_str().unwrap()]);

    for (args, env, says) in [
        (vec!["--shard", "2/2"], vec![], "--shard 2/2"),
        (
            vec!["--scene", "nope"],
            vec![],
            "--scene nope: no such scene",
        ),
        (
            vec![],
            vec![("SLURM_ARRAY_TASK_ID", "1")],
            "SLURM_ARRAY_TASK_COUNT is not",
        ),
        (
            vec![],
            vec![("JOB_COMPLETION_INDEX", "0")],
            "OCC3D_SHARD_COUNT is not",
        ),
    ] {
        let o = generate(&root, &out, &args, &env);
        assert_eq!(o.status.code(), Some(2), "{args:?} {env:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(says) && err.lines().count() == 1, "{err}");
    }
}
