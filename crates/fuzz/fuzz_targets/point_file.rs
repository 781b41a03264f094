//! Any bytes as a `.pcd.bin` point file.
#![no_main]

use libfuzzer_sys::fuzz_target;
use occ3d_core::datasets::nuscenes::points::parse_points;

fuzz_target!(|data: &[u8]| {
    if let Ok(points) = parse_points(std::path::Path::new("fuzz.pcd.bin"), data) {
        assert_eq!(points.len() * 20, data.len());
        assert!(points.iter().all(|p| p.xyz.iter().all(|v| v.is_finite())));
    }
});
