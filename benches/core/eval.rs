//! Evaluation of 1000 compressed frames against a straightforward numpy implementation run on the
//! same files in the same invocation [>= 10x its frames per second].

use std::path::Path;
use std::time::Instant;

use crate::fixtures::{derived, prediction, walk_size};
use crate::timing::median_ms;
use occ3d_core::eval::{EvalOptions, MaskKind, evaluate};
use occ3d_core::io::npy::{DType, NpyArray};
use occ3d_core::io::npz::write_npz;
use occ3d_core::io::{load_label, save_label};

pub fn run(sample: &Path) {
    // The frames are written once and kept under target/ for later runs.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench-eval-1000");
    let done = dir.join("complete");
    let real = load_label(sample).unwrap();
    let frames = 1000;
    let s = Instant::now();
    for f in (0..frames).filter(|_| !done.is_file()) {
        let label = derived(&real, f);
        let token = format!("{f:032x}");
        let gt_dir = dir.join(format!("gts/scene-{:04}/{token}", f / 40));
        std::fs::create_dir_all(&gt_dir).unwrap();
        save_label(gt_dir.join("labels.npz"), &label).unwrap();
        let pred = prediction(&label.semantics, f as u64);
        let a = NpyArray::new(DType::U8, vec![200, 200, 16], pred.into_vec()).unwrap();
        std::fs::create_dir_all(dir.join("pred")).unwrap();
        write_npz(dir.join(format!("pred/{token}.npz")), &[("semantics", &a)]).unwrap();
    }
    std::fs::write(&done, b"").unwrap();
    let bytes: u64 = walk_size(&dir);
    println!(
        "eval data: {frames} frames ready in {:.1} s, {:.1} MB compressed",
        s.elapsed().as_secs_f64(),
        bytes as f64 / 1e6
    );
    let opts = EvalOptions::new(MaskKind::Camera);
    let mut miou = 0.0;
    let (ours, _) = median_ms(5, || {
        miou = evaluate(&dir, &dir.join("pred"), opts, &|_| {})
            .unwrap()
            .confusion
            .miou()
            .unwrap();
    });
    // The numpy of the test environment (tests/python/requirements.txt).
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let python = root.join("target/py-venv/bin/python");
    let setup = std::process::Command::new("bash")
        .arg(root.join("tests/python/setup-venv.sh"))
        .status();
    assert!(
        setup.is_ok_and(|s| s.success()),
        "tests/python/setup-venv.sh failed"
    );
    let mut numpy_s = Vec::new();
    let mut numpy_miou = 0.0;
    for _ in 0..3 {
        let out = std::process::Command::new(&python)
            .arg(root.join("tests/python/official_miou.py"))
            .arg(&dir)
            .arg(dir.join("pred"))
            .arg("semantics")
            .output()
            .expect("the test Python runs");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8(out.stdout).unwrap();
        let v: Vec<f64> = text
            .split_whitespace()
            .map(|x| x.parse().unwrap())
            .collect();
        numpy_s.push(v[0] * 1e3);
        numpy_miou = v[1];
    }
    numpy_s.sort_by(f64::total_cmp);
    let numpy = numpy_s[1];
    println!(
        "eval {frames} frames (camera mask): ours median {ours:.0} ms = {:.0} frames/s; numpy median {numpy:.0} ms = {:.0} frames/s; ratio {:.1}x; mIoU ours {miou:.6} numpy {numpy_miou:.6}",
        frames as f64 / ours * 1e3,
        frames as f64 / numpy * 1e3,
        numpy / ours
    );
}
