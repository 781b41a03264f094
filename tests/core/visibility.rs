//! LiDAR and camera visibility: hand-computed cases, a straightforward sequential reference, and
//! bit-identical results for 1 and N threads.

use std::collections::BTreeMap;

use glam::{DQuat, DVec3, Vec3};
use occ3d_core::geometry::{PinholeCamera, Pose};
use occ3d_core::raycast::VoxelRay;
use occ3d_core::rng::Rng;
use occ3d_core::taxonomy::OCC3D_NUSCENES;
use occ3d_core::visibility::*;
use occ3d_core::{Dense3, GridSpec};

fn line_grid(n: usize) -> GridSpec {
    GridSpec {
        min: [0.0, 0.0, 0.0],
        voxel_size: [1.0; 3],
        dims: [n, 1, 1],
    }
}

#[test]
fn lidar_hand_case_majority_and_occupied_wins() {
    let g = line_grid(6);
    let o = Vec3::new(0.5, 0.5, 0.5);
    // Voxel 3: car, car, pedestrian -> car. Voxel 4: pedestrian, car (tie) -> car (lowest id).
    let points = [3.2, 3.5, 3.7, 4.1, 4.9].map(|x| Vec3::new(x, 0.5, 0.5));
    let labels = [4, 4, 7, 7, 4];
    let rays = LidarRays {
        points: &points,
        origins: &[o; 5],
        labels: &labels,
    };
    let v = lidar_visibility(&g, &OCC3D_NUSCENES, rays, LidarVisibilityOptions::default()).unwrap();
    let s = |i| v.state.get([i, 0, 0]);
    assert_eq!([s(0), s(1), s(2)], [1, 1, 1], "traversed voxels are free");
    assert_eq!(
        s(3),
        VoxelState::Occupied as u8,
        "occupied wins over the rays passing through it"
    );
    assert_eq!(s(4), VoxelState::Occupied as u8);
    assert_eq!(s(5), VoxelState::Unobserved as u8);
    assert_eq!(v.label.get([3, 0, 0]), 4);
    assert_eq!(v.label.get([4, 0, 0]), 4);
    assert_eq!(v.label.get([0, 0, 0]), 17);
    assert_eq!(v.mask().as_slice(), &[1, 1, 1, 1, 1, 0]);
}

#[test]
fn lidar_points_outside_grid_follow_the_option() {
    let g = line_grid(4);
    let points = [Vec3::new(9.0, 0.5, 0.5)];
    let origins = [Vec3::new(0.5, 0.5, 0.5)];
    let rays = LidarRays {
        points: &points,
        origins: &origins,
        labels: &[15],
    };
    let paper =
        lidar_visibility(&g, &OCC3D_NUSCENES, rays, LidarVisibilityOptions::default()).unwrap();
    assert_eq!(
        paper.state.count_nonzero(),
        0,
        "the paper filters points outside the range"
    );
    let carve = LidarVisibilityOptions {
        rays_of_points_outside_grid: true,
    };
    let v = lidar_visibility(&g, &OCC3D_NUSCENES, rays, carve).unwrap();
    assert_eq!(v.state.as_slice(), &[1, 1, 1, 1]);
}

#[test]
fn lidar_rejects_bad_input() {
    let g = line_grid(4);
    let o = [Vec3::ZERO];
    let nan = [Vec3::new(f32::NAN, 0.0, 0.0)];
    let e = lidar_visibility(
        &g,
        &OCC3D_NUSCENES,
        LidarRays {
            points: &nan,
            origins: &o,
            labels: &[1],
        },
        Default::default(),
    );
    assert!(e.unwrap_err().to_string().contains("not finite"));
    let p = [Vec3::ONE];
    let e = lidar_visibility(
        &g,
        &OCC3D_NUSCENES,
        LidarRays {
            points: &p,
            origins: &o,
            labels: &[17],
        },
        Default::default(),
    );
    assert!(e.unwrap_err().to_string().contains("class id 17"));
    let e = lidar_visibility(
        &g,
        &OCC3D_NUSCENES,
        LidarRays {
            points: &p,
            origins: &[],
            labels: &[1],
        },
        Default::default(),
    );
    assert!(e.unwrap_err().to_string().contains("origins"));
}

