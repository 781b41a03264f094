//! The renderer on the software adapter: GPU voxel ids equal the CPU ray cast for the same pixel
//! rays, and golden images of the real frame and of a bundled-scene camera overlay.
//!
//! Snapshots live in `tests/snapshots/`; a pixel differs when a channel is off by more than
//! [`CHANNEL_TOLERANCE`], and an image matches when at most [`PIXEL_TOLERANCE`] of its pixels
//! differ. `UPDATE_SNAPSHOTS=1 cargo test` rewrites the golden images (look at them first).

use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

use glam::DVec3;
use occ3d_core::datasets::nuscenes::NuScenes;
use occ3d_core::grid::Dense3;
use occ3d_core::io::load_label;
use occ3d_core::label::OccLabel;
use occ3d_render::layers::OFFICIAL_UNOBSERVED_FLOOR;
use occ3d_render::{
    Frame, Gpu, Layer, LayerOptions, View, VoxelRenderer, display_codes, palette, pick,
};

use crate::common::real_sample;

/// Largest per-channel difference of a matching pixel.
const CHANNEL_TOLERANCE: u8 = 24;
/// Largest share of differing pixels in a matching image.
const PIXEL_TOLERANCE: f64 = 0.005;

/// One device for the whole test binary (lavapipe is slow to start), used by one test at a time.
fn gpu() -> std::sync::MutexGuard<'static, Gpu> {
    static GPU: OnceLock<Mutex<Gpu>> = OnceLock::new();
    GPU.get_or_init(|| {
        Mutex::new(Gpu::headless().expect("a graphics adapter (CI installs lavapipe)"))
    })
    .lock()
    .unwrap_or_else(|e| e.into_inner())
}

/// A renderer holding `codes` of `label`'s grid with its palette.
pub fn uploaded(gpu: &Gpu, label: &OccLabel, codes: &Dense3<u8>) -> VoxelRenderer {
    let mut r = VoxelRenderer::new(gpu);
    r.upload(gpu, &label.grid, codes, &palette(label)).unwrap();
    r
}

fn render(
    label: &OccLabel,
    options: &LayerOptions,
    view: &View,
    size: (u32, u32),
    overlay: Option<(&[u8], f32)>,
    ego: bool,
) -> occ3d_render::Image {
    let gpu = gpu();
    let mut r = uploaded(&gpu, label, &display_codes(label, options));
    let background = if options.layer == Layer::Semantics {
        [255; 4]
    } else {
        [0, 0, 0, 255]
    };
    r.render(
        &gpu,
        &Frame {
            view,
            width: size.0,
            height: size.1,
            background,
            ego,
            overlay,
            ids: true,
        },
    )
    .unwrap()
}

/// GPU ids against CPU picks of every `stride`-th pixel: returns (pixels compared, mismatches
/// that are not neighbouring voxels).
fn compare_ids(
    label: &OccLabel,
    options: &LayerOptions,
    view: &View,
    size: (u32, u32),
    stride: u32,
) -> (usize, usize, usize) {
    // No ego box: it hides voxels on the GPU that the CPU ray cast knows nothing of.
    let img = render(label, options, view, size, None, false);
    let codes = display_codes(label, options);
    let basis = view.rays(size.0, size.1);
    let (mut n, mut differ, mut far) = (0, 0, 0);
    for y in (0..size.1).step_by(stride as usize) {
        for x in (0..size.0).step_by(stride as usize) {
            let gpu_id = img.ids[(y * size.0 + x) as usize];
            let cpu = pick(&label.grid, &codes, &basis, x, y)
                .map(|ijk| label.grid.flat(ijk) as u32 + 1)
                .unwrap_or(0);
            n += 1;
            if gpu_id != cpu {
                differ += 1;
                let near = gpu_id != 0 && cpu != 0 && {
                    let (a, b) = (
                        label.grid.unflat(gpu_id as usize - 1),
                        label.grid.unflat(cpu as usize - 1),
                    );
                    (0..3).all(|k| a[k].abs_diff(b[k]) <= 1)
                };
                // A ray that only grazes the CPU's voxel (a chord under 1 % of a voxel) may miss
                // it in f32 and hit what lies behind.
                let grazing = first_chord(label, &codes, &basis, x, y) < 0.01;
                far += usize::from(!near && !grazing);
            }
        }
    }
    (n, differ, far)
}

