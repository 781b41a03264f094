//! Any bytes as one table of a small but complete nuScenes-layout scene (the first byte picks
//! the table): opening it and building every sequence must fail with an error, never panic.
#![no_main]

use std::path::PathBuf;
use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use occ3d_core::datasets::nuscenes::NuScenes;
use occ3d_synth::{SynthConfig, generate};

const TABLES: [&str; 14] = [
    "attribute",
    "calibrated_sensor",
    "category",
    "ego_pose",
    "instance",
    "lidarseg",
    "log",
    "map",
    "sample",
    "sample_annotation",
    "sample_data",
    "scene",
    "sensor",
    "visibility",
];

/// A generated scene (0.5 s, 2 keyframes, tiny images) in a folder of its own, made once.
fn scene() -> &'static PathBuf {
    static ROOT: OnceLock<PathBuf> = OnceLock::new();
    ROOT.get_or_init(|| {
        let root = std::env::temp_dir().join(format!("occ3d-fuzz-tables-{}", std::process::id()));
        let config = SynthConfig {
            seed: 1,
            seconds: 0.5,
            lidar_hz: 10,
            image_size: [32, 18],
            truth_window: 1,
            ..SynthConfig::default()
        };
        generate(&config, &root).expect("the synthetic scene");
        root
    })
}

fuzz_target!(|data: &[u8]| {
    let Some((&pick, table)) = data.split_first() else {
        return;
    };
    let root = scene();
    let name = TABLES[pick as usize % TABLES.len()];
    let path = root.join("v1.0-mini").join(format!("{name}.json"));
    let original = std::fs::read(&path).expect("table");
    std::fs::write(&path, table).expect("write the fuzzed table");
    if let Ok(ds) = NuScenes::open(root, None) {
        for scene in ds.scene_names() {
            let _ = ds.sequence(scene);
        }
    }
    std::fs::write(&path, original).expect("restore the table");
});
