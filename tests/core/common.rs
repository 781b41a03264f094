//! Helpers shared by the integration tests.

use std::path::{Path, PathBuf};

use occ3d_core::io::npy::{DType, NpyArray};
use occ3d_core::rng::Rng;
use occ3d_core::{Dense3, Flavour, GridSpec, OccLabel};

/// A `python3` of the test environment (numpy and the nuScenes devkit, pinned in
/// `tests/python/requirements.txt`), created under `target/py-venv` on first use.
pub fn python() -> std::process::Command {
    static READY: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    let python = READY.get_or_init(|| {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let venv = root.join("target/py-venv");
        let status = std::process::Command::new("bash")
            .arg(root.join("tests/python/setup-venv.sh"))
            .arg(&venv)
            .status()
            .expect("bash runs tests/python/setup-venv.sh");
        assert!(status.success(), "could not create the Python test environment (needs python3 with venv and access to PyPI)");
        venv.join("bin/python")
    });
    std::process::Command::new(python)
}

/// Runs the test Python with `args`; fails the test, showing what it printed, unless it succeeds.
/// Returns its standard output.
pub fn run_python<S: AsRef<std::ffi::OsStr>>(args: impl IntoIterator<Item = S>) -> String {
    let out = python().args(args).output().expect("the test Python runs");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "python failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

/// Runs the `occ3d-studio` binary with `args` and collects its output.
pub fn studio(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_occ3d-studio"))
        .args(args)
        .output()
        .unwrap()
}

/// Runs the binary, fails the test (showing stderr) unless it succeeds, returns its stdout.
pub fn studio_ok(args: &[&str]) -> String {
    let out = studio(args);
    assert!(
        out.status.success(),
        "occ3d-studio {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// The real Occ3D-nuScenes frame, as the repository bundles it (the same bytes as
/// `../shared/reference/occ3d-nuscenes-sample/labels.npz`).
pub fn real_sample() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("sample-scenes/occ3d-nuscenes-sample/labels.npz")
}

/// `../shared/<rel>` when it exists. Otherwise prints why the caller skips and returns `None`,
/// or fails when `OCC3D_REQUIRE_SHARED` is set (`.ci/run` sets it: CI always has `../shared`).
pub fn shared(rel: &str) -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared")
        .join(rel);
    if p.exists() {
        return Some(p);
    }
    assert!(
        std::env::var_os("OCC3D_REQUIRE_SHARED").is_none(),
        "OCC3D_REQUIRE_SHARED is set but {} is missing",
        p.display()
    );
    eprintln!(
        "skipped: {} is not there (real data lives beside the repository)",
        p.display()
    );
    None
}

/// A fresh temporary folder named after `tag`, removed when dropped.
pub fn temp_dir(tag: &str) -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix(&format!("occ3d-test-{tag}-"))
        .tempdir()
        .expect("a temporary folder")
}

/// A random but plausible nuScenes label: mostly free, masks nested (camera within LiDAR).
pub fn random_label(seed: u64) -> OccLabel {
    let mut r = Rng::new(seed);
    let mut label = OccLabel::empty(GridSpec::OCC3D_NUSCENES, Flavour::Nuscenes);
    for i in 0..label.grid.len() {
        let occupied = r.f64() < 0.07;
        label.semantics.as_mut_slice()[i] = if occupied { r.below(17) as u8 } else { 17 };
        let lidar = r.f64() < 0.1 || occupied;
        label.mask_lidar.as_mut_slice()[i] = lidar as u8;
        label.mask_camera.as_mut_slice()[i] = (lidar && r.f64() < 0.7) as u8;
    }
    label
}

/// `semantics` with a fraction of voxels replaced by random classes.
pub fn perturbed(semantics: &Dense3<u8>, fraction: f64, seed: u64) -> Dense3<u8> {
    let mut r = Rng::new(seed);
    semantics.map(|v| {
        if r.f64() < fraction {
            r.below(18) as u8
        } else {
            v
        }
    })
}

/// An npz with one uint8 array under `key`.
pub fn u8_npz(key: &str, shape: Vec<usize>, data: Vec<u8>) -> Vec<u8> {
    let a = NpyArray::new(DType::U8, shape, data).unwrap();
    occ3d_core::io::npz::npz_bytes(&[(key, &a)]).unwrap()
}

/// Copies the folder `from` to `to`, recursively.
pub fn copy_dir(from: &std::path::Path, to: &std::path::Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let path = entry.unwrap().path();
        if is_lock(&path) {
            continue;
        }
        let target = to.join(path.file_name().unwrap());
        if path.is_dir() {
            copy_dir(&path, &target);
        } else {
            std::fs::copy(&path, &target).unwrap();
        }
    }
}

/// Whether `path` is an inspector's root lock, which comes and goes while other tests have the
/// bundled sample open: copies and listings of a root leave it out.
fn is_lock(path: &Path) -> bool {
    path.file_name()
        .is_some_and(|n| n == occ3d_core::inspect::root_lock::LOCK_FILE)
}

/// Every file under `root` by its path relative to `root`, with its bytes.
pub fn files_under(root: &Path) -> std::collections::BTreeMap<PathBuf, Vec<u8>> {
    let mut out = std::collections::BTreeMap::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if is_lock(&p) {
                continue;
            }
            if p.is_dir() {
                stack.push(p);
            } else {
                out.insert(
                    p.strip_prefix(root).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    out
}

/// Points the `generation.json` of a copied generated root at its source `scene`.
pub fn set_source(root: &Path, scene: &Path) {
    let gen_path = root.join("generation.json");
    let mut record: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&gen_path).unwrap()).unwrap();
    record["source"] = serde_json::Value::String(scene.display().to_string());
    std::fs::write(&gen_path, serde_json::to_vec(&record).unwrap()).unwrap();
}

/// A lens like the Waymo cameras' (the real frame's FRONT camera, rounded): some 20 pixels at
/// the corners of a 1600 px image.
pub fn waymo_like_lens() -> Option<occ3d_core::geometry::Lens> {
    occ3d_core::geometry::Lens::new(occ3d_core::geometry::Distortion {
        k1: 0.04,
        k2: -0.33,
        p1: 0.001,
        p2: -0.0015,
        k3: 0.0,
    })
}

/// The mIoU (percent) of a confusion matrix as the JSON reports write it (`{"n", "counts"}`,
/// `counts[gt * n + pred]`, free last), by the official rule computed here: classes with an
/// empty union left out, free not scored.
pub fn miou_of_confusion_json(m: &serde_json::Value) -> f64 {
    let n = m["n"].as_u64().unwrap() as usize;
    let c: Vec<u64> = m["counts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    let ious: Vec<f64> = (0..n - 1)
        .filter_map(|k| {
            let tp = c[k * n + k];
            let row: u64 = (0..n).map(|p| c[k * n + p]).sum();
            let col: u64 = (0..n).map(|g| c[g * n + k]).sum();
            (row + col > tp).then(|| tp as f64 / (row + col - tp) as f64)
        })
        .collect();
    ious.iter().sum::<f64>() / ious.len() as f64 * 100.0
}
