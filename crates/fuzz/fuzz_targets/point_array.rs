//! Any bytes as an N x 3 `.npy` point array (`visibility --points/--origins`): parsed from
//! memory, and read from a file, whose one-call path for float32 files must agree with the
//! converting parse.
#![no_main]

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use occ3d_core::io::point_array::{parse_point_array, read_point_array};

/// This process's scratch file (fuzzing jobs run as separate processes).
fn scratch() -> &'static Path {
    static PATH: OnceLock<PathBuf> = OnceLock::new();
    PATH.get_or_init(|| std::env::temp_dir().join(format!("occ3d-fuzz-{}.npy", std::process::id())))
}

fuzz_target!(|data: &[u8]| {
    let parsed = parse_point_array(Path::new("fuzz.npy"), data.to_vec());
    if let Ok(points) = &parsed {
        assert!(points.len() * 12 <= data.len());
        assert!(points.iter().all(|p| p.is_finite()));
    }
    std::fs::write(scratch(), data).unwrap();
    let read = read_point_array(scratch());
    assert_eq!(read.ok(), parsed.ok(), "reading the file and parsing its bytes disagree");
});
