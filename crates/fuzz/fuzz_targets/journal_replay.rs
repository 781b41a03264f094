//! Any text as an edit journal, replayed on a small label: commands with voxels outside the
//! grid, unknown classes, missing instances or wrong counts must fail the replay, not panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use occ3d_core::edit::EditSession;
use occ3d_core::edit::journal::parse_journal;
use occ3d_core::grid::{Dense3, GridSpec};
use occ3d_core::label::{Flavour, OccLabel};

fn label() -> OccLabel {
    let grid = GridSpec::from_range([0.0, 0.0, 0.0, 3.2, 3.2, 1.6], [0.4; 3]).unwrap();
    let mut l = OccLabel::empty(grid, Flavour::Nuscenes);
    let n = l.grid.len();
    for f in 0..n {
        l.semantics.as_mut_slice()[f] = (f % 18) as u8;
    }
    let ids = (0..n)
        .map(|f| if f % 18 == 0 { 1 + (f % 3) as u16 } else { 0 })
        .collect();
    l.go_instances = Some(Dense3::from_vec(l.grid.dims, ids).unwrap());
    l
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = std::path::Path::new("fuzz.jsonl");
    for torn in [false, true] {
        if let Ok(entries) = parse_journal(path, text, torn) {
            let _ = EditSession::replay(&mut label(), &entries);
        }
    }
});
