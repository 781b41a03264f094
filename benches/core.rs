//! Benchmarks of the core library (issue targets in brackets):
//! - LiDAR visibility, 2,000,000 aggregated 32-beam points into 200x200x16 at 0.4 m [<= 100 ms],
//!   and into the Waymo fine grid 1600x1600x64 at 0.1/0.2 m;
//! - camera visibility, 6 cameras at 1600x900, every pixel, 200x200x16 [<= 0.4 s], on the CPU
//!   and, where an adapter runs f64 shaders, the GPU pass, and on the Waymo fine grid;
//! - evaluation of 1000 compressed frames against a straightforward numpy implementation run on
//!   the same files in the same invocation [>= 10x its frames per second].
//!
//! - generating the bundled sample scene [<= 60 s], and loading one keyframe with its +-10 sweeps
//!   through the nuScenes reader.
//!
//! - rendering on the adapter wgpu finds (WGPU_BACKEND selects it): the real 200x200x16 frame at
//!   1280x720 [<= 40 ms a frame after upload, upload <= 20 ms] and a dense synthetic
//!   1600x1600x64 grid [<= 400 ms a frame on the CPU adapter], with upload time and GPU memory.
//!
//! - the label generation pipeline on one nuScenes-like keyframe (+-10 sweeps at 20 Hz of about
//!   31,500 points, all instances, 6 cameras at 800x450, 200x200x16) end to end [<= 3 s], with
//!   per-stage times.
//!
//! - editing: applying and undoing a 100k-voxel edit [<= 30 ms each], saving a 200x200x16
//!   label atomically [<= 100 ms];
//! - the inspector's data side: opening the bundled generated root and loading one frame (label,
//!   truth, 6 camera images and masks, thumbnails), the work behind a frame switch.
//!
//! - scale: the inspector's work on a 1600x1600x64 label (open and load, display codes, upload,
//!   orbit frames, a 100,000-voxel brush edit to the screen [<= 50 ms], peak RSS [<= 4x the
//!   decoded arrays]).
//!
//! `cargo bench --bench core [-- lidar|camera|eval|scene|render|pipeline|edit|inspector|scale]`. Medians of repeated runs are
//! printed.

mod reference_visibility;

use rayon::prelude::*;

use std::path::Path;
use std::time::Instant;

use glam::{DMat3, DVec3, Vec3};
use occ3d_core::datasets::nuscenes::NuScenes;
use occ3d_core::edit::{EditCommand, EditSession};
use occ3d_core::eval::{EvalOptions, MaskKind, evaluate};
use occ3d_core::geometry::PinholeCamera;
use occ3d_core::inspect::Source;
use occ3d_core::io::npy::{DType, NpyArray};
use occ3d_core::io::npz::write_npz;
use occ3d_core::io::{load_label, save_label};
use occ3d_core::pipeline::{PipelineConfig, Timings, generate_keyframe, prepare};
use occ3d_core::rng::Rng;
use occ3d_core::taxonomy::OCC3D_NUSCENES;
use occ3d_core::visibility::{
    CameraCaster, CameraVisibilityOptions, CpuCameraCaster, LidarRays, camera_observed,
    lidar_visibility,
};
use occ3d_core::{Dense3, GridSpec, OccLabel};
use occ3d_render::GpuCameraCaster;
use occ3d_synth::{SynthConfig, generate};

fn median_ms(runs: usize, mut f: impl FnMut()) -> (f64, f64) {
    let mut t: Vec<f64> = (0..runs)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    t.sort_by(f64::total_cmp);
    (t[t.len() / 2], t[0])
}

/// Medians and minima of `variants`, run in turn round after round so that the machine's drift
/// falls on all of them alike.
fn interleaved_ms(runs: usize, variants: &mut [&mut dyn FnMut()]) -> Vec<(f64, f64)> {
    let mut times = vec![Vec::with_capacity(runs); variants.len()];
    for _ in 0..runs {
        for (v, f) in variants.iter_mut().enumerate() {
            let s = Instant::now();
            f();
            times[v].push(s.elapsed().as_secs_f64() * 1e3);
        }
    }
    times
        .into_iter()
        .map(|mut t| {
            t.sort_by(f64::total_cmp);
            (t[t.len() / 2], t[0])
        })
        .collect()
}

