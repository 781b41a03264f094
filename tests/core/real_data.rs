//! Data as users bring it: the real nuScenes extract in `../shared` (optional tables missing,
//! sweep files absent, no lidarseg), and synthetic tables cut the way extracts cut them.

use std::path::PathBuf;

use occ3d_core::scene::nuscenes::NuScenes;
use occ3d_core::synth::generate;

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
