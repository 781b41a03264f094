//! The GPU camera-visibility pass gives, voxel for voxel, the CPU pass's observed set: on the
//! bundled keyframe's six cameras over its generated label, on lens cameras, on rays that run
//! along voxel faces and axes, on cameras outside the grid, and on the Occ3D-Waymo fine grid.
//! Where no adapter runs f64 shaders the tests skip with the reason, unless
//! `OCC3D_REQUIRE_GPU_F64` is set (CI sets it: lavapipe runs them).

use std::sync::{Mutex, MutexGuard, OnceLock};

use glam::{DMat3, DQuat, DVec3};
use occ3d_core::datasets::nuscenes::NuScenes;
use occ3d_core::geometry::{PinholeCamera, Pose};
use occ3d_core::io::load_label;
use occ3d_core::rng::Rng;
use occ3d_core::visibility::{CameraCaster, CameraVisibilityOptions, camera_observed};
use occ3d_core::{Dense3, GridSpec};
use occ3d_render::GpuCameraCaster;

/// The one pass all tests share (one device), or why there is none.
fn caster() -> Option<MutexGuard<'static, GpuCameraCaster>> {
    static CASTER: OnceLock<Result<Mutex<GpuCameraCaster>, String>> = OnceLock::new();
    match CASTER.get_or_init(|| {
        GpuCameraCaster::new()
            .map(Mutex::new)
            .map_err(|e| e.to_string())
    }) {
        Ok(c) => Some(c.lock().unwrap_or_else(|e| e.into_inner())),
        Err(why) if std::env::var_os("OCC3D_REQUIRE_GPU_F64").is_some() => {
            panic!("OCC3D_REQUIRE_GPU_F64 is set but the GPU pass cannot run: {why}")
        }
        Err(why) => {
            eprintln!("skipping: the GPU camera pass cannot run here: {why}");
            None
        }
    }
}

/// Asserts that the GPU and the CPU observe the same voxels, and returns how many.
fn same_as_cpu(
    gpu: &GpuCameraCaster,
    grid: &GridSpec,
    occupied: &Dense3<u8>,
    cameras: &[PinholeCamera],
    stride: u32,
) -> usize {
    let options = CameraVisibilityOptions {
        pixel_stride: stride,
    };
    let cpu = camera_observed(grid, occupied, cameras, options).unwrap();
    let on_gpu = gpu.observed(grid, occupied, cameras, options).unwrap();
    let differ: Vec<usize> = (0..grid.len())
        .filter(|&f| cpu.as_slice()[f] != on_gpu.as_slice()[f])
        .take(5)
        .collect();
    assert!(
        differ.is_empty(),
        "GPU and CPU differ at voxels {differ:?} (stride {stride}, {} cameras)",
        cameras.len()
    );
    cpu.count_nonzero()
}

fn camera(name: &str, (w, h): (u32, u32), look: DMat3, at: DVec3) -> PinholeCamera {
    PinholeCamera {
        name: name.into(),
        width: w,
        height: h,
        intrinsics: [
            [w as f64 * 0.8, 0.0, w as f64 / 2.0],
            [0.0, w as f64 * 0.8, h as f64 / 2.0],
            [0.0, 0.0, 1.0],
        ],
        cam_to_ego: Pose {
            rotation: DQuat::from_mat3(&look),
            translation: at,
        },
        lens: None,
    }
}

/// Camera axes (right, down, forward) looking along ego +x.
fn looking_forward() -> DMat3 {
    DMat3::from_cols(DVec3::NEG_Y, DVec3::NEG_Z, DVec3::X)
}

#[test]
fn the_bundled_keyframes_cameras_see_on_the_gpu_what_they_see_on_the_cpu() {
    let Some(gpu) = caster() else { return };
    let sample = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sample-scenes");
    let ds = NuScenes::open(sample.join("synth-0001"), None).unwrap();
    let seq = ds.sequence("synth-0001").unwrap();
    let k = &seq.keyframes[1];
    let cameras: Vec<PinholeCamera> = k
        .cameras
        .iter()
        .map(|c| seq.camera_in_keyframe(k, c))
        .collect();
    let label = load_label(sample.join(format!(
        "synth-0001-occ3d/gts/synth-0001/{}/labels.npz",
        k.token
    )))
    .unwrap();
    let free = label.taxonomy().free_id();
    let occupied = label.semantics.map(|s| u8::from(s != free));
    for stride in [1, 3] {
        let seen = same_as_cpu(&gpu, &label.grid, &occupied, &cameras, stride);
        assert!(seen > 50_000, "{seen} voxels seen at stride {stride}");
    }
    // The same rig with a Waymo-like lens on every camera.
    let lensed: Vec<PinholeCamera> = cameras
        .iter()
        .map(|c| PinholeCamera {
            lens: crate::common::waymo_like_lens(),
            ..c.clone()
        })
        .collect();
    same_as_cpu(&gpu, &label.grid, &occupied, &lensed, 2);
}