/// Axis-aligned boxes of a simple street: buildings on both sides, parked cars, a ground plane.
struct Street {
    boxes: Vec<(DVec3, DVec3, u8)>,
}

impl Street {
    fn new(seed: u64) -> Street {
        let mut r = Rng::new(seed);
        let mut boxes = Vec::new();
        let mut x = -90.0;
        while x < 90.0 {
            let w = r.range(8.0, 20.0);
            for side in [-1.0, 1.0] {
                let y0 = side * r.range(12.0, 16.0);
                let h = r.range(4.0, 15.0);
                let (lo, hi) = if side > 0.0 {
                    (y0, y0 + 10.0)
                } else {
                    (y0 - 10.0, y0)
                };
                boxes.push((DVec3::new(x, lo, 0.0), DVec3::new(x + w - 1.0, hi, h), 15));
                if r.f64() < 0.6 {
                    let cy = side * r.range(4.5, 6.0);
                    boxes.push((
                        DVec3::new(x + 1.0, cy - 0.9, 0.0),
                        DVec3::new(x + 5.5, cy + 0.9, 1.6),
                        4,
                    ));
                }
            }
            x += w;
        }
        Street { boxes }
    }

    /// Distance along unit `d` from `o` to the first surface and its class.
    fn hit(&self, o: DVec3, d: DVec3) -> Option<(f64, u8)> {
        let mut best = (d.z < 0.0).then(|| (-o.z / d.z, 11u8));
        for (lo, hi, class) in &self.boxes {
            let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
            for k in 0..3 {
                let (a, b) = ((lo[k] - o[k]) / d[k], (hi[k] - o[k]) / d[k]);
                t0 = t0.max(a.min(b));
                t1 = t1.min(a.max(b));
            }
            if t0 <= t1 && best.is_none_or(|(t, _)| t0 < t) {
                best = Some((t0, *class));
            }
        }
        best.filter(|(t, _)| *t < 100.0)
    }
}

/// `n` points of 32-beam sweeps (+10 to -30 degrees) taken along a 40 m drive, in the ego frame
/// of the middle sweep, each with its sensor origin.
fn aggregated_cloud(n: usize) -> (Vec<Vec3>, Vec<Vec3>, Vec<u8>) {
    let street = Street::new(1);
    let mut r = Rng::new(2);
    let (mut points, mut origins, mut labels) = (Vec::new(), Vec::new(), Vec::new());
    let mut sweep = 0;
    while points.len() < n {
        let origin = DVec3::new(-20.0 + (sweep % 80) as f64 * 0.5, 0.0, 1.84);
        for beam in 0..32 {
            let el = (10.0 - 40.0 * beam as f64 / 31.0).to_radians();
            let mut az = r.range(0.0, 0.4);
            while az < 360.0 && points.len() < n {
                let a = az.to_radians();
                let d = DVec3::new(el.cos() * a.cos(), el.cos() * a.sin(), el.sin());
                if let Some((t, class)) = street.hit(origin, d)
                    && r.f64() > 0.05
                {
                    let p = origin + d * (t + r.normal() * 0.02);
                    points.push(p.as_vec3());
                    origins.push(origin.as_vec3());
                    labels.push(class);
                }
                az += 0.4;
            }
        }
        sweep += 1;
    }
    (points, origins, labels)
}

/// Runs `f` in a pool of `threads` threads.
fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool")
        .install(f)
}

/// Prints one variant's medians against the reference run in the same invocation.
fn report_variants(what: &str, runs: usize, variants: &[(&str, (f64, f64))]) {
    let reference = variants[0].1.0;
    for (name, (med, min)) in variants {
        println!(
            "{what} {name}: median {med:.1} ms (min {min:.1}, {runs} runs), {:.2}x the reference",
            reference / med
        );
    }
}