/// A cloud like a few LiDAR sweeps over a ground plane with boxes.
fn cloud(n: usize, seed: u64) -> (Vec<Vec3>, Vec<Vec3>, Vec<u8>) {
    let mut r = Rng::new(seed);
    let mut points = Vec::with_capacity(n);
    let mut origins = Vec::with_capacity(n);
    let mut labels = Vec::with_capacity(n);
    for _ in 0..n {
        let o = Vec3::new(r.range(-5.0, 5.0) as f32, r.range(-1.0, 1.0) as f32, 1.84);
        let az = r.range(0.0, std::f64::consts::TAU);
        let el = r.range(-0.5, 0.17);
        let d = DVec3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
        let range = if el < 0.0 {
            (1.84 / -el.sin()).min(60.0)
        } else {
            r.range(5.0, 60.0)
        };
        let p = o.as_dvec3() + d * range * r.range(0.8, 1.0);
        points.push(p.as_vec3());
        origins.push(o);
        labels.push(if el < 0.0 { 11 } else { r.below(17) as u8 });
    }
    (points, origins, labels)
}

#[test]
fn lidar_matches_sequential_reference() {
    let g = GridSpec::OCC3D_NUSCENES;
    let (points, origins, labels) = cloud(20_000, 5);
    assert_lidar_matches_reference(&g, &points, &origins, &labels);
}

/// Sweeps along a drive, 0.6 m apart, of 32 beams each (+10 to -30 degrees), over a ground
/// plane with a few boxes beside the road: the rays of all but the first sweep walk only what
/// the sweeps before them left unmarked near their origin.
fn drive(sweeps: usize, per_beam: usize, seed: u64) -> (Vec<Vec3>, Vec<Vec3>, Vec<u8>) {
    let boxes = [
        (DVec3::new(4.0, 3.0, 0.0), DVec3::new(8.0, 5.0, 1.6), 4u8),
        (DVec3::new(-6.0, -7.0, 0.0), DVec3::new(9.0, -5.5, 6.0), 15),
        (DVec3::new(-3.0, 2.5, 0.0), DVec3::new(-2.2, 3.3, 1.1), 1),
    ];
    let hit = |o: DVec3, d: DVec3| -> Option<(f64, u8)> {
        let mut best = (d.z < 0.0).then(|| (-o.z / d.z, 11u8));
        for (lo, hi, class) in boxes {
            let (t0, t1) = (0..3).fold((0.0f64, f64::INFINITY), |(t0, t1), k| {
                let (a, b) = ((lo[k] - o[k]) / d[k], (hi[k] - o[k]) / d[k]);
                (t0.max(a.min(b)), t1.min(a.max(b)))
            });
            if t0 <= t1 && best.is_none_or(|(t, _)| t0 < t) {
                best = Some((t0, class));
            }
        }
        best.filter(|(t, _)| *t < 60.0)
    };
    let mut r = Rng::new(seed);
    let (mut points, mut origins, mut labels) = (Vec::new(), Vec::new(), Vec::new());
    for s in 0..sweeps {
        let o = DVec3::new(-4.0 + 0.6 * s as f64, 0.3, 1.84);
        for beam in 0..32 {
            let el = (10.0 - 40.0 * beam as f64 / 31.0).to_radians();
            for step in 0..per_beam {
                let az = (step as f64 + r.f64()) / per_beam as f64 * std::f64::consts::TAU;
                let d = DVec3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
                if let Some((t, class)) = hit(o, d) {
                    points.push((o + d * (t + r.normal() * 0.02)).as_vec3());
                    origins.push(o.as_vec3());
                    labels.push(class);
                }
            }
        }
    }
    (points, origins, labels)
}

