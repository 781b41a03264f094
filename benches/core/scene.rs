//! Generating the bundled sample scene [<= 60 s], and loading one keyframe with its +-10 sweeps
//! through the nuScenes reader.

use std::path::Path;

use crate::timing::median_ms;
use occ3d_core::datasets::nuscenes::NuScenes;
use occ3d_synth::{SynthConfig, generate};

pub fn run() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench-scene");
    let bundled = SynthConfig {
        seed: 1,
        seconds: 1.5,
        lidar_hz: 10,
        ..SynthConfig::default()
    };
    let (gen_ms, _) = median_ms(3, || {
        generate(&bundled, &dir.join("bundled")).unwrap();
    });
    println!(
        "synth bundled sample scene (1.5 s, 10 Hz, 6 cameras 800x450): median {gen_ms:.0} ms (3 runs)"
    );
    // A nuScenes-rate scene: 2 s at 20 Hz, the middle keyframe has +-10 sweeps.
    let root = dir.join("nuscenes-rate");
    generate(
        &SynthConfig {
            seed: 2,
            seconds: 2.0,
            ..SynthConfig::default()
        },
        &root,
    )
    .unwrap();
    let mut loaded = 0;
    let (load_ms, min) = median_ms(7, || {
        let ds = NuScenes::open(&root, None).unwrap();
        let seq = ds.sequence(ds.scene_names()[0]).unwrap();
        let kf = &seq.keyframes[seq.keyframes.len() / 2];
        loaded = 0;
        for s in &seq.sweeps[kf.lidar - 10..=kf.lidar + 10] {
            let points = s.load_points().unwrap();
            if let Some(labels) = s.load_lidarseg(points.len()).unwrap() {
                assert_eq!(labels.len(), points.len());
            }
            loaded += points.len();
        }
    });
    println!(
        "reader: open tables + sequence + keyframe with +-10 sweeps ({loaded} points): median {load_ms:.1} ms (min {min:.1}, 7 runs)"
    );
}