fn bench_lidar() {
    let (points, origins, labels) = aggregated_cloud(2_000_000);
    let rays = LidarRays {
        points: &points,
        origins: &origins,
        labels: &labels,
    };
    let cores = rayon::current_num_threads();
    for (name, grid, runs) in [
        ("200x200x16 @ 0.4 m", GridSpec::OCC3D_NUSCENES, 7),
        ("1600x1600x64 @ 0.1/0.2 m", GridSpec::OCC3D_WAYMO_FINE, 3),
    ] {
        let free = OCC3D_NUSCENES.free_id();
        let current =
            || lidar_visibility(&grid, &OCC3D_NUSCENES, rays, Default::default()).unwrap();
        let got = current();
        let want = reference_visibility::lidar(&grid, free, &points, &origins, &labels);
        assert!(
            got.state.as_slice() == want.0 && got.label.as_slice() == want.1,
            "lidar_visibility differs from the reference on {name}"
        );
        let occupied = got.state.as_slice().iter().filter(|&&s| s == 2).count();
        drop((got, want));
        // Before the reference has run: its per-thread byte maps would set the peak.
        if let Some(mb) = peak_rss_mb() {
            println!("lidar_visibility {name}: peak RSS of the process so far {mb:.0} MB");
        }
        let times = interleaved_ms(
            runs,
            &mut [
                &mut || {
                    reference_visibility::lidar(&grid, free, &points, &origins, &labels);
                },
                &mut || {
                    current();
                },
                &mut || {
                    in_pool(1, current);
                },
            ],
        );
        let (reference, now, sequential) = (times[0], times[1], times[2]);
        let what = format!(
            "lidar_visibility {name}, {} points, {occupied} occupied voxels, identical to the reference:",
            points.len()
        );
        report_variants(
            &what,
            runs,
            &[
                ("reference (before the speed-ups)", reference),
                (&format!("current, {cores} threads"), now),
                ("current, 1 thread", sequential),
            ],
        );
    }
}

/// The six nuScenes cameras (yaw 0, -55, 55, -110, 110, 180 degrees) at 1600x900.
fn nuscenes_cameras() -> Vec<PinholeCamera> {
    let names = [
        "CAM_FRONT",
        "CAM_FRONT_RIGHT",
        "CAM_FRONT_LEFT",
        "CAM_BACK_RIGHT",
        "CAM_BACK_LEFT",
        "CAM_BACK",
    ];
    let yaws = [0.0f64, -55.0, 55.0, -110.0, 110.0, 180.0];
    names
        .iter()
        .zip(yaws)
        .map(|(name, yaw)| {
            let at = DMat3::from_rotation_z(yaw.to_radians()) * DVec3::new(1.0, 0.0, 0.0);
            let position = DVec3::new(1.0, 0.0, 1.6) + at * 0.5;
            PinholeCamera::level(name, [1600, 900], position, yaw, 1266.0)
        })
        .collect()
}

