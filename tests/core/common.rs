//! Helpers shared by the integration tests.

use std::path::{Path, PathBuf};

use occ3d_studio::io::npy::{DType, NpyArray};
use occ3d_studio::rng::Rng;
use occ3d_studio::{Dense3, Flavour, GridSpec, OccLabel};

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

/// The real Occ3D-nuScenes frame in `../shared`.
pub fn real_sample() -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/reference/occ3d-nuscenes-sample/labels.npz");
    assert!(
        p.is_file(),
        "the shared real sample is missing at {}",
        p.display()
    );
    p
}

/// A fresh temporary folder, removed when dropped.
pub struct TempDir(pub PathBuf);

impl TempDir {
    pub fn new(tag: &str) -> TempDir {
        let mut r = Rng::new(std::process::id() as u64 ^ tag.len() as u64 ^ nanos());
        let p = std::env::temp_dir().join(format!("occ3d-test-{tag}-{:x}", r.next_u64()));
        std::fs::create_dir_all(&p).unwrap();
        TempDir(p)
    }

    pub fn join(&self, p: &str) -> PathBuf {
        self.0.join(p)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn nanos() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64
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
    occ3d_studio::io::npz::npz_bytes(&[(key, &a)]).unwrap()
}
