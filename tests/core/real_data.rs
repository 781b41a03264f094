//! Data as users bring it: the real nuScenes extract in `../shared` (optional tables missing,
//! sweep files absent, no lidarseg), and synthetic tables cut the way extracts cut them.

use std::path::PathBuf;

use occ3d_core::datasets::nuscenes::NuScenes;
use occ3d_synth::generate;

use crate::common::{shared, temp_dir};
use crate::synth_scenes::small_config;

fn real_extract() -> Option<PathBuf> {
    shared("reference/nuscenes-real/scene-0523")
}

#[test]
fn the_real_extract_opens_with_one_warning_per_gap() {
    let Some(root) = real_extract() else { return };
    let ds = NuScenes::open(&root, None).unwrap();
    let warnings = ds.warnings().join("\n");
    for table in ["log", "attribute", "visibility", "map", "lidarseg"] {
        assert!(warnings.contains(&format!("{table}.json")), "{warnings}");
    }
    assert_eq!(ds.warnings().len(), 5, "{warnings}");
    let seq = ds.sequence("scene-0523").unwrap();
    assert_eq!(seq.keyframes.len(), 6);
    // Only the keyframe sweeps have files: keyframe-only mode, said once with the counts.
    assert_eq!(seq.sweeps.len(), 6);
    assert!(
        seq.sweeps
            .iter()
            .all(|s| s.is_key_frame && s.points_path.is_file())
    );
    assert_eq!(seq.notes.len(), 1, "{:?}", seq.notes);
    assert!(
        seq.notes[0].contains("6 of 60") && seq.notes[0].contains("keyframe-only"),
        "{}",
        seq.notes[0]
    );
    for (i, kf) in seq.keyframes.iter().enumerate() {
        assert_eq!(kf.lidar, i, "keyframe {i} finds its own sweep");
        assert_eq!(kf.cameras.len(), 6);
    }
}

#[test]
fn a_chain_cut_between_keyframes_and_absent_sweep_files_are_tolerated() {
    let dir = temp_dir("cut-chain");
    let report = generate(&small_config(9), dir.path()).unwrap();
    let full = NuScenes::open(dir.path(), None)
        .unwrap()
        .sequence(&report.scene)
        .unwrap();
    // Delete a sweep row between keyframes 0 and 1 (its neighbours now point at nothing) and
    // the file of another sweep.
    let between = full.keyframes[0].lidar + 1;
    assert!(!full.sweeps[between].is_key_frame);
    let cut = full.sweeps[between].token.clone();
    let absent = &full.sweeps[full.keyframes[1].lidar + 1];
    assert!(!absent.is_key_frame);
    std::fs::remove_file(&absent.points_path).unwrap();
    let table = dir.path().join("v1.0-mini/sample_data.json");
    let mut rows: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(&table).unwrap()).unwrap();
    rows.retain(|r| r["token"] != cut.as_str());
    std::fs::write(&table, serde_json::to_string(&rows).unwrap()).unwrap();

    let seq = NuScenes::open(dir.path(), None)
        .unwrap()
        .sequence(&report.scene)
        .unwrap();
    let want: Vec<&str> = full
        .sweeps
        .iter()
        .filter(|s| s.token != cut && s.token != absent.token)
        .map(|s| s.token.as_str())
        .collect();
    let got: Vec<&str> = seq.sweeps.iter().map(|s| s.token.as_str()).collect();
    assert_eq!(got, want, "every remaining sweep, in time order");
    for (kf, full_kf) in seq.keyframes.iter().zip(&full.keyframes) {
        assert_eq!(seq.sweeps[kf.lidar].token, full.sweeps[full_kf.lidar].token);
    }
    assert_eq!(seq.notes.len(), 1, "{:?}", seq.notes);
}