#[test]
fn lidar_sweeps_match_sequential_reference_on_every_thread_count() {
    let (points, origins, labels) = drive(8, 300, 12);
    let odd = GridSpec {
        min: [-30.0, -25.0, -2.0],
        voxel_size: [0.3, 0.5, 0.25],
        dims: [200, 100, 40],
    };
    for g in [GridSpec::OCC3D_NUSCENES, odd] {
        let v = assert_lidar_matches_reference(&g, &points, &origins, &labels);
        let rays = LidarRays {
            points: &points,
            origins: &origins,
            labels: &labels,
        };
        for n in [1, 3] {
            let run = || lidar_visibility(&g, &OCC3D_NUSCENES, rays, Default::default());
            assert!(in_pool(n, run).unwrap() == v, "{n} threads");
        }
    }
}

/// Checks `lidar_visibility` of the rays against a reference: per-voxel label counts in a map,
/// every ray walked in full, plain loops, no threads. Returns the result checked.
fn assert_lidar_matches_reference(
    g: &GridSpec,
    points: &[Vec3],
    origins: &[Vec3],
    labels: &[u8],
) -> LidarVisibility {
    let rays = LidarRays {
        points,
        origins,
        labels,
    };
    let v = lidar_visibility(g, &OCC3D_NUSCENES, rays, Default::default()).unwrap();
    let mut counts: BTreeMap<usize, [u32; 17]> = BTreeMap::new();
    let mut free = vec![false; g.len()];
    for i in 0..points.len() {
        let p = points[i].as_dvec3();
        let Some(ijk) = g.voxel_of(p) else { continue };
        counts.entry(g.flat(ijk)).or_insert([0; 17])[labels[i] as usize] += 1;
        for vox in VoxelRay::new(g, p, origins[i].as_dvec3()) {
            free[vox.flat] = true;
        }
    }
    assert!(free.iter().filter(|&&f| f).count() > 10_000, "a real test");
    for (f, &traversed) in free.iter().enumerate() {
        let expected = match counts.get(&f) {
            Some(c) => {
                let best = (0..17)
                    .max_by_key(|&l| (c[l], std::cmp::Reverse(l)))
                    .unwrap();
                (2, best as u8)
            }
            None if traversed => (1, 17),
            None => (0, 17),
        };
        assert_eq!(
            (v.state.as_slice()[f], v.label.as_slice()[f]),
            expected,
            "voxel {:?}",
            g.unflat(f)
        );
    }
    v
}

fn front_camera(width: u32, height: u32) -> PinholeCamera {
    let position = DVec3::new(1.5, 0.0, 1.6);
    PinholeCamera::level(
        "CAM_FRONT",
        [width, height],
        position,
        0.0,
        width as f64 * 0.8,
    )
}

#[test]
fn camera_worked_example_from_the_docs() {
    // One pixel looking down +x along a row of 5 voxels: [free, free, car, free, wall].
    let g = GridSpec {
        min: [1.0, -0.5, 1.1],
        voxel_size: [1.0; 3],
        dims: [5, 1, 1],
    };
    let cam = PinholeCamera {
        intrinsics: [[1.0, 0.0, 0.5], [0.0, 1.0, 0.5], [0.0, 0.0, 1.0]],
        ..front_camera(1, 1)
    };
    let occupied = Dense3::from_vec([5, 1, 1], vec![0, 0, 1, 0, 1]).unwrap();
    let observed =
        camera_observed(&g, &occupied, &[cam], CameraVisibilityOptions::default()).unwrap();
    assert_eq!(observed.as_slice(), &[1, 1, 1, 0, 0]);
    let lidar = Dense3::from_vec([5, 1, 1], vec![1, 1, 1, 0, 1]).unwrap();
    assert_eq!(
        camera_mask(&observed, &lidar).unwrap().as_slice(),
        &[1, 1, 1, 0, 0]
    );
}