/// Rays that tie: a camera centred on a voxel corner whose central rows and columns run exactly
/// along voxel faces and along the axes (direction components of exactly zero), cameras looking
/// straight down and up, one outside the grid looking in, one outside looking away, over
/// occupancy that is random and over an empty grid (rays that cross the whole grid).
#[test]
fn rays_along_faces_and_axes_and_from_outside_the_grid_agree() {
    let Some(gpu) = caster() else { return };
    let grid = GridSpec::OCC3D_NUSCENES;
    // A voxel corner of the 0.4 m grid, and odd image sizes so a pixel centre is on the axis.
    let corner = DVec3::new(0.0, 0.0, 1.4);
    let down = DMat3::from_cols(DVec3::NEG_Y, DVec3::NEG_X, DVec3::NEG_Z);
    let up = DMat3::from_cols(DVec3::NEG_Y, DVec3::X, DVec3::Z);
    let backwards = DMat3::from_cols(DVec3::Y, DVec3::NEG_Z, DVec3::NEG_X);
    let cameras = [
        camera("corner", (161, 91), looking_forward(), corner),
        camera("down", (121, 121), down, corner),
        camera("up", (81, 81), up, DVec3::new(0.2, 0.2, 0.2)),
        camera(
            "backwards",
            (161, 91),
            backwards,
            DVec3::new(0.1, -0.3, 1.0),
        ),
        camera(
            "outside-in",
            (128, 72),
            looking_forward(),
            DVec3::new(-60.0, 3.0, 2.0),
        ),
        camera(
            "outside-away",
            (64, 36),
            backwards,
            DVec3::new(-60.0, 3.0, 2.0),
        ),
    ];
    let mut rng = Rng::new(5);
    let random = Dense3::from_vec(
        grid.dims,
        (0..grid.len())
            .map(|_| u8::from(rng.f64() < 0.004))
            .collect(),
    )
    .unwrap();
    let empty = Dense3::filled(grid.dims, 0u8);
    for occupied in [&random, &empty] {
        let seen = same_as_cpu(&gpu, &grid, occupied, &cameras, 1);
        assert!(seen > 10_000, "{seen}");
    }
    // The camera outside looking away sees nothing, on either pass.
    assert_eq!(same_as_cpu(&gpu, &grid, &empty, &cameras[5..], 1), 0);
}

#[test]
fn the_occ3d_waymo_fine_grid_agrees() {
    let Some(gpu) = caster() else { return };
    let grid = GridSpec::OCC3D_WAYMO_FINE;
    let mut rng = Rng::new(9);
    let occupied = Dense3::from_vec(
        grid.dims,
        (0..grid.len())
            .map(|f| u8::from(f % 64 < 2 || rng.f64() < 0.0005))
            .collect(),
    )
    .unwrap();
    let side = DMat3::from_cols(DVec3::X, DVec3::NEG_Z, DVec3::Y);
    let cameras = [
        camera(
            "front",
            (320, 200),
            looking_forward(),
            DVec3::new(1.5, 0.05, 2.1),
        ),
        camera("left", (240, 160), side, DVec3::new(0.5, 1.0, 2.1)),
    ];
    let seen = same_as_cpu(&gpu, &grid, &occupied, &cameras, 1);
    assert!(seen > 100_000, "{seen}");
}

/// `generate --gpu` writes the bundled labels byte for byte, and `visibility --gpu` the same
/// file as the CPU pass.
#[test]
fn the_gpu_flag_writes_the_cpus_files() {
    if caster().is_none() {
        return;
    }
    let sample = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sample-scenes");
    let bundled = sample.join("synth-0001-occ3d");
    let dir = crate::common::temp_dir("gpu-flag");
    let arg = |p: &std::path::Path| p.to_str().unwrap().to_string();
    let out = dir.path().join("gen");
    let text = crate::common::studio_ok(&[
        "generate",
        &arg(&sample.join("synth-0001")),
        "--out",
        &arg(&out),
        "--gpu",
    ]);
    assert!(text.contains("wrote 4 keyframes"), "{text}");
    let labels: Vec<_> = crate::common::files_under(&bundled)
        .into_iter()
        .filter(|(p, _)| p.ends_with("labels.npz"))
        .collect();
    assert_eq!(labels.len(), 4);
    for (rel, want) in &labels {
        let got = std::fs::read(out.join(rel)).unwrap();
        assert!(
            &got == want,
            "{} differs from the bundled label",
            rel.display()
        );
    }
    let (rel, _) = &labels[1];
    let token = rel.parent().unwrap().file_name().unwrap().to_str().unwrap();
    let visibility = |name: &str, gpu: bool| {
        let path = dir.path().join(name);
        let mut args = vec![
            "visibility".to_string(),
            arg(&bundled.join(rel)),
            "--scene-root".into(),
            arg(&sample.join("synth-0001")),
            "--token".into(),
            token.into(),
            "--out".into(),
            arg(&path),
        ];
        if gpu {
            args.push("--gpu".into());
        }
        crate::common::studio_ok(&args.iter().map(String::as_str).collect::<Vec<_>>());
        std::fs::read(path).unwrap()
    };
    assert!(visibility("cpu.npz", false) == visibility("gpu.npz", true));
}