/// Length, in voxels, of the ray's chord through the first drawn voxel (infinite if none).
fn first_chord(
    label: &OccLabel,
    codes: &occ3d_core::Dense3<u8>,
    basis: &occ3d_render::RayBasis,
    x: u32,
    y: u32,
) -> f64 {
    let (o, d) = basis.ray(x as f64 + 0.5, y as f64 + 0.5);
    let reach = 2000.0;
    let end = o + d.normalize() * reach;
    occ3d_core::raycast::VoxelRay::new(&label.grid, o, end)
        .find(|v| codes.as_slice()[v.flat] != 0)
        .map_or(f64::INFINITY, |v| {
            (v.t_exit - v.t_enter) * reach / label.grid.voxel_size[0]
        })
}

#[test]
fn gpu_ids_equal_the_cpu_ray_cast() {
    let label = load_label(real_sample()).unwrap();
    let views = [
        View::official_orbit(),
        View::Orbit {
            target: DVec3::new(5.0, 3.0, 0.0),
            yaw_deg: 230.0,
            pitch_deg: 35.0,
            distance: 30.0,
            fov_y_deg: 60.0,
        },
        View::Bev {
            center: DVec3::ZERO,
            height_m: 82.0,
        },
    ];
    for layer in [Layer::Semantics, Layer::CameraMask] {
        let options = LayerOptions {
            layer,
            unobserved_free_layers: Some(OFFICIAL_UNOBSERVED_FLOOR),
            ..Default::default()
        };
        for view in &views {
            let (n, differ, far) = compare_ids(&label, &options, view, (320, 200), 2);
            // f32 on the GPU against f64 here: rays grazing a voxel edge may pick its neighbour.
            assert!(
                differ * 200 <= n,
                "{layer:?} {view:?}: {differ} of {n} pixels differ"
            );
            assert_eq!(
                far, 0,
                "{layer:?} {view:?}: mismatches must be neighbouring voxels"
            );
        }
    }
}

/// Rays thousands of voxels long, where f32 cannot nudge a point across a brick face: before
/// the march jumped bricks by index, such rays spun in place until the step bound and came back
/// empty (and an orbit frame of the fine grid took seconds).
#[test]
fn long_rays_still_find_their_voxels() {
    use occ3d_core::GridSpec;
    use occ3d_core::label::Flavour;
    let grid = GridSpec::from_range([-240.0, -240.0, -5.0, 240.0, 240.0, 1.4], [0.4; 3]).unwrap();
    let mut label = OccLabel::empty(grid, Flavour::Nuscenes);
    let [nx, ny, nz] = grid.dims;
    let sem = label.semantics.as_mut_slice();
    for i in 0..nx {
        for j in 0..ny {
            let column = (i * ny + j) * nz;
            sem[column..column + 2].fill(11);
            // Blocks of 6 x 6 columns, 8 voxels high, on a 20-column lattice.
            if i % 20 < 6 && j % 20 < 6 {
                sem[column + 2..column + 10].fill(15);
            }
        }
    }
    let options = LayerOptions::default();
    for view in [
        View::Orbit {
            target: DVec3::new(200.0, 190.0, -3.0),
            yaw_deg: 200.0,
            pitch_deg: 20.0,
            distance: 1500.0,
            fov_y_deg: 3.0,
        },
        View::Orbit {
            target: DVec3::new(-210.0, 180.0, -3.0),
            yaw_deg: 300.0,
            pitch_deg: 12.0,
            distance: 1200.0,
            fov_y_deg: 4.0,
        },
    ] {
        let (n, differ, far) = compare_ids(&label, &options, &view, (320, 200), 4);
        assert!(differ * 200 <= n, "{view:?}: {differ} of {n} pixels differ");
        assert_eq!(far, 0, "{view:?}: mismatches must be neighbouring voxels");
    }
}

fn bundled() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("sample-scenes/synth-0001")
}

/// The bundled scene's second keyframe: its truth label and CAM_FRONT in the keyframe ego frame.
fn bundled_camera() -> (OccLabel, occ3d_core::geometry::PinholeCamera, Vec<u8>) {
    let ds = NuScenes::open(bundled(), None).unwrap();
    let seq = ds.sequence(ds.scene_names()[0]).unwrap();
    let kf = &seq.keyframes[1];
    let cam = &kf.cameras[0];
    let camera = seq.camera_in_keyframe(kf, cam);
    let label =
        load_label(bundled().join(format!("truth/{}/{}/labels.npz", seq.name, kf.token))).unwrap();
    let image = image::open(&cam.image_path).unwrap().to_rgba8().into_raw();
    (label, camera, image)
}