fn bench_camera(sample: &Path) {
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

/// A frame derived from the real one: rolled in x/y, optionally mirrored, so that the content
/// and its compressibility stay realistic.
fn derived(label: &OccLabel, f: usize) -> OccLabel {
    let (dx, dy, flip) = (f % 37, (f * 7) % 41, f % 2 == 1);
    let shift = |a: &Dense3<u8>| {
        let mut out = a.clone();
        for i in 0..200 {
            for j in 0..200 {
                let sj = if flip { 199 - j } else { j };
                for k in 0..16 {
                    out.set([i, j, k], a.get([(i + dx) % 200, (sj + dy) % 200, k]));
                }
            }
        }
        out
    };
    OccLabel {
        semantics: shift(&label.semantics),
        mask_lidar: shift(&label.mask_lidar),
        mask_camera: shift(&label.mask_camera),
        ..label.clone()
    }
}

/// A plausible prediction: the truth with voxels blurred along x and a share relabelled.
fn prediction(truth: &Dense3<u8>, seed: u64) -> Dense3<u8> {
    let mut r = Rng::new(seed);
    let mut out = truth.clone();
    for i in 1..200 {
        for j in 0..200 {
            for k in 0..16 {
                if r.f64() < 0.1 {
                    out.set([i, j, k], truth.get([i - 1, j, k]));
                }
            }
        }
    }
    out
}

fn bench_eval(sample: &Path) {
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
    let opts = EvalOptions {
        mask: MaskKind::Camera,
        allow_missing: false,
        ray_iou: None,
    };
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

fn walk_size(dir: &Path) -> u64 {
    std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| {
            let p = e.path();
            if p.is_dir() {
                walk_size(&p)
            } else {
                p.metadata().map(|m| m.len()).unwrap_or(0)
            }
        })
        .sum()
}

/// A Waymo frame at the dataset's sizes: the top LiDAR's 64 x 2650 range image with per-pixel
/// poses and four 200 x 600 side LiDARs, both returns each, about 70% of pixels returning;
/// decoded from its bytes and every range image turned into vehicle-frame points.
fn bench_waymo_frame() {
    use occ3d_core::datasets::waymo::proto::{
        Context, Frame, Laser, LaserCalibration, RangeImage, Transform,
    };
    use occ3d_core::datasets::waymo::range_image::{
        decode_matrix, encode_matrix, range_image_returns,
    };
    use prost::Message;
    let mut r = Rng::new(9);
    let identity = Transform {
        transform: glam::DMat4::IDENTITY.to_cols_array().to_vec(),
    };
    let mut lasers = Vec::new();
    let mut calibrations = Vec::new();
    for (name, h, w) in [
        (1, 64, 2650),
        (2, 200, 600),
        (3, 200, 600),
        (4, 200, 600),
        (5, 200, 600),
    ] {
        let image = |r: &mut Rng| {
            let data: Vec<f32> = (0..h * w)
                .flat_map(|_| {
                    let range = if r.f64() < 0.7 {
                        r.range(1.0, 75.0) as f32
                    } else {
                        -1.0
                    };
                    [range, r.f64() as f32, 0.0, 0.0]
                })
                .collect();
            let poses: Vec<f32> = (0..h * w)
                .flat_map(|i| [0.0, 0.0, i as f32 * 1e-6, 10.0, 5.0, 0.0])
                .collect();
            RangeImage {
                range_image_compressed: Some(encode_matrix([h, w, 4], &data).into()),
                range_image_pose_compressed: (name == 1)
                    .then(|| encode_matrix([h, w, 6], &poses).into()),
                ..RangeImage::default()
            }
        };
        lasers.push(Laser {
            name: Some(name),
            ri_return1: Some(image(&mut r)),
            ri_return2: Some(image(&mut r)),
        });
        calibrations.push(LaserCalibration {
            name: Some(name),
            beam_inclinations: Vec::new(),
            beam_inclination_min: Some(-0.3),
            beam_inclination_max: Some(0.05),
            extrinsic: Some(identity.clone()),
        });
    }
    let frame = Frame {
        context: Some(Context {
            name: Some("bench".into()),
            camera_calibrations: Vec::new(),
            laser_calibrations: calibrations,
        }),
        timestamp_micros: Some(0),
        pose: Some(identity.clone()),
        images: Vec::new(),
        lasers,
        laser_labels: Vec::new(),
    };
    let bytes = frame.encode_to_vec();
    let frame_pose = glam::DMat4::IDENTITY;
    let mut points = 0;
    let (med, min) = median_ms(7, || {
        let frame = Frame::decode(bytes.as_slice()).unwrap();
        let cals = frame.context.as_ref().unwrap().laser_calibrations.clone();
        let returns: Vec<usize> = frame
            .lasers
            .par_iter()
            .flat_map(|l| {
                [
                    l.ri_return1.as_ref().unwrap(),
                    l.ri_return2.as_ref().unwrap(),
                ]
                .map(|ri| (l, ri))
            })
            .map(|(l, ri)| {
                let cal = cals.iter().find(|c| c.name == l.name).unwrap();
                let poses = l
                    .ri_return1
                    .as_ref()
                    .unwrap()
                    .range_image_pose_compressed
                    .as_ref();
                let motion = poses.map(|p| (decode_matrix(p, 6, "poses").unwrap(), frame_pose));
                let motion = motion.as_ref().map(|(m, f)| (m, *f));
                range_image_returns(cal, ri, motion).unwrap().points.len()
            })
            .collect();
        points = returns.iter().sum();
    });
    println!(
        "waymo frame: decode {:.1} MB of protobuf and all 10 range images (5 LiDARs x 2 returns) into {points} points: median {med:.1} ms (min {min:.1}, 7 runs)",
        bytes.len() as f64 / 1e6
    );
}

fn bench_scene() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench-scene");
    let bundled = SynthConfig {
        seed: 1,
        seconds: 1.5,
        lidar_hz: 10,
        ..SynthConfig::default()
    };
    let (gen_ms, _) = median_ms(3, || {
        generate(&bundled, &dir.join("bundled")).unwrap();
    });
    println!(
        "synth bundled sample scene (1.5 s, 10 Hz, 6 cameras 800x450): median {gen_ms:.0} ms (3 runs)"
    );
    // A nuScenes-rate scene: 2 s at 20 Hz, the middle keyframe has +-10 sweeps.
    let root = dir.join("nuscenes-rate");
    generate(
        &SynthConfig {
            seed: 2,
            seconds: 2.0,
            ..SynthConfig::default()
        },
        &root,
    )
    .unwrap();
    let mut loaded = 0;
    let (load_ms, min) = median_ms(7, || {
        let ds = NuScenes::open(&root, None).unwrap();
        let seq = ds.sequence(ds.scene_names()[0]).unwrap();
        let kf = &seq.keyframes[seq.keyframes.len() / 2];
        loaded = 0;
        for s in &seq.sweeps[kf.lidar - 10..=kf.lidar + 10] {
            let points = s.load_points().unwrap();
            if let Some(labels) = s.load_lidarseg(points.len()).unwrap() {
                assert_eq!(labels.len(), points.len());
            }
            loaded += points.len();
        }
    });
    println!(
        "reader: open tables + sequence + keyframe with +-10 sweeps ({loaded} points): median {load_ms:.1} ms (min {min:.1}, 7 runs)"
    );
}

