//! The label generation pipeline on one nuScenes-like keyframe (+-10 sweeps at 20 Hz of about
//! 31,500 points, all instances, 6 cameras at 800x450, 200x200x16) end to end [<= 3 s], with
//! per-stage times.

use std::path::Path;

use crate::timing::median_ms;
use occ3d_core::datasets::nuscenes::NuScenes;
use occ3d_core::pipeline::{PipelineConfig, Timings, generate_keyframe, prepare};
use occ3d_core::visibility::CpuCameraCaster;
use occ3d_synth::{SynthConfig, generate};

pub fn run() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench-pipeline");
    if !root.join("synth-report.json").is_file() {
        let config = SynthConfig {
            seed: 2,
            seconds: 2.0,
            ..SynthConfig::default()
        };
        generate(&config, &root).unwrap();
    }
    let ds = NuScenes::open(&root, None).unwrap();
    let seq = ds.sequence(ds.scene_names()[0]).unwrap();
    let kf = seq.keyframes.len() / 2;
    // The baseline: the pipeline without sweep registration and without the refinement's point
    // evidence, as it was before both existed.
    let mut baseline = PipelineConfig::default();
    baseline.register.enabled = false;
    baseline.refine.keep_measured = false;
    baseline.refine.keep_min_sweeps = 0;
    baseline.refine.ray_must_meet_points = false;
    let run = |config: &PipelineConfig| {
        let timings = Timings::default();
        let prep = prepare(&seq, config, &timings).unwrap();
        let r = generate_keyframe(&prep, kf, config, &timings, &CpuCameraCaster).unwrap();
        (r.stats.points, timings)
    };
    let mut last = Vec::new();
    let mut medians = Vec::new();
    for (name, config) in [
        ("default", PipelineConfig::default()),
        ("baseline", baseline),
    ] {
        let mut stages = Timings::default();
        let mut points = 0;
        let (ms, min) = median_ms(5, || (points, stages) = run(&config));
        println!(
            "pipeline ({name}): one keyframe end to end ({} sweeps loaded and split, {points} points aggregated, 6 cameras 800x450): median {ms:.0} ms (min {min:.0}, 5 runs)",
            seq.sweeps.len()
        );
        medians.push(ms);
        last.push((name, stages));
    }
    println!(
        "pipeline: default / baseline = {:.2}; stages of the last runs (ms):",
        medians[0] / medians[1]
    );
    for (name, stages) in last {
        for (stage, secs, _) in stages.entries() {
            println!("  {name:<9} {stage:<22} {:>7.1}", secs * 1e3);
        }
    }
}
