//! Any bytes as a Waymo `.tfrecord` segment: opening, reading every frame, turning its range
//! images into points, describing the segment, reading it as a sequence (calibrations, boxes,
//! cameras) and loading each sweep's points, labels and camera images fail with errors or
//! succeed, never panic, and allocate nothing a record or a compressed payload only claims.
#![no_main]

use libfuzzer_sys::fuzz_target;
use occ3d_core::datasets::waymo::describe::describe_segment;
use occ3d_core::datasets::waymo::range_image::range_image_returns;
use occ3d_core::datasets::waymo::segment::WaymoSegment;
use occ3d_core::datasets::waymo::sequence::read_segment;

fuzz_target!(|data: &[u8]| {
    let path = std::env::temp_dir().join(format!("occ3d-fuzz-waymo-{}.tfrecord", std::process::id()));
    std::fs::write(&path, data).unwrap();
    if let Ok(segment) = WaymoSegment::open(&path) {
        for i in 0..segment.len() {
            let Ok(frame) = segment.frame(i) else { continue };
            let calibrations = frame.context.map(|c| c.laser_calibrations).unwrap_or_default();
            for laser in &frame.lasers {
                let Some(cal) = calibrations.iter().find(|c| c.name == laser.name) else {
                    continue;
                };
                for image in [&laser.ri_return1, &laser.ri_return2].into_iter().flatten() {
                    let _ = range_image_returns(cal, image, None);
                }
            }
        }
        let summary = describe_segment(&segment);
        assert_eq!(summary.frames + summary.failures.len(), segment.len());
    }
    if let Ok(seq) = read_segment(&path) {
        assert_eq!(seq.sweeps.len(), seq.keyframes.len());
        for sweep in &seq.sweeps {
            if let Ok(loaded) = sweep.load_sweep_points(true) {
                let n = loaded.points.len();
                assert!(loaded.labels.as_ref().is_none_or(|l| l.len() == n));
                assert!(loaded.sensors.is_empty() || loaded.sensors.len() == n);
                assert!(loaded.sensors.iter().all(|&s| (s as usize) < loaded.origins.len()));
                let _ = sweep.load_lidarseg(n);
            }
        }
        for keyframe in &seq.keyframes {
            for camera in &keyframe.cameras {
                let _ = camera.decode_image();
            }
        }
    }
});