/// Display codes of a dense street-like grid: ground everywhere, blocks of buildings and cars
/// (as many per square metre as on the 1600 grid).
fn street_codes(grid: &GridSpec) -> Dense3<u8> {
    let mut codes = Dense3::filled(grid.dims, 0u8);
    let mut r = Rng::new(5);
    let [nx, ny, nz] = grid.dims;
    let c = codes.as_mut_slice();
    for col in c.chunks_mut(nz) {
        col[..4].fill(14);
    }
    let blocks = 1500 * (nx * ny) / (1600 * 1600);
    for _ in 0..blocks {
        let (x0, y0) = (
            r.below(nx as u64 - 80) as usize,
            r.below(ny as u64 - 80) as usize,
        );
        let (w, d, h) = (
            20 + r.below(60) as usize,
            20 + r.below(60) as usize,
            8 + r.below(56) as usize,
        );
        let code = [2u8, 11, 12][r.below(3) as usize];
        for i in x0..x0 + w {
            for j in y0..y0 + d {
                let col = (i * ny + j) * nz;
                c[col + 4..col + (4 + h).min(nz)].fill(code);
            }
        }
    }
    codes
}

fn bench_render(sample: &Path) {
    use occ3d_render::{Frame, Gpu, LayerOptions, View, VoxelRenderer, display_codes, palette};
    let gpu = match Gpu::headless() {
        Ok(g) => g,
        Err(e) => {
            println!("render: skipped, {e}");
            return;
        }
    };
    println!("render adapter: {} ({:?})", gpu.info.name, gpu.info.backend);
    let mut renderer = VoxelRenderer::new(&gpu);
    let view = View::official_orbit();
    let real = load_label(sample).unwrap();
    let huge =
        GridSpec::from_range([-160.0, -160.0, -10.0, 160.0, 160.0, 15.6], [0.1, 0.1, 0.2]).unwrap();
    let cases = [
        (
            "real 200x200x16",
            real.grid,
            display_codes(&real, &LayerOptions::default()),
            9,
        ),
        (
            "dense synthetic 1600x1600x64",
            GridSpec::OCC3D_WAYMO_FINE,
            street_codes(&GridSpec::OCC3D_WAYMO_FINE),
            3,
        ),
        (
            "dense synthetic 3200x3200x128",
            huge,
            street_codes(&huge),
            1,
        ),
    ];
    for (name, grid, codes, runs) in cases {
        let mut stats = None;
        let (upload, _) = median_ms(runs, || {
            stats = Some(
                renderer
                    .upload(&gpu, &grid, &codes, &palette(&real))
                    .unwrap(),
            );
            gpu.device
                .poll(wgpu::PollType::Wait {
                    submission_index: None,
                    timeout: None,
                })
                .unwrap();
        });
        let stats = stats.unwrap();
        let frame = Frame {
            view: &view,
            width: 1280,
            height: 720,
            background: [255; 4],
            ego: true,
            overlay: None,
            ids: false,
        };
        renderer.render(&gpu, &frame).unwrap();
        let sky = View::Orbit {
            target: DVec3::new(0.0, 0.0, 500.0),
            yaw_deg: 0.0,
            pitch_deg: -10.0,
            distance: 10.0,
            fov_y_deg: 50.0,
        };
        let sky_frame = Frame {
            view: &sky,
            ..frame.clone()
        };
        let (empty, _) = median_ms(runs, || {
            let s = renderer.draw(&gpu, &sky_frame).unwrap();
            renderer.wait(&gpu, s).unwrap();
        });
        println!("  (a frame whose rays all miss the grid: {empty:.1} ms)");
        let (draw, min) = median_ms(runs, || {
            let s = renderer.draw(&gpu, &frame).unwrap();
            renderer.wait(&gpu, s).unwrap();
        });
        let (with_readback, _) = median_ms(runs, || {
            renderer.render(&gpu, &frame).unwrap();
        });
        println!(
            "render {name}: upload median {upload:.1} ms ({} bricks, {:.1} MB GPU textures); frame 1280x720 median {draw:.1} ms (min {min:.1}), with readback {with_readback:.1} ms ({runs} runs)",
            stats.bricks,
            stats.gpu_bytes as f64 / 1e6
        );
    }
}

