//! The inspector's data side: opening the bundled generated root and loading one frame (label,
//! truth, 6 camera images and masks, thumbnails), the work behind a frame switch.

use std::path::Path;

use crate::timing::median_ms;
use occ3d_core::inspect::Source;

pub fn run() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join(occ3d_inspector::BUNDLED_SAMPLE);
    let (open_ms, min) = median_ms(5, || {
        Source::open(&root).unwrap();
    });
    println!(
        "inspector: open the bundled generated root: median {open_ms:.1} ms (min {min:.1}, 5 runs)"
    );
    let source = Source::open(&root).unwrap();
    let (ms, min) = median_ms(9, || {
        source.load(1).unwrap();
    });
    println!(
        "inspector: load one frame (label, truth, 6 images + masks + thumbnails): median {ms:.1} ms (min {min:.1}, 9 runs)"
    );
}