/// Share of the keyframe's own in-grid LiDAR returns (ego body excluded) that lie in occupied
/// voxels of `label`, and the share of the ego's lane (columns within 1.6 m of its axis, 2-8 m
/// behind the rear axle and 4-10 m ahead of it) with an occupied voxel in the lowest three
/// layers (z below 0.2 m: the road).
fn own_returns_and_road(
    sweep: &occ3d_core::scene::Sweep,
    label: &occ3d_core::OccLabel,
) -> (f64, f64) {
    let split = occ3d_core::pipeline::config::SplitConfig::default();
    let in_ego = |p: glam::DVec3| {
        (0..3).all(|a| p[a] >= split.ego_box_min[a] && p[a] <= split.ego_box_max[a])
    };
    let free = label.taxonomy().free_id();
    let (mut inside, mut occupied) = (0usize, 0usize);
    for p in sweep.load_points().unwrap() {
        let ego = sweep
            .sensor_to_ego
            .transform_point(glam::Vec3::from(p.xyz).as_dvec3());
        let Some(ijk) = label.grid.voxel_of(ego) else {
            continue;
        };
        if in_ego(ego) {
            continue;
        }
        inside += 1;
        occupied += usize::from(label.semantics.as_slice()[label.grid.flat(ijk)] != free);
    }
    let (mut ring, mut road) = (0usize, 0usize);
    let [nx, ny, _] = label.grid.dims;
    for i in 0..nx {
        for j in 0..ny {
            let c = label.grid.voxel_center([i, j, 0]);
            let along = (-8.0..=-2.0).contains(&c.x) || (4.0..=10.0).contains(&c.x);
            if !along || c.y.abs() > 1.6 {
                continue;
            }
            ring += 1;
            road += usize::from((0..3).any(|k| label.semantics.get([i, j, k]) != free));
        }
    }
    (
        occupied as f64 / inside.max(1) as f64,
        road as f64 / ring.max(1) as f64,
    )
}