fn bench_pipeline() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench-pipeline");
    if !root.join("synth-report.json").is_file() {
        let config = SynthConfig {
            seed: 2,
            seconds: 2.0,
            ..SynthConfig::default()
        };
        generate(&config, &root).unwrap();
    }
    let ds = NuScenes::open(&root, None).unwrap();
    let seq = ds.sequence(ds.scene_names()[0]).unwrap();
    let kf = seq.keyframes.len() / 2;
    // The baseline: the pipeline without sweep registration and without the refinement's point
    // evidence, as it was before both existed.
    let mut baseline = PipelineConfig::default();
    baseline.register.enabled = false;
    baseline.refine.keep_measured = false;
    baseline.refine.keep_min_sweeps = 0;
    baseline.refine.ray_must_meet_points = false;
    let run = |config: &PipelineConfig| {
        let timings = Timings::default();
        let prep = prepare(&seq, config, &timings).unwrap();
        let r = generate_keyframe(&prep, kf, config, &timings, &CpuCameraCaster).unwrap();
        (r.stats.points, timings)
    };
    let mut last = Vec::new();
    let mut medians = Vec::new();
    for (name, config) in [
        ("default", PipelineConfig::default()),
        ("baseline", baseline),
    ] {
        let mut stages = Timings::default();
        let mut points = 0;
        let (ms, min) = median_ms(5, || (points, stages) = run(&config));
        println!(
            "pipeline ({name}): one keyframe end to end ({} sweeps loaded and split, {points} points aggregated, 6 cameras 800x450): median {ms:.0} ms (min {min:.0}, 5 runs)",
            seq.sweeps.len()
        );
        medians.push(ms);
        last.push((name, stages));
    }
    println!(
        "pipeline: default / baseline = {:.2}; stages of the last runs (ms):",
        medians[0] / medians[1]
    );
    for (name, stages) in last {
        for (stage, secs, _) in stages.entries() {
            println!("  {name:<9} {stage:<22} {:>7.1}", secs * 1e3);
        }
    }
}

fn bench_edit(sample: &Path) {
    let label = load_label(sample).unwrap();
    let mut edited = label.clone();
    let mut session = EditSession::new();
    let n = label.grid.len() as u32;
    let voxels: Vec<u32> = (0..100_000u32).map(|i| (i * 6 + 1) % n).collect();
    let (mut apply, mut undo) = (Vec::new(), Vec::new());
    for round in 0..9 {
        let cmd = EditCommand::SetClass {
            voxels: voxels.clone(),
            class: (round % 16) as u8,
        };
        let t = Instant::now();
        session.apply(&mut edited, "bench", cmd).unwrap();
        apply.push(t.elapsed().as_secs_f64() * 1e3);
        let t = Instant::now();
        session.undo(&mut edited);
        undo.push(t.elapsed().as_secs_f64() * 1e3);
    }
    apply.sort_by(f64::total_cmp);
    undo.sort_by(f64::total_cmp);
    println!(
        "edit: set class on 100,000 voxels: apply median {:.1} ms, undo median {:.1} ms (9 runs)",
        apply[4], undo[4]
    );
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench-edit");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("labels.npz");
    let (ms, min) = median_ms(9, || save_label(&path, &label).unwrap());
    println!(
        "edit: save 200x200x16 label (temp file, fsync, rename): median {ms:.1} ms (min {min:.1}, 9 runs)"
    );
}

