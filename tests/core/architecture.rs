//! The crate boundaries of docs/ARCHITECTURE.md, checked with `cargo tree`: the core library
//! pulls in no GUI, GPU or command-line crate, and the renderer no UI or command-line crate.

use std::process::Command;

/// The packages in the normal and build dependency tree of workspace member `package`.
fn dependency_names(package: &str) -> Vec<String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args(["tree", "--offline", "-p", package, "-e", "normal,build"])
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

#[test]
fn the_core_library_has_no_gui_gpu_or_cli_dependency() {
    let gpu_and_renderer = ["wgpu", "naga", "occ3d-render"];
    assert_free_of("occ3d-core", &[&UI_AND_CLI[..], &gpu_and_renderer].concat());
}

#[test]
fn the_renderer_knows_no_ui_toolkit_or_command_line() {
    assert_free_of(
        "occ3d-render",
        &[&UI_AND_CLI[..], &["occ3d-inspector"]].concat(),
    );
    // It does draw with wgpu: the check above looks at a real tree.
    assert!(dependency_names("occ3d-render").iter().any(|n| n == "wgpu"));
}
