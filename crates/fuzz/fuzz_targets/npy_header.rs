//! Any bytes as a `.npy` file: the header parser (whole or partial input) and the array parser.
#![no_main]

use libfuzzer_sys::fuzz_target;
use occ3d_core::io::npy::{Header, NpyArray};

fuzz_target!(|data: &[u8]| {
    if let Ok(Some(h)) = Header::parse(data) {
        assert!(h.data_offset <= data.len());
    }
    let _ = NpyArray::parse(data.to_vec());
});