fn bench_inspector() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join(occ3d_inspector::BUNDLED_SAMPLE);
    let (open_ms, min) = median_ms(5, || {
        Source::open(&root).unwrap();
    });
    println!(
        "inspector: open the bundled generated root: median {open_ms:.1} ms (min {min:.1}, 5 runs)"
    );
    let source = Source::open(&root).unwrap();
    let (ms, min) = median_ms(9, || {
        source.load(1).unwrap();
    });
    println!(
        "inspector: load one frame (label, truth, 6 images + masks + thumbnails): median {ms:.1} ms (min {min:.1}, 9 runs)"
    );
}

/// Peak resident memory of this process so far, MB (Linux `VmHWM`).
fn peak_rss_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// The inspector's work on an Occ3D-Waymo fine label (1600x1600x64, 164 M voxels): open and
/// load (what a frame switch costs before drawing), display codes, upload, orbit frames, and a
/// 100,000-voxel brush edit from the session to the screen (delta, statistics, codes, bricks).
fn bench_scale() {
    use occ3d_core::edit::brush::BrushShape;
    use occ3d_core::inspect::stats::FrameStats;
    use occ3d_core::label::Flavour;
    use occ3d_render::update_display_codes;
    use occ3d_render::{Frame, Gpu, LayerOptions, View, VoxelRenderer, display_codes, palette};
    let grid = GridSpec::OCC3D_WAYMO_FINE;
    let street = street_codes(&grid);
    let mut label = OccLabel::empty(grid, Flavour::Waymo);
    // Street codes to Waymo classes: ground -> road, blocks -> vehicle, building, vegetation.
    let class_of = |c: u8| match c {
        14 => Some(13u8),
        2 => Some(1),
        11 => Some(10),
        12 => Some(11),
        _ => None,
    };
    let nz = grid.dims[2];
    for (i, &c) in street.as_slice().iter().enumerate() {
        if let Some(class) = class_of(c) {
            label.semantics.as_mut_slice()[i] = class;
        }
        // Observed: the occupied voxels and the air of the lower half.
        let observed = u8::from(class_of(c).is_some() || i % nz < nz / 2);
        label.mask_lidar.as_mut_slice()[i] = observed;
        label.mask_camera.as_mut_slice()[i] = observed;
    }
    let arrays_mb = 3.0 * grid.len() as f64 / 1e6;
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench-scale");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("labels.npz");
    let (save, _) = median_ms(1, || save_label(&path, &label).unwrap());
    drop(label);
    println!(
        "scale: 1600x1600x64 label, {arrays_mb:.0} MB of arrays decoded, saved in {save:.0} ms ({:.0} MB file)",
        std::fs::metadata(&path).unwrap().len() as f64 / 1e6
    );
    let (decode, _) = median_ms(3, || {
        occ3d_core::io::load_label(&path).unwrap();
    });
    let l = occ3d_core::io::load_label(&path).unwrap();
    let (stats_ms, _) = median_ms(3, || {
        FrameStats::of(&l);
    });
    drop(l);
    println!("scale: of which decode {decode:.0} ms, statistics {stats_ms:.0} ms (3 runs each)");
    let mut frame = None;
    let (load, min) = median_ms(3, || {
        frame = None;
        frame = Some(Source::open(&path).unwrap().load(0).unwrap());
    });
    println!("scale: open + load (decode, statistics): median {load:.0} ms (min {min:.0}, 3 runs)");
    let mut frame = frame.unwrap();
    let options = LayerOptions::default();
    let mut codes = None;
    let (codes_ms, _) = median_ms(3, || codes = Some(display_codes(&frame.label, &options)));
    let mut codes = codes.unwrap();
    println!("scale: display codes of the whole grid: median {codes_ms:.0} ms (3 runs)");
    let gpu = Gpu::headless().ok();
    let mut renderer = gpu.as_ref().map(VoxelRenderer::new);
    let view = View::official_orbit();
    fn frame_of(view: &View) -> Frame<'_> {
        Frame {
            view,
            width: 1280,
            height: 720,
            background: [255; 4],
            ego: true,
            overlay: None,
            ids: false,
        }
    }
    if let (Some(gpu), Some(r)) = (&gpu, &mut renderer) {
        let (upload, _) = median_ms(3, || {
            r.upload(gpu, &grid, &codes, &palette(&frame.label))
                .unwrap();
        });
        let mut yaw = 0.0;
        let (orbit, min) = median_ms(5, || {
            yaw += 7.0;
            let v = View::Orbit {
                target: DVec3::ZERO,
                yaw_deg: yaw,
                pitch_deg: 35.0,
                distance: 60.0,
                fov_y_deg: 60.0,
            };
            let s = r.draw(gpu, &frame_of(&v)).unwrap();
            r.wait(gpu, s).unwrap();
        });
        println!(
            "scale: upload median {upload:.0} ms; orbit frame 1280x720 median {orbit:.0} ms (min {min:.0}, 5 runs) on {}",
            gpu.info.name
        );
        println!(
            "scale: frame switch (load + codes + upload) about {:.0} ms",
            load + codes_ms + upload
        );
    }
    // A brush of about 100,000 voxels, as the paint tool applies it.
    let brush = BrushShape {
        radius: 36,
        ..BrushShape::default()
    };
    let centre = [800, 800, 2];
    let mut session = EditSession::new();
    let (mut session_ms, mut screen_ms, mut draw_ms) = (Vec::new(), Vec::new(), Vec::new());
    let mut voxels_painted = 0;
    for round in 0..5u8 {
        let t = Instant::now();
        let voxels = brush.voxels(&frame.label, centre);
        voxels_painted = voxels.len();
        let cmd = EditCommand::SetClass {
            voxels,
            class: [1u8, 10][round as usize % 2],
        };
        session.apply(&mut frame.label, "bench", cmd).unwrap();
        let a = session.history().last().unwrap().clone();
        frame.stats.follow(&a.delta, true);
        session_ms.push(t.elapsed().as_secs_f64() * 1e3);
        let t = Instant::now();
        let changed: Vec<u32> = a.delta.changes.iter().map(|c| c.voxel).collect();
        update_display_codes(&mut codes, &frame.label, &options, &changed);
        if let (Some(gpu), Some(r)) = (&gpu, &mut renderer) {
            assert!(r.update_voxels(gpu, &codes, &changed).unwrap());
            // The brick writes reach the GPU with the next submission: wait for one.
            let s = gpu.queue.submit([]);
            r.wait(gpu, s).unwrap();
        }
        screen_ms.push(t.elapsed().as_secs_f64() * 1e3);
        if let (Some(gpu), Some(r)) = (&gpu, &mut renderer) {
            let t = Instant::now();
            let s = r.draw(gpu, &frame_of(&view)).unwrap();
            r.wait(gpu, s).unwrap();
            draw_ms.push(t.elapsed().as_secs_f64() * 1e3);
        }
    }
    session_ms.sort_by(f64::total_cmp);
    screen_ms.sort_by(f64::total_cmp);
    draw_ms.sort_by(f64::total_cmp);
    assert_eq!(
        frame.stats,
        FrameStats::of(&frame.label),
        "statistics followed the edits"
    );
    println!(
        "scale: brush of {voxels_painted} voxels: select + apply + delta + statistics median {:.1} ms; display codes + bricks on the GPU median {:.1} ms; then a frame of the official view {} ms (5 runs)",
        session_ms[2],
        screen_ms[2],
        draw_ms.get(2).map_or("-".into(), |d| format!("{d:.0}"))
    );
    if let Some(mb) = peak_rss_mb() {
        println!(
            "scale: peak RSS {mb:.0} MB = {:.1}x the decoded label arrays ({arrays_mb:.0} MB)",
            mb / arrays_mb
        );
    }
}

fn main() {
    let filter: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    let want = |name: &str| filter.is_empty() || filter.iter().any(|f| name.contains(f.as_str()));
    let sample = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("sample-scenes/occ3d-nuscenes-sample/labels.npz");
    println!("threads: {}", rayon::current_num_threads());
    if want("lidar") {
        bench_lidar();
    }
    if want("camera") {
        bench_camera(&sample);
    }
    if want("eval") {
        bench_eval(&sample);
    }
    if want("waymo") {
        bench_waymo_frame();
    }
    if want("scene") {
        bench_scene();
    }
    if want("render") {
        bench_render(&sample);
    }
    if want("pipeline") {
        bench_pipeline();
    }
    if want("edit") {
        bench_edit(&sample);
    }
    if want("inspector") {
        bench_inspector();
    }
    if want("scale") {
        bench_scale();
    }
}
