//! Any bytes as a root's `review.json` and as a generation run's scene record: opening either
//! must give a value or a one-line error, never a panic; a review file that opens must save and
//! reopen unchanged, and a merge over a record that loads must write or refuse, never panic.
#![no_main]

use std::path::PathBuf;

use libfuzzer_sys::fuzz_target;
use occ3d_core::batch::merge::merge;
use occ3d_core::batch::scene_record::SceneRecord;
use occ3d_core::release::GtFrame;
use occ3d_core::review::state::ReviewFile;

fn workdir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("occ3d-fuzz-records-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("scenes")).unwrap();
    dir
}

fuzz_target!(|data: &[u8]| {
    let dir = workdir();
    let frames = vec![GtFrame {
        scene: "scene-0001".into(),
        token: "t".into(),
        path: dir.join("gts/scene-0001/t"),
    }];
    std::fs::write(dir.join("review.json"), data).unwrap();
    if let Ok(file) = ReviewFile::open(&dir, &frames) {
        file.save(&dir).unwrap();
        assert_eq!(ReviewFile::open(&dir, &frames).unwrap(), file);
    }
    let record = dir.join("scenes/scene-0001.json");
    std::fs::write(&record, data).unwrap();
    if SceneRecord::load(&record).is_ok() {
        let _ = merge(&dir);
    }
    let _ = std::fs::remove_file(&record);
});
