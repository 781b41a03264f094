//! The crate boundaries of docs/ARCHITECTURE.md, checked with `cargo tree`: the core library
//! pulls in no GUI, GPU, command-line or Python crate nor the synthetic scenes, the synthetic
//! scenes only the core, the renderer no UI, command-line or
//! Python crate, and the Python package none of the window or the command line.

use std::process::Command;

/// The packages in the normal and build dependency tree of workspace member `package`.
fn dependency_names(package: &str) -> Vec<String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args(["tree", "--locked", "-p", package, "-e", "normal,build"])
        .args(["--prefix", "none", "--format", "{p}"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo tree runs");
    assert!(
        out.status.success(),
        "cargo tree -p {package} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let mut names: Vec<String> = text
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .map(str::to_string)
        .collect();
    names.sort();
    names.dedup();
    names
}

fn assert_free_of(package: &str, forbidden: &[&str]) {
    let names = dependency_names(package);
    assert!(
        names.iter().any(|n| n == package),
        "{package} is not in its own tree: {names:?}"
    );
    let found: Vec<&String> = names
        .iter()
        .filter(|n| {
            forbidden
                .iter()
                .any(|f| n.as_str() == *f || n.starts_with(&format!("{f}-")))
        })
        .collect();
    assert!(found.is_empty(), "{package} depends on {found:?}");
}

/// Window, UI-toolkit and command-line crates: neither library may pull them in.
const UI_AND_CLI: [&str; 6] = ["egui", "eframe", "rfd", "clap", "indicatif", "winit"];

/// The Python bindings: only the Python package itself may pull them in.
const PYTHON: [&str; 3] = ["pyo3", "numpy", "occ3d-python"];

#[test]
fn the_core_library_has_no_gui_gpu_cli_or_python_dependency() {
    let gpu_and_renderer = ["wgpu", "naga", "occ3d-render"];
    assert_free_of(
        "occ3d-core",
        &[
            &UI_AND_CLI[..],
            &gpu_and_renderer,
            &PYTHON,
            &["occ3d-synth"],
        ]
        .concat(),
    );
}

#[test]
fn the_synthetic_scenes_need_only_the_core_library() {
    assert_free_of(
        "occ3d-synth",
        &[
            &UI_AND_CLI[..],
            &["wgpu", "occ3d-render", "occ3d-inspector"],
            &PYTHON,
        ]
        .concat(),
    );
    assert!(
        dependency_names("occ3d-synth")
            .iter()
            .any(|n| n == "occ3d-core")
    );
}

#[test]
fn the_renderer_knows_no_ui_toolkit_command_line_or_python() {
    assert_free_of(
        "occ3d-render",
        &[&UI_AND_CLI[..], &["occ3d-inspector"], &PYTHON].concat(),
    );
    // It does draw with wgpu: the check above looks at a real tree.
    assert!(dependency_names("occ3d-render").iter().any(|n| n == "wgpu"));
}

#[test]
fn the_python_package_binds_the_libraries_not_the_window_or_command_line() {
    assert_free_of(
        "occ3d-python",
        &[&UI_AND_CLI[..], &["occ3d-inspector", "occ3d-studio"]].concat(),
    );
    assert!(dependency_names("occ3d-python").iter().any(|n| n == "pyo3"));
}
