//! The whole `occ3d-studio visibility` process on a user's 2,000,000 rays from two `.npy` files,
//! grouped by sweep and shuffled [<= 150 ms each; >= 20x faster than OctoMap], against OctoMap
//! 1.9's `insertPointCloud` on the same files in the same invocation
//! (`benches/octomap/insert_point_cloud.cpp`, built here against Debian's `liboctomap-dev`;
//! skipped with the reason when it cannot be built).

use std::path::{Path, PathBuf};
use std::process::Command;

use occ3d_core::io::load_label;

use crate::fixtures::{aggregated_cloud, shuffled_cloud, write_points};
use crate::timing::{interleaved_ms, report_variants};

pub fn run(sample: &Path) {
    let dir = tempfile::tempdir().unwrap();
    let grouped = aggregated_cloud(2_000_000);
    let shuffled = shuffled_cloud(&grouped, 7);
    let files = |name: &str, c: &(Vec<_>, Vec<_>, Vec<u8>)| {
        (
            write_points(dir.path(), &format!("{name}-points.npy"), &c.0),
            write_points(dir.path(), &format!("{name}-origins.npy"), &c.1),
            dir.path().join(format!("{name}-out.npz")),
        )
    };
    let (grouped, shuffled) = (files("grouped", &grouped), files("shuffled", &shuffled));
    let studio = |(points, origins, out): &(PathBuf, PathBuf, PathBuf)| {
        let status = Command::new(env!("CARGO_BIN_EXE_occ3d-studio"))
            .arg("visibility")
            .arg(sample)
            .args([
                "--points".as_ref(),
                points.as_os_str(),
                "--origins".as_ref(),
                origins.as_os_str(),
                "--out".as_ref(),
                out.as_os_str(),
            ])
            .stdout(std::process::Stdio::null())
            .status()
            .unwrap();
        assert!(status.success(), "occ3d-studio visibility failed");
    };
    let octomap = octomap_baseline(dir.path());
    let runs = if octomap.is_some() { 3 } else { 7 };
    let mut variants: Vec<Box<dyn FnMut()>> = vec![
        Box::new(|| studio(&grouped)),
        Box::new(|| studio(&shuffled)),
    ];
    if let Some(exe) = &octomap {
        let (points, origins, _) = &grouped;
        variants.push(Box::new(move || {
            let out = Command::new(exe).arg(points).arg(origins).output().unwrap();
            assert!(out.status.success(), "the OctoMap baseline failed");
            println!(
                "OctoMap baseline: {}",
                String::from_utf8_lossy(&out.stdout).trim()
            );
        }));
    }
    let mut refs: Vec<&mut dyn FnMut()> = variants.iter_mut().map(|v| &mut **v as _).collect();
    let times = interleaved_ms(runs, &mut refs);
    let masks = |out: &Path| {
        let l = load_label(out).unwrap();
        (l.mask_lidar, l.mask_camera)
    };
    assert!(
        masks(&grouped.2) == masks(&shuffled.2),
        "the shuffled cloud's masks differ"
    );
    let mut named = vec![
        ("occ3d-studio, grouped by sweep", times[0]),
        ("occ3d-studio, shuffled", times[1]),
    ];
    if octomap.is_some() {
        named.push(("OctoMap insertPointCloud process, grouped", times[2]));
    }
    report_variants(
        "the whole visibility process on 2,000,000 rays from two .npy files, identical masks:",
        runs,
        &named,
    );
    if let Some(&(octomap, _)) = times.get(2) {
        println!(
            "OctoMap's process takes {:.1}x as long as occ3d-studio's grouped, {:.1}x shuffled",
            octomap / times[0].0,
            octomap / times[1].0
        );
    }
}

/// The OctoMap baseline built into `dir`, or `None` (with the reason printed) where it cannot be.
fn octomap_baseline(dir: &Path) -> Option<PathBuf> {
    if !Path::new("/usr/include/octomap/octomap.h").exists() {
        println!("OctoMap baseline skipped: liboctomap-dev is not installed");
        return None;
    }
    let source =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/octomap/insert_point_cloud.cpp");
    let exe = dir.join("octomap-insert");
    let built = Command::new("g++")
        .args(["-O2", "-o"])
        .arg(&exe)
        .arg(&source)
        .args(["-loctomap", "-loctomath"])
        .status();
    match built {
        Ok(s) if s.success() => Some(exe),
        other => {
            println!("OctoMap baseline skipped: g++ could not build it ({other:?})");
            None
        }
    }
}
