//! Any bytes as a `labels.npz`: the archive, its entries and the label checks must fail with an
//! error, never panic or allocate what a header claims.
#![no_main]

use libfuzzer_sys::fuzz_target;
use occ3d_core::io::labels::LabelFile;
use occ3d_core::io::npz::NpzReader;

fuzz_target!(|data: &[u8]| {
    let path = std::path::Path::new("fuzz/labels.npz");
    if let Ok(npz) = NpzReader::from_bytes(path, data.to_vec())
        && let Ok(file) = LabelFile::from_npz(path, npz)
    {
        let _ = file.load();
    }
});