#[test]
fn camera_observed_voxels_are_never_behind_an_occupied_one() {
    let g = GridSpec::OCC3D_NUSCENES;
    let mut r = Rng::new(21);
    let mut occ = Dense3::filled(g.dims, 0u8);
    for v in occ.as_mut_slice().iter_mut() {
        *v = (r.f64() < 0.01) as u8;
    }
    // A pinhole camera and the same with a Waymo-like lens.
    let lens = crate::common::waymo_like_lens();
    let mut observed_by = Vec::new();
    for lens in [None, lens] {
        let cam = PinholeCamera {
            lens,
            ..front_camera(160, 90)
        };
        let observed = camera_observed(
            &g,
            &occ,
            std::slice::from_ref(&cam),
            CameraVisibilityOptions::default(),
        )
        .unwrap();
        // Reference: walk every pixel ray and collect the voxels before and at the first hit.
        let mut expected = vec![0u8; g.len()];
        for v in 0..cam.height {
            for u in 0..cam.width {
                let (pu, pv) = (u as f64 + 0.5, v as f64 + 0.5);
                let dir = cam.pixel_ray(pu, pv);
                // The ray is the pixel's: the forward model projects it back onto the pixel.
                let back = cam.project(cam.center() + dir * 7.0);
                assert!((back.x - pu).abs() < 1e-6 && (back.y - pv).abs() < 1e-6);
                for vox in VoxelRay::new(&g, cam.center(), cam.center() + dir * DEPTH_MAX) {
                    expected[vox.flat] = 1;
                    if occ.as_slice()[vox.flat] == 1 {
                        break;
                    }
                }
            }
        }
        assert_eq!(observed.as_slice(), &expected[..]);
        // Nothing behind the camera is observed.
        let behind = (0..g.len())
            .filter(|&f| observed.as_slice()[f] == 1 && g.voxel_center(g.unflat(f)).x < 0.0)
            .count();
        assert_eq!(behind, 0);
        observed_by.push(observed);
    }
    assert_ne!(
        observed_by[0], observed_by[1],
        "the lens changes the observed set"
    );
}

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

#[test]
fn bit_identical_for_1_and_n_threads() {
    let g = GridSpec::OCC3D_NUSCENES;
    let (points, origins, labels) = cloud(50_000, 8);
    let rays = LidarRays {
        points: &points,
        origins: &origins,
        labels: &labels,
    };
    let run = || lidar_visibility(&g, &OCC3D_NUSCENES, rays, Default::default()).unwrap();
    let one = in_pool(1, run);
    for n in [2, 3, 7] {
        assert_eq!(in_pool(n, run), one, "{n} threads");
    }
    let occ = one.state.map(|s| u8::from(s == 2));
    let cams = [
        front_camera(200, 100),
        PinholeCamera {
            cam_to_ego: Pose {
                translation: DVec3::new(0.0, 0.5, 1.6),
                ..front_camera(1, 1).cam_to_ego
            },
            ..front_camera(120, 80)
        },
    ];
    let cam = |t| {
        in_pool(t, || {
            camera_observed(&g, &occ, &cams, CameraVisibilityOptions { pixel_stride: 2 }).unwrap()
        })
    };
    let one = cam(1);
    assert_eq!(cam(4), one);
}

