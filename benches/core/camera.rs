//! Camera visibility: 6 cameras at 1600x900, every pixel, 200x200x16 [<= 0.4 s], on the CPU and,
//! where an adapter runs f64 shaders, the GPU pass, and on the Waymo fine grid.

use std::path::Path;

use crate::fixtures::{nuscenes_cameras, street_codes};
use crate::reference_visibility;
use crate::timing::{in_pool, interleaved_ms, median_ms, peak_rss_mb, report_variants};
use occ3d_core::GridSpec;
use occ3d_core::io::load_label;
use occ3d_core::visibility::{CameraCaster, CameraVisibilityOptions, camera_observed};
use occ3d_render::GpuCameraCaster;

pub fn run(sample: &Path) {
    let label = load_label(sample).unwrap();
    let occ = label.occupancy();
    let cams = nuscenes_cameras();
    let runs = 5;
    let options = CameraVisibilityOptions::default();
    let current = || camera_observed(&label.grid, &occ, &cams, options).unwrap();
    let got = current();
    let want = reference_visibility::camera(&label.grid, occ.as_slice(), &cams);
    assert!(
        got.as_slice() == want,
        "camera_observed differs from the reference"
    );
    let observed = got.count_nonzero();
    // The GPU pass where an adapter runs f64 shaders (lavapipe on the 2-core box).
    let gpu = GpuCameraCaster::new()
        .map_err(|e| println!("camera_visibility: no GPU pass: {e}"))
        .ok();
    let on_gpu = |g: &GpuCameraCaster| g.observed(&label.grid, &occ, &cams, options).unwrap();
    if let Some(g) = &gpu {
        assert!(on_gpu(g) == got, "the GPU pass differs from the CPU pass");
    }
    let mut variants: Vec<Box<dyn FnMut()>> = vec![
        Box::new(|| {
            reference_visibility::camera(&label.grid, occ.as_slice(), &cams);
        }),
        Box::new(|| {
            current();
        }),
        Box::new(|| {
            in_pool(1, current);
        }),
    ];
    if let Some(g) = &gpu {
        variants.push(Box::new(|| {
            on_gpu(g);
        }));
    }
    let times = interleaved_ms(
        runs,
        &mut variants
            .iter_mut()
            .map(|f| f.as_mut() as &mut dyn FnMut())
            .collect::<Vec<_>>(),
    );
    drop(variants);
    let cores = rayon::current_num_threads();
    let gpu_name = gpu
        .as_ref()
        .map(|g| format!("GPU pass on {}", g.adapter().name));
    let threads = format!("current, {cores} threads");
    let mut named = vec![
        ("reference (before the speed-ups)", times[0]),
        (threads.as_str(), times[1]),
        ("current, 1 thread", times[2]),
    ];
    if let Some(name) = &gpu_name {
        named.push((name, times[3]));
    }
    report_variants(
        &format!(
            "camera_visibility 6 x 1600x900 rays, real frame 200x200x16, {observed} observed voxels, identical to the reference:"
        ),
        runs,
        &named,
    );
    // The Occ3D-Waymo fine grid: a street of blocks on 164 M voxels, bit maps per thread.
    let fine = GridSpec::OCC3D_WAYMO_FINE;
    let mut occupied = street_codes(&fine).map(|c| u8::from(c != 0));
    // The ego stands on a clear road: nothing but the ground within 10 m.
    let [_, ny, nz] = fine.dims;
    for (col, column) in occupied.as_mut_slice().chunks_mut(nz).enumerate() {
        let (i, j) = (col / ny, col % ny);
        let x = fine.min[0] + (i as f64 + 0.5) * fine.voxel_size[0];
        let y = fine.min[1] + (j as f64 + 0.5) * fine.voxel_size[1];
        if x.hypot(y) < 10.0 {
            column[4..].fill(0);
        }
    }
    let mut observed = 0;
    let (med, min) = median_ms(3, || {
        observed = camera_observed(&fine, &occupied, &cams, options)
            .unwrap()
            .count_nonzero();
    });
    println!(
        "camera_visibility 6 x 1600x900 rays, street on 1600x1600x64: median {med:.1} ms (min {min:.1}, 3 runs), {observed} observed voxels, peak RSS of the process so far {:.0} MB",
        peak_rss_mb().unwrap_or(f64::NAN)
    );
    if let Some(g) = &gpu {
        let cpu = camera_observed(&fine, &occupied, &cams, options).unwrap();
        let run = || g.observed(&fine, &occupied, &cams, options).unwrap();
        assert!(run() == cpu, "the GPU pass differs on the fine grid");
        let (med, min) = median_ms(3, || {
            run();
        });
        println!(
            "camera_visibility 6 x 1600x900 rays, street on 1600x1600x64, GPU pass on {}: median {med:.1} ms (min {min:.1}, 3 runs), identical to the CPU pass",
            g.adapter().name
        );
    }
}