#[test]
fn camera_view_ids_equal_the_cpu_ray_cast() {
    let (label, camera, _) = bundled_camera();
    let size = (camera.width, camera.height);
    let (n, differ, far) = compare_ids(
        &label,
        &LayerOptions::default(),
        &View::Camera(camera),
        size,
        5,
    );
    assert!(n > 10_000);
    assert!(differ * 200 <= n, "{differ} of {n} pixels differ");
    assert_eq!(far, 0);
}

#[test]
fn a_distorted_camera_bends_the_gpu_rays_as_the_cpu_picks_them() {
    let (label, camera, _) = bundled_camera();
    let lens = crate::common::waymo_like_lens();
    let bent = occ3d_core::geometry::PinholeCamera {
        lens,
        ..camera.clone()
    };
    let size = (camera.width, camera.height);
    let options = LayerOptions::default();
    let (n, differ, far) = compare_ids(&label, &options, &View::Camera(bent.clone()), size, 5);
    assert!(n > 10_000);
    assert!(differ * 200 <= n, "{differ} of {n} pixels differ");
    assert_eq!(far, 0);
    // The lens moves the picture: near the corners the two cameras see other voxels, at the
    // centre the same.
    let straight = render(&label, &options, &View::Camera(camera), size, None, false);
    let curved = render(&label, &options, &View::Camera(bent), size, None, false);
    let id = |img: &occ3d_render::Image, x: u32, y: u32| img.ids[(y * size.0 + x) as usize];
    let (cx, cy) = (size.0 / 2, size.1 / 2);
    assert_eq!(id(&straight, cx, cy), id(&curved, cx, cy));
    let corners = (0..40)
        .flat_map(|d| [(d, size.1 - 1 - d), (size.0 - 1 - d, size.1 - 1 - d)])
        .filter(|&(x, y)| id(&straight, x, y) != id(&curved, x, y))
        .count();
    assert!(corners > 40, "only {corners} of 80 corner pixels changed");
}

fn snapshot(name: &str, img: &occ3d_render::Image) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/snapshots/{name}.png"));
    let got = image::RgbaImage::from_raw(img.width, img.height, img.rgba.clone()).unwrap();
    if std::env::var_os("UPDATE_SNAPSHOTS").is_some() {
        got.save(&path).unwrap();
        return;
    }
    let want = image::open(&path)
        .unwrap_or_else(|e| {
            panic!(
                "missing snapshot {} ({e}); run with UPDATE_SNAPSHOTS=1",
                path.display()
            )
        })
        .to_rgba8();
    assert_eq!(want.dimensions(), got.dimensions(), "{name}: size");
    let differ = want
        .pixels()
        .zip(got.pixels())
        .filter(|(a, b)| {
            a.0.iter()
                .zip(b.0.iter())
                .any(|(x, y)| x.abs_diff(*y) > CHANNEL_TOLERANCE)
        })
        .count();
    let share = differ as f64 / (img.width * img.height) as f64;
    if share > PIXEL_TOLERANCE {
        let new = path.with_extension("new.png");
        got.save(&new).unwrap();
        panic!(
            "{name}: {:.2} % of pixels differ from {} (new image: {})",
            share * 100.0,
            path.display(),
            new.display()
        );
    }
}

#[test]
fn snapshots_of_the_real_frame() {
    let label = load_label(real_sample()).unwrap();
    let floor = Some(OFFICIAL_UNOBSERVED_FLOOR);
    for (name, layer) in [
        ("real-semantics", Layer::Semantics),
        ("real-lidar-mask", Layer::LidarMask),
        ("real-camera-mask", Layer::CameraMask),
    ] {
        let options = LayerOptions {
            layer,
            unobserved_free_layers: floor,
            ..Default::default()
        };
        snapshot(
            name,
            &render(
                &label,
                &options,
                &View::official_orbit(),
                (400, 300),
                None,
                true,
            ),
        );
    }
    let persp = View::Orbit {
        target: DVec3::new(4.0, 0.0, 0.0),
        yaw_deg: 200.0,
        pitch_deg: 45.0,
        distance: 40.0,
        fov_y_deg: 50.0,
    };
    snapshot(
        "real-perspective",
        &render(
            &label,
            &LayerOptions::default(),
            &persp,
            (480, 270),
            None,
            true,
        ),
    );
    let slice = LayerOptions {
        z_range: Some((0, 3)),
        ..Default::default()
    };
    snapshot(
        "real-z-slice-0-3",
        &render(
            &label,
            &slice,
            &View::Bev {
                center: DVec3::ZERO,
                height_m: 82.0,
            },
            (300, 300),
            None,
            true,
        ),
    );
}