/// `visibility` on a bundled generated label: the keyframe's own sweep and the same rays given
/// as .npy files give the same masks; the LiDAR mask of one sweep lies inside the generated one
/// (built from that sweep and its neighbours); with the keyframe's cameras the camera mask is
/// the generated camera observation within the new LiDAR mask.
#[test]
fn the_visibility_subcommand_reproduces_masks_from_the_keyframe_sweep() {
    use occ3d_core::datasets::nuscenes::NuScenes;
    use occ3d_core::io::load_label;
    use occ3d_core::io::point_array::point_array_npy;
    use occ3d_core::pipeline::config::SplitConfig;
    use occ3d_core::quality::single_frame_points;
    let sample = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sample-scenes");
    let scene = sample.join("synth-0001");
    let ds = NuScenes::open(&scene, None).unwrap();
    let seq = ds.sequence("synth-0001").unwrap();
    let kf = 1;
    let token = seq.keyframes[kf].token.clone();
    let label_path = sample.join(format!(
        "synth-0001-occ3d/gts/synth-0001/{token}/labels.npz"
    ));
    let generated = load_label(&label_path).unwrap();
    let dir = crate::common::temp_dir("visibility-cli");
    let arg = |p: &std::path::Path| p.to_str().unwrap().to_string();
    let from_sweep = dir.path().join("from-sweep.npz");
    let text = crate::common::studio_ok(&[
        "visibility",
        &arg(&label_path),
        "--scene-root",
        &arg(&scene),
        "--token",
        &token,
        "--out",
        &arg(&from_sweep),
        "--timings",
    ]);
    assert!(
        text.contains("camera mask from 6 cameras") && text.contains("ray casting"),
        "{text}"
    );
    let swept = load_label(&from_sweep).unwrap();
    assert_eq!(swept.semantics, generated.semantics, "semantics untouched");
    let (new, old) = (swept.mask_lidar.as_slice(), generated.mask_lidar.as_slice());
    let observed = new.iter().filter(|&&m| m != 0).count();
    let outside = new
        .iter()
        .zip(old)
        .filter(|(n, o)| **n != 0 && **o == 0)
        .count();
    assert!(
        observed > 10_000 && outside * 1000 <= observed,
        "{outside} of {observed}"
    );
    let want_camera: Vec<u8> = generated
        .mask_camera
        .as_slice()
        .iter()
        .zip(new)
        .map(|(c, l)| c & l)
        .collect();
    assert_eq!(swept.mask_camera.as_slice(), &want_camera[..]);
    // The same rays as .npy files, without cameras: the same LiDAR mask, and the file's camera
    // mask cut to it.
    let points = single_frame_points(&seq, kf, &SplitConfig::default()).unwrap();
    let origin = seq.sweeps[seq.keyframes[kf].lidar]
        .sensor_to_ego
        .translation
        .as_vec3();
    let npy = |name: &str, rows: &[Vec3]| {
        let path = dir.path().join(name);
        std::fs::write(&path, point_array_npy(rows).to_npy_bytes()).unwrap();
        path
    };
    let (p, o) = (
        npy("points.npy", &points),
        npy("origins.npy", &vec![origin; points.len()]),
    );
    let from_npy = dir.path().join("from-npy.npz");
    crate::common::studio_ok(&[
        "visibility",
        &arg(&label_path),
        "--points",
        &arg(&p),
        "--origins",
        &arg(&o),
        "--out",
        &arg(&from_npy),
    ]);
    let given = load_label(&from_npy).unwrap();
    assert_eq!(given.mask_lidar, swept.mask_lidar);
    assert_eq!(given.mask_camera.as_slice(), &want_camera[..]);
    // Mismatched rays: exit code 2 and one line naming the problem.
    let short = npy("short.npy", &points[..10]);
    let out = crate::common::studio(&[
        "visibility",
        &arg(&label_path),
        "--points",
        &arg(&p),
        "--origins",
        &arg(&short),
        "--out",
        &arg(&dir.path().join("bad.npz")),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("but 10 origins") && err.trim().lines().count() == 1,
        "{err}"
    );
}

/// A street of the nuScenes grid: the ground layer, two rows of buildings and a few cars.
pub(crate) fn street_occupancy(g: &GridSpec) -> Dense3<u8> {
    let mut occ = Dense3::filled(g.dims, 0u8);
    for f in 0..g.len() {
        let [i, j, k] = g.unflat(f);
        let building = !(70..130).contains(&j) && k < 12 && i % 25 < 20;
        let car = (85..90).contains(&j) && k < 6 && i % 17 < 9 && (60..180).contains(&i);
        occ.as_mut_slice()[f] = u8::from(k <= 2 || building || car);
    }
    occ
}

/// Cameras that the skipping must survive: the six of a rig, one centred on a voxel corner with
/// odd image sizes (its central row and column run along voxel faces), one straight down, one
/// straight up, one just outside the grid looking in and one 900 m away looking in.
fn awkward_cameras() -> Vec<PinholeCamera> {
    let mut cams: Vec<PinholeCamera> = [0.0f64, -55.0, 55.0, -110.0, 110.0, 180.0]
        .into_iter()
        .map(|yaw| {
            let base = front_camera(1, 1).cam_to_ego.rotation;
            PinholeCamera {
                cam_to_ego: Pose {
                    rotation: DQuat::from_rotation_z(yaw.to_radians()) * base,
                    translation: DVec3::new(1.0, 0.0, 1.6),
                },
                ..front_camera(320, 180)
            }
        })
        .collect();
    let corner = PinholeCamera {
        intrinsics: [[150.0, 0.0, 120.5], [0.0, 150.0, 60.5], [0.0, 0.0, 1.0]],
        cam_to_ego: Pose {
            translation: DVec3::new(0.4, 0.0, 2.2),
            ..front_camera(1, 1).cam_to_ego
        },
        ..front_camera(241, 121)
    };
    let pitched = |pitch: f64, at: DVec3| PinholeCamera {
        cam_to_ego: Pose {
            rotation: DQuat::from_rotation_y(pitch.to_radians())
                * front_camera(1, 1).cam_to_ego.rotation,
            translation: at,
        },
        ..front_camera(160, 90)
    };
    cams.push(corner);
    cams.push(pitched(90.0, DVec3::new(2.0, 3.0, 3.0)));
    cams.push(pitched(-90.0, DVec3::new(-2.0, 3.0, 1.0)));
    cams.push(pitched(0.0, DVec3::new(-45.0, 2.0, 2.0)));
    cams.push(pitched(0.0, DVec3::new(-900.0, 3.0, 2.5)));
    cams
}

/// Fails naming the first voxels where `got` and `want` (one value per voxel of `g`) differ.
pub(crate) fn assert_same_voxels(g: &GridSpec, got: &[u8], want: &[u8], what: &str) {
    let differ: Vec<[usize; 3]> = (0..g.len())
        .filter(|&f| got[f] != want[f])
        .map(|f| g.unflat(f))
        .collect();
    assert!(
        differ.is_empty(),
        "{what}: {} voxels differ, first {:?}",
        differ.len(),
        &differ[..differ.len().min(10)]
    );
}

/// [`awkward_cameras`], and last the first of them with a lens, whose rays no tile pyramid
/// bounds.
pub(crate) fn awkward_cameras_and_a_lens() -> Vec<PinholeCamera> {
    let mut cams = awkward_cameras();
    let mut lens = cams[0].clone();
    lens.lens = crate::common::waymo_like_lens();
    cams.push(lens);
    cams
}

/// Every pixel ray cast in full with the iterator, up to and including its first occupied voxel.
fn observed_in_full(g: &GridSpec, occ: &Dense3<u8>, cams: &[PinholeCamera]) -> Vec<u8> {
    let mut seen = vec![0u8; g.len()];
    for cam in cams {
        for v in 0..cam.height {
            for u in 0..cam.width {
                let dir = cam.pixel_ray(u as f64 + 0.5, v as f64 + 0.5);
                for vox in pixel_traversal(g, cam.center(), dir) {
                    seen[vox.flat] = 1;
                    if occ.as_slice()[vox.flat] != 0 {
                        break;
                    }
                }
            }
        }
    }
    seen
}

#[test]
fn skipped_voxels_are_always_safe() {
    // The safe depths of a tile bound every voxel its pixel rays leave before them: each pixel
    // ray is walked in full and every voxel it leaves before its skip parameter must be safe.
    let g = GridSpec::OCC3D_NUSCENES;
    let occ = street_occupancy(&g);
    let cams = awkward_cameras();
    let observed = observed_in_full(&g, &occ, &cams);
    let safe = |f: usize| observed[f] != 0 && occ.as_slice()[f] == 0;
    let depths = safe_depths(&g, &cams, &safe);
    let (mut skipped, mut infinite) = (0usize, 0usize);
    for (cam, depth) in cams.iter().zip(&depths) {
        infinite += depth.depths().iter().filter(|d| d.is_infinite()).count();
        for v in 0..cam.height {
            for u in 0..cam.width {
                let dir = cam.pixel_ray(u as f64 + 0.5, v as f64 + 0.5);
                let t = depth.skip_param(u, v);
                for vox in pixel_traversal(&g, cam.center(), dir) {
                    if vox.t_exit >= t {
                        break;
                    }
                    assert!(
                        safe(vox.flat),
                        "{} pixel ({u}, {v}) skips {:?}",
                        cam.name,
                        vox.ijk
                    );
                    skipped += 1;
                }
            }
        }
    }
    let rays: usize = cams.iter().map(|c| (c.width * c.height) as usize).sum();
    assert!(
        skipped > 10 * rays,
        "{skipped} voxels skipped by {rays} rays"
    );
    assert!(infinite > 0, "no tile is safe to the end");
}

#[test]
fn camera_observed_with_skipping_equals_every_ray_in_full() {
    let g = GridSpec::OCC3D_NUSCENES;
    let occ = street_occupancy(&g);
    let cams = awkward_cameras();
    let observed = camera_observed(&g, &occ, &cams, CameraVisibilityOptions::default()).unwrap();
    let want = observed_in_full(&g, &occ, &cams);
    assert_same_voxels(&g, observed.as_slice(), &want, "camera_observed");
    assert!(want.iter().filter(|&&o| o != 0).count() > 50_000);
}

#[test]
fn rays_left_out_would_observe_nothing_new_and_cast_rays_skip_only_safe_voxels() {
    // Each pixel ray walked in full: where its small tile is settled it may reach only voxels
    // the sparse pass observed; where it is cast, the voxels before its start are observed and
    // free. Enough tiles settle, and some cast rays do observe what the sparse pass missed.
    let g = GridSpec::OCC3D_NUSCENES;
    let occ = street_occupancy(&g);
    let cams = awkward_cameras_and_a_lens();
    let skip: CameraSkip<Vec<u8>> = camera_skip(&g, occ.as_slice(), &cams, 1);
    let seen = |f: usize| skip.sparse.is_marked(f);
    let (mut left_out, mut finding_new, mut rays) = (0usize, 0usize, 0usize);
    for (c, cam) in cams.iter().enumerate() {
        for v in 0..cam.height {
            for u in 0..cam.width {
                rays += 1;
                let dir = cam.pixel_ray(u as f64 + 0.5, v as f64 + 0.5);
                let start = skip.depths[c].cast(u, v);
                let mut new = false;
                for vox in pixel_traversal(&g, cam.center(), dir) {
                    if let Some(t) = start.filter(|&t| vox.t_exit < t) {
                        let safe = seen(vox.flat) && occ.as_slice()[vox.flat] == 0;
                        assert!(
                            safe,
                            "{} pixel ({u}, {v}) skips {:?} before {t}",
                            cam.name, vox.ijk
                        );
                    }
                    new |= !seen(vox.flat);
                    if occ.as_slice()[vox.flat] != 0 {
                        break;
                    }
                }
                match start {
                    None => {
                        left_out += 1;
                        assert!(
                            !new,
                            "{} pixel ({u}, {v}) is left out but observes a new voxel",
                            cam.name
                        );
                    }
                    Some(_) => finding_new += usize::from(new),
                }
            }
        }
    }
    // The coarse tiles alone leave out only the rays of tiles safe to their end.
    let coarse = safe_depths(&g, &cams, &|f| seen(f) && occ.as_slice()[f] == 0);
    let coarse_left_out: usize = (cams.iter().zip(&coarse))
        .map(|(cam, d)| {
            (0..cam.width * cam.height)
                .filter(|p| d.cast(p % cam.width, p / cam.width).is_none())
                .count()
        })
        .sum();
    assert!(
        left_out > 2 * coarse_left_out,
        "{left_out} of {rays} rays left out, {coarse_left_out} by the coarse tiles alone"
    );
    assert!(
        finding_new > 100,
        "only {finding_new} cast rays observe a new voxel"
    );
}

/// Voxels, gathered by `|=` (the union of [`beyond_safe_depths`], duplicates and all).
#[derive(Default)]
struct Voxels(Option<usize>, Vec<usize>);

impl std::ops::BitOrAssign for Voxels {
    fn bitor_assign(&mut self, other: Voxels) {
        self.1.extend(other.0.into_iter().chain(other.1));
    }
}

#[test]
fn what_lies_beyond_the_safe_depths_holds_every_voxel_a_ray_walks() {
    // Every voxel a pixel ray walks from its skip parameter on is in its tile's union; a
    // camera with a lens gets none.
    let g = GridSpec::OCC3D_NUSCENES;
    let occ = street_occupancy(&g);
    let cams = awkward_cameras_and_a_lens();
    let free = |f: usize| occ.as_slice()[f] == 0;
    let depths = safe_depths(&g, &cams, &free);
    let of = |f| Voxels(Some(f), Vec::new());
    let beyond = beyond_safe_depths(&g, &cams, &depths, &|_, _| true, &of);
    assert!(
        beyond.last().unwrap().is_none(),
        "a lens camera has no tile bound"
    );
    let mut walked = 0usize;
    for ((cam, depth), tiles) in cams.iter().zip(&depths).zip(&beyond) {
        let Some(tiles) = tiles else { continue };
        let mut sets = std::collections::HashMap::new();
        for v in 0..cam.height {
            for u in 0..cam.width {
                let tile = (u / 32, v / 32);
                let set = sets.entry(tile).or_insert_with(|| {
                    let Voxels(_, voxels) = tiles.at(u, v);
                    voxels
                        .iter()
                        .copied()
                        .collect::<std::collections::HashSet<usize>>()
                });
                let dir = cam.pixel_ray(u as f64 + 0.5, v as f64 + 0.5);
                let t = depth.skip_param(u, v);
                for vox in pixel_traversal(&g, cam.center(), dir).filter(|v| v.t_exit >= t) {
                    assert!(
                        set.contains(&vox.flat),
                        "{} pixel ({u}, {v}) walks {:?}, not in its tile's union",
                        cam.name,
                        vox.ijk
                    );
                    walked += 1;
                }
            }
        }
    }
    assert!(walked > 1_000_000, "only {walked} voxels walked");
    // Tiles not needed are not marched: in even columns of the first camera only.
    let needed = |c: usize, (tx, _): (u32, u32)| c == 0 && tx % 2 == 0;
    let some = beyond_safe_depths(&g, &cams, &depths, &needed, &of);
    let (all, some) = (beyond[0].as_ref().unwrap(), some[0].as_ref().unwrap());
    for (v, u) in (0..cams[0].height).flat_map(|v| (0..cams[0].width).map(move |u| (v, u))) {
        let want = match (u / 32) % 2 {
            0 => all.at(u, v).1.len(),
            _ => 0,
        };
        assert_eq!(some.at(u, v).1.len(), want, "pixel ({u}, {v})");
    }
}
