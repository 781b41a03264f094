//! Any bytes as a file of each other format (`formats/`): a SurroundOcc, OpenOccupancy or
//! OpenOcc v1 `.npy`, an OpenOcc v2 `labels.npz`, a UniOcc npz, a MonoScene `_1_1.npy` and each file of a
//! SemanticKITTI frame, chosen by the first byte. A read either fails with an error or gives a label that validates on its grid.
#![no_main]

use std::path::PathBuf;
use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use occ3d_core::formats::{self, Format};

/// This process's scratch folder (fuzzing jobs run as separate processes).
fn scratch() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("occ3d-fuzz-formats-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    })
}

const TARGETS: [(&str, Format); 9] = [
    ("rows.pcd.bin.npy", Format::SurroundOcc),
    ("rows.npy", Format::OpenOccupancy),
    ("000_occ.npy", Format::OpenOccV1),
    ("labels.npz", Format::OpenOccV2),
    ("000.npz", Format::UniOcc),
    ("000000_1_1.npy", Format::SemanticKitti),
    ("000001.bin", Format::SemanticKitti),
    ("000002.label", Format::SemanticKitti),
    ("000003.invalid", Format::SemanticKitti),
];

fuzz_target!(|data: &[u8]| {
    let Some((&pick, bytes)) = data.split_first() else {
        return;
    };
    let (name, format) = TARGETS[pick as usize % TARGETS.len()];
    let path = scratch().join(name);
    std::fs::write(&path, bytes).unwrap();
    if let Ok(label) = formats::read(&path, Some(format)) {
        assert_eq!(label.format, format);
        assert_eq!(label.validate(), Ok(()));
    }
    let _ = formats::detect(&path);
    std::fs::remove_file(&path).unwrap();
});
