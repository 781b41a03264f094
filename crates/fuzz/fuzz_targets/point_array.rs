//! Any bytes as an N x 3 `.npy` point array (`visibility --points/--origins`).
#![no_main]

use libfuzzer_sys::fuzz_target;
use occ3d_core::io::point_array::parse_point_array;

fuzz_target!(|data: &[u8]| {
    if let Ok(points) = parse_point_array(std::path::Path::new("fuzz.npy"), data.to_vec()) {
        assert!(points.len() * 12 <= data.len());
        assert!(points.iter().all(|p| p.is_finite()));
    }
});
