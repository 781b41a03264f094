//! Editing: applying and undoing a 100k-voxel edit [<= 30 ms each], saving a 200x200x16 label
//! atomically [<= 100 ms].

use std::path::Path;
use std::time::Instant;

use crate::timing::median_ms;
use occ3d_core::edit::{EditCommand, EditSession};
use occ3d_core::io::{load_label, save_label};

pub fn run(sample: &Path) {
    let label = load_label(sample).unwrap();
    let mut edited = label.clone();
    let mut session = EditSession::new();
    let n = label.grid.len() as u32;
    let voxels: Vec<u32> = (0..100_000u32).map(|i| (i * 6 + 1) % n).collect();
    let (mut apply, mut undo) = (Vec::new(), Vec::new());
    for round in 0..9 {
        let cmd = EditCommand::SetClass {
            voxels: voxels.clone(),
            class: (round % 16) as u8,
        };
        let t = Instant::now();
        session.apply(&mut edited, "bench", cmd).unwrap();
        apply.push(t.elapsed().as_secs_f64() * 1e3);
        let t = Instant::now();
        session.undo(&mut edited);
        undo.push(t.elapsed().as_secs_f64() * 1e3);
    }
    apply.sort_by(f64::total_cmp);
    undo.sort_by(f64::total_cmp);
    println!(
        "edit: set class on 100,000 voxels: apply median {:.1} ms, undo median {:.1} ms (9 runs)",
        apply[4], undo[4]
    );
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench-edit");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("labels.npz");
    let (ms, min) = median_ms(9, || save_label(&path, &label).unwrap());
    println!(
        "edit: save 200x200x16 label (temp file, fsync, rename): median {ms:.1} ms (min {min:.1}, 9 runs)"
    );
}
