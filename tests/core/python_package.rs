//! The `occ3d` Python package (`crates/occ3d-python`): built by maturin into the test
//! environment (`target/py-venv`) as a wheel of this checkout, then its pytest suite
//! (`crates/occ3d-python/tests/`) runs against this build's `occ3d-studio` binary. The suite
//! checks the official metric's arithmetic and printed lines, RayIoU against the command line
//! and SparseOcc's code ray for ray, visibility against the command line byte for byte,
//! `generate` against the command line's files, renders, every bad-input path, a panic, two
//! threads at once and memory over 10,000 calls.

use std::path::Path;

use crate::common::python;

#[test]
fn the_python_package_passes_its_tests() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let venv_python = python().get_program().to_owned();
    let wheels = crate::common::temp_dir("wheels");
    // The dev profile shares the workspace's build; `pip install ./crates/occ3d-python` builds
    // the release one.
    let status = std::process::Command::new(root.join("target/py-venv/bin/maturin"))
        .args(["build", "--quiet", "--profile", "dev", "-m"])
        .arg(root.join("crates/occ3d-python/Cargo.toml"))
        .arg("-i")
        .arg(&venv_python)
        .arg("-o")
        .arg(wheels.path())
        .status()
        .expect("maturin runs");
    assert!(status.success(), "maturin could not build the package");
    let wheel = std::fs::read_dir(wheels.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "whl"))
        .expect("a wheel");
    let status = python()
        .args([
            "-m",
            "pip",
            "install",
            "--quiet",
            "--disable-pip-version-check",
        ])
        .args(["--no-deps", "--force-reinstall"])
        .arg(&wheel)
        .status()
        .unwrap();
    assert!(
        status.success(),
        "pip could not install {}",
        wheel.display()
    );
    let out = python()
        .args(["-m", "pytest", "-q", "-p", "no:cacheprovider"])
        .arg(root.join("crates/occ3d-python/tests"))
        .env("OCC3D_STUDIO_BIN", env!("CARGO_BIN_EXE_occ3d-studio"))
        .env("RUST_BACKTRACE", "0")
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "pytest failed:\n{text}");
    eprintln!("{}", text.lines().last().unwrap_or(""));
}