#[test]
fn generate_on_the_real_extract_keeps_the_static_world() {
    let Some(root) = real_extract() else { return };
    let out = temp_dir("real-generate");
    let run = crate::common::studio(&[
        "generate",
        root.to_str().unwrap(),
        "--out",
        out.path().to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{stderr}");
    assert!(
        stderr.contains("labelled driveable_surface / manmade"),
        "{stderr}"
    );
    let record = occ3d_core::pipeline::output::GenerationRecord::load(out.path()).unwrap();
    let seq = NuScenes::open(&root, None)
        .unwrap()
        .sequence("scene-0523")
        .unwrap();
    assert_eq!(record.keyframes.len(), 6);
    for kf in &seq.keyframes {
        let stats = &record.keyframes[&kf.token];
        assert!(
            stats.unlabelled > 0 && stats.labelled_by_rule == stats.unlabelled,
            "{stats:?}"
        );
        let layout = occ3d_core::release::layout::ReleaseLayout::of(out.path());
        let label = occ3d_core::io::load_label(layout.label("scene-0523", &kf.token)).unwrap();
        let (own, road) = own_returns_and_road(&seq.sweeps[kf.lidar], &label);
        eprintln!(
            "{}: {:.1}% of own in-grid returns in occupied voxels, {:.1}% of the ego lane's road occupied",
            kf.token,
            100.0 * own,
            100.0 * road
        );
        assert!(own >= 0.95, "keyframe {}: {own}", kf.token);
        assert!(
            road >= 0.95,
            "keyframe {}: road of the ego lane {road}",
            kf.token
        );
    }
    // The extract has no 2D masks: check says what it cannot compute instead of printing nan.
    let check = crate::common::studio_ok(&["check", out.path().to_str().unwrap()]);
    assert!(
        check.contains(
            "3D-2D consistency: not computed for the 6 keyframes: it needs 2D semantic masks"
        ),
        "{check}"
    );
    assert!(!check.contains("nan"), "{check}");
    // The label-free measures it can compute: the trail rate of the annotated movers, and no
    // held-out returns (every sweep of the extract went into every label).
    assert!(
        check.contains("scene-0523         no held-out returns; trail rate"),
        "{check}"
    );
    assert!(
        check.contains("generate with aggregation.hold_out_keyframe = true"),
        "{check}"
    );
}

#[test]
fn check_casts_the_held_out_keyframe_sweeps_of_the_real_extract() {
    let Some(root) = real_extract() else { return };
    let dir = temp_dir("real-held-out");
    let config = dir.path().join("hold-out.toml");
    std::fs::write(&config, "[aggregation]\nhold_out_keyframe = true\n").unwrap();
    let (out, json) = (dir.path().join("out"), dir.path().join("check.json"));
    let arg = |p: &std::path::Path| p.to_str().unwrap().to_string();
    crate::common::studio_ok(&[
        "generate",
        &arg(&root),
        "--out",
        &arg(&out),
        "--config",
        &arg(&config),
    ]);
    crate::common::studio_ok(&["check", &arg(&out), "--json", &arg(&json)]);
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 6);
    for r in rows {
        let h = &r["label_free"]["held_out"];
        let rays = h["rays"].as_f64().unwrap();
        let share = |k: &str| h[k].as_f64().unwrap() / rays;
        // The keyframe's own returns (about 34,000, 22,000-odd inside the grid): measured 3.6 to
        // 7.5% in free voxels of the labels built without them, 84 to 90% within 2 m.
        assert!(rays > 15_000.0, "{r}");
        assert!(share("returns_in_free") < 0.12, "{r}");
        assert!(h["within"][1].as_f64().unwrap() / rays > 0.75, "{r}");
        assert!(
            r["label_free"]["trails"]["swept"].as_u64().unwrap() > 1000,
            "{r}"
        );
    }
}

/// The rows of table `name` of the folder `dir`.
fn table(dir: &std::path::Path, name: &str) -> Vec<serde_json::Value> {
    serde_json::from_str(&std::fs::read_to_string(dir.join(format!("{name}.json"))).unwrap())
        .unwrap()
}

#[test]
fn scene_describes_the_real_extract_as_its_tables_say() {
    let Some(root) = real_extract() else { return };
    let out = crate::common::studio_ok(&["scene", root.to_str().unwrap(), "--json"]);
    let got: serde_json::Value = serde_json::from_str(&out).unwrap();
    // Independent counts straight from the JSON tables.
    let dir = root.join("v1.0-mini-extract");
    let sensors = table(&dir, "sensor");
    let channel_of_sensor = |token: &serde_json::Value| {
        sensors.iter().find(|s| &s["token"] == token).unwrap()["channel"].clone()
    };
    let calibrated = table(&dir, "calibrated_sensor");
    let channel = |sd: &serde_json::Value| {
        let cs = calibrated
            .iter()
            .find(|c| c["token"] == sd["calibrated_sensor_token"])
            .unwrap();
        channel_of_sensor(&cs["sensor_token"])
    };
    let sample_data = table(&dir, "sample_data");
    let lidar: Vec<&serde_json::Value> = sample_data
        .iter()
        .filter(|sd| channel(sd) == "LIDAR_TOP")
        .collect();
    let present = lidar
        .iter()
        .filter(|sd| root.join(sd["filename"].as_str().unwrap()).is_file())
        .count();
    let scene = &got["scenes"][0];
    assert_eq!(scene["name"], "scene-0523");
    assert_eq!(scene["keyframes"], table(&dir, "sample").len());
    assert_eq!(scene["lidar_rows_listed"], lidar.len());
    assert_eq!(scene["lidar_files_present"], present);
    let boxes: u64 = scene["boxes"]
        .as_object()
        .unwrap()
        .values()
        .map(|v| v.as_u64().unwrap())
        .sum();
    assert_eq!(boxes as usize, table(&dir, "sample_annotation").len());
    assert_eq!(got["lidarseg"], false);
    assert_eq!(got["missing_tables"].as_array().unwrap().len(), 4);
    let cameras = scene["cameras"].as_array().unwrap();
    assert_eq!(cameras.len(), 6);
    for c in cameras {
        assert_eq!(c["resolution"], serde_json::json!([1600, 900]));
        assert_eq!(
            (c["images_present"].as_u64(), c["masks"].as_u64()),
            (Some(6), Some(0))
        );
    }
    let plan = got["plan"].to_string();
    assert!(
        plan.contains("keyframe-only") && plan.contains("no lidarseg"),
        "{plan}"
    );
}

#[test]
fn scene_on_the_bundled_synthetic_scene_finds_nothing_missing() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sample-scenes/synth-0001");
    let out = crate::common::studio_ok(&["scene", root.to_str().unwrap(), "--json"]);
    let got: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(got["plan"], serde_json::json!([]), "{out}");
    assert_eq!(got["lidarseg"], true);
    let scene = &got["scenes"][0];
    assert_eq!(scene["keyframes"], 4);
    assert_eq!(scene["keyframes_with_lidarseg"], 4);
    assert_eq!(scene["lidar_rows_listed"], scene["lidar_files_present"]);
    for c in scene["cameras"].as_array().unwrap() {
        assert_eq!(c["masks"], 4, "{c}");
    }
    // Text output too.
    let text = crate::common::studio_ok(&["scene", root.to_str().unwrap()]);
    assert!(text.contains("generate: nothing missing"), "{text}");
}