#[test]
fn snapshot_of_a_bundled_camera_overlay() {
    let (label, camera, image) = bundled_camera();
    let (w, h) = (camera.width, camera.height);
    snapshot(
        "synth-0001-cam-front-overlay",
        &render(
            &label,
            &LayerOptions::default(),
            &View::Camera(camera),
            (w, h),
            Some((&image, 0.5)),
            true,
        ),
    );
}

#[test]
fn a_frame_drawn_without_ids_reads_back_no_ids_even_after_one_with_ids() {
    let label = load_label(real_sample()).unwrap();
    let gpu = gpu();
    let options = LayerOptions::default();
    let mut r = uploaded(&gpu, &label, &display_codes(&label, &options));
    let view = View::official_orbit();
    let frame = |ids| Frame {
        view: &view,
        width: 160,
        height: 100,
        background: [255; 4],
        ego: true,
        overlay: None,
        ids,
    };
    let with = r.render(&gpu, &frame(true)).unwrap();
    assert!(with.ids.iter().filter(|&&i| i > 0).count() > 1000);
    let without = r.render(&gpu, &frame(false)).unwrap();
    assert_eq!(without.rgba, with.rgba, "the same colours either way");
    assert!(
        without.ids.iter().all(|&i| i == 0),
        "stale ids were read back"
    );
    // Overlay frames of two sizes, then a plain one, from one renderer: each equals what a
    // fresh renderer draws of it (the kept image texture and bind groups hold no stale state).
    let fresh = |frame: &Frame<'_>| {
        let mut r = uploaded(&gpu, &label, &display_codes(&label, &options));
        r.render(&gpu, frame).unwrap().rgba
    };
    let grey = vec![128u8; 160 * 100 * 4];
    let mut over = frame(false);
    over.overlay = Some((&grey, 0.5));
    assert_eq!(r.render(&gpu, &over).unwrap().rgba, fresh(&over));
    let dark = vec![20u8; 80 * 50 * 4];
    over.width = 80;
    over.height = 50;
    over.overlay = Some((&dark, 0.5));
    let small = r.render(&gpu, &over).unwrap().rgba;
    assert_eq!(small, fresh(&over));
    assert_ne!(small.len(), with.rgba.len());
    assert_eq!(r.render(&gpu, &frame(false)).unwrap().rgba, with.rgba);
}

#[test]
fn updating_changed_voxels_in_place_draws_what_a_fresh_upload_draws() {
    let label = load_label(real_sample()).unwrap();
    let gpu = gpu();
    let options = LayerOptions::default();
    let before = display_codes(&label, &options);
    let mut r = uploaded(&gpu, &label, &before);
    // Change a block of existing voxels, clear a whole brick, and fill voxels in empty air
    // (bricks that had no slot).
    let mut after = before.clone();
    let mut changed = Vec::new();
    let grid = label.grid;
    for i in 95..105 {
        for j in 95..105 {
            for k in 0..8 {
                changed.push(grid.flat([i, j, k]) as u32);
                after.set([i, j, k], 5);
            }
        }
    }
    for i in 40..44 {
        for j in 40..44 {
            for k in 0..4 {
                changed.push(grid.flat([i, j, k]) as u32);
                after.set([i, j, k], 0);
            }
        }
    }
    for i in 120..126 {
        changed.push(grid.flat([i, 80, 14]) as u32);
        after.set([i, 80, 14], 9);
    }
    assert!(r.update_voxels(&gpu, &after, &changed).unwrap());
    let view = View::Orbit {
        target: DVec3::ZERO,
        yaw_deg: 200.0,
        pitch_deg: 50.0,
        distance: 60.0,
        fov_y_deg: 60.0,
    };
    let frame = Frame {
        view: &view,
        width: 320,
        height: 200,
        background: [255; 4],
        ego: false,
        overlay: None,
        ids: true,
    };
    let updated = r.render(&gpu, &frame).unwrap();
    let want = uploaded(&gpu, &label, &after).render(&gpu, &frame).unwrap();
    assert_eq!(updated.ids, want.ids);
    assert_eq!(updated.rgba, want.rgba);
    let old = uploaded(&gpu, &label, &before)
        .render(&gpu, &frame)
        .unwrap();
    assert_ne!(old.ids, want.ids, "the change is visible from this view");
    // Other dimensions: refused, to be uploaded instead.
    let other = occ3d_core::grid::Dense3::filled([8, 8, 8], 1u8);
    assert!(!r.update_voxels(&gpu, &other, &[0]).unwrap());
}
