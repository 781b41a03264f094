//! docs/ARCHITECTURE.md stays a true map: every file it names exists, and every source file of
//! the crates it maps is named there (a crate's `mod.rs` files and the binary's `main.rs`, which
//! only declare modules, excepted).

use std::path::{Path, PathBuf};

/// Where the map's paths are relative to: the repository root and each crate's sources.
const ROOTS: [&str; 9] = [
    ".",
    "src",
    "crates/occ3d-core/src",
    "crates/occ3d-render/src",
    "crates/occ3d-inspector/src",
    "crates/occ3d-synth/src",
    "crates/occ3d-python",
    "crates/occ3d-python/python/occ3d",
    "crates/occ3d-render/src/gpu",
];

/// The source trees whose every file the map must name, with the prefix the map writes.
const MAPPED: [(&str, &str); 6] = [
    ("src", ""),
    ("crates/occ3d-core/src", ""),
    ("crates/occ3d-render/src", ""),
    ("crates/occ3d-inspector/src", ""),
    ("crates/occ3d-synth/src", ""),
    ("crates/occ3d-python/src", "src/"),
];

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn map() -> String {
    std::fs::read_to_string(repo().join("docs/ARCHITECTURE.md")).expect("docs/ARCHITECTURE.md")
}

/// The file names the map writes in backticks: code spans ending in a source or doc extension.
fn named_files(text: &str) -> Vec<String> {
    let extensions = [".rs", ".wgsl", ".py", ".pyi", ".sh", ".md"];
    text.split('`')
        .skip(1)
        .step_by(2)
        .filter(|span| !span.contains(' ') && extensions.iter().any(|e| span.ends_with(e)))
        .map(str::to_string)
        .collect()
}

fn source_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            source_files(&path, out);
        } else if matches!(
            path.extension().and_then(|e| e.to_str()),
            Some("rs" | "wgsl")
        ) {
            out.push(path);
        }
    }
}

#[test]
fn every_file_the_map_names_exists() {
    let text = map();
    let names = named_files(&text);
    assert!(
        names.len() > 100,
        "the map names only {} files",
        names.len()
    );
    let missing: Vec<&String> = names
        .iter()
        .filter(|n| !ROOTS.iter().any(|root| repo().join(root).join(n).exists()))
        .collect();
    assert!(
        missing.is_empty(),
        "docs/ARCHITECTURE.md names files that do not exist: {missing:?}"
    );
}

#[test]
fn every_source_file_is_on_the_map() {
    let text = map();
    let mut unmapped = Vec::new();
    for (dir, prefix) in MAPPED {
        let root = repo().join(dir);
        let mut files = Vec::new();
        source_files(&root, &mut files);
        assert!(!files.is_empty(), "no sources under {dir}");
        for file in files {
            let relative = file
                .strip_prefix(&root)
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/");
            let declares_only =
                relative.ends_with("mod.rs") || (dir == "src" && relative == "main.rs");
            if !declares_only && !text.contains(&format!("`{prefix}{relative}`")) {
                unmapped.push(format!("{dir}/{relative}"));
            }
        }
    }
    assert!(
        unmapped.is_empty(),
        "source files missing from docs/ARCHITECTURE.md: {unmapped:?}"
    );
}