/// One random corruption of a table row: delete it, or put null, a huge number, a string, an
/// empty list, a dangling token or a non-JSON NaN into one of its fields.
fn mutate(r: &mut occ3d_core::rng::Rng, rows: &mut Vec<serde_json::Value>) -> Option<String> {
    use serde_json::{Value, json};
    if rows.is_empty() {
        return None;
    }
    let at = r.below(rows.len() as u64) as usize;
    if r.below(6) == 0 {
        rows.remove(at);
        return None;
    }
    let row = rows[at].as_object_mut()?;
    let keys: Vec<String> = row.keys().cloned().collect();
    let key = &keys[r.below(keys.len() as u64) as usize];
    let value = match r.below(7) {
        0 => Value::Null,
        1 => json!(1e308),
        2 => json!("not a number"),
        3 => json!([]),
        4 => json!("ffffffffffffffffffffffffffffffff"),
        5 => json!(-1),
        _ => {
            // NaN is not JSON: the file becomes unparsable text.
            row.insert(key.clone(), json!("@NAN@"));
            return Some("NaN".into());
        }
    };
    row.insert(key.clone(), value);
    None
}

#[test]
fn mutated_tables_give_exit_code_2_with_one_line_or_success_never_a_panic() {
    let dir = temp_dir("mutated-tables");
    generate(&small_config(21), dir.path()).unwrap();
    let tables = dir.path().join("v1.0-mini");
    let pristine: Vec<(PathBuf, String)> = std::fs::read_dir(&tables)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            let text = std::fs::read_to_string(&p).unwrap();
            (p, text)
        })
        .collect();
    let mut r = occ3d_core::rng::Rng::new(99);
    let (mut failed, mut passed) = (0, 0);
    for round in 0..120 {
        for (p, text) in &pristine {
            std::fs::write(p, text).unwrap();
        }
        // One to three corruptions, in random tables.
        for _ in 0..1 + r.below(3) {
            let (path, _) = &pristine[r.below(pristine.len() as u64) as usize];
            let text = std::fs::read_to_string(path).unwrap();
            // A table already made unparsable this round stays so.
            let Ok(mut rows) = serde_json::from_str::<Vec<serde_json::Value>>(&text) else {
                continue;
            };
            let nan = mutate(&mut r, &mut rows);
            let mut text = serde_json::to_string(&rows).unwrap();
            if nan.is_some() {
                text = text.replace("\"@NAN@\"", "NaN");
            }
            std::fs::write(path, text).unwrap();
        }
        // Every fifth round generates (slower); the others read every sequence.
        let args: Vec<&str> = if round % 5 == 0 {
            vec!["generate", dir.path().to_str().unwrap(), "--out"]
        } else {
            vec!["scene", dir.path().to_str().unwrap()]
        };
        let out_dir = dir.path().join("out");
        let mut args = args;
        if round % 5 == 0 {
            args.push(out_dir.to_str().unwrap());
        }
        let out = crate::common::studio(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            !stderr.contains("panicked"),
            "round {round}: a panic: {stderr}"
        );
        match out.status.code() {
            Some(0) => passed += 1,
            Some(2) => {
                failed += 1;
                let errors: Vec<&str> =
                    stderr.lines().filter(|l| l.starts_with("error:")).collect();
                assert_eq!(errors.len(), 1, "round {round}: one error line: {stderr}");
                // `generate` names each failed keyframe on its own line before the summary.
                let named = errors[0].contains(".json") || stderr.contains("failed:");
                assert!(named, "round {round}: the error names the file: {stderr}");
            }
            other => panic!("round {round}: exit {other:?}: {stderr}"),
        }
    }
    eprintln!("{passed} mutated datasets read, {failed} refused with one line");
    assert!(passed > 0 && failed > 0, "{passed} passed, {failed} failed");
}
