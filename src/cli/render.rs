//! `occ3d-studio render`: headless renders of labels (perspective, bird's-eye, dataset camera
//! views, the three official panels) to PNG.

use std::path::PathBuf;

use glam::DVec3;

use occ3d_core::datasets::source::open_scenes;
use occ3d_core::error::{Error, Result};
use occ3d_core::formats::read_shown;
use occ3d_core::io::load_label;
use occ3d_core::label::OccLabel;
use occ3d_core::release::layout::{LABEL_FILE, truth_dir};
use occ3d_core::scene::CameraFrame;
use occ3d_render::layers::OFFICIAL_UNOBSERVED_FLOOR;
use occ3d_render::{Frame, Gpu, Layer, LayerOptions, View, render_still};

/// Render a label with no window and no display, on any adapter wgpu finds.
///
/// The input is a label file of any format `convert` knows, in its own classes and palette
/// (`labels.npz`, the three-file form, Waymo npz, OpenOcc, SurroundOcc, ...) or a nuScenes-layout
/// root with `--token`: then the label is `truth/<scene>/<token>/labels.npz` (or `--labels`) and
/// camera views composite the voxels over that keyframe's image. Colours are the taxonomy's
/// palette; voxels are shaded per face with thin dark edges; x points up the bird's-eye image and
/// y to its left. `--panels` draws semantics | LiDAR mask | camera mask side by side like the
/// official figure. Set WGPU_BACKEND=vulkan or gl to choose the backend.
#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// Label file, or a nuScenes-layout root (with --token).
    pub input: PathBuf,
    /// Sample token of the keyframe to render (nuScenes-layout roots).
    #[arg(long)]
    pub token: Option<String>,
    /// Label file to draw instead of the root's truth for --token.
    #[arg(long)]
    pub labels: Option<PathBuf>,
    /// View: persp (orbit camera), bev (orthographic top-down) or camera:CAM_FRONT (any channel).
    #[arg(long, default_value = "persp")]
    pub view: String,
    /// Layer: semantics, lidar-mask (unobserved grey), camera-mask (LiDAR-only white) or flow
    /// (hue by direction, brighter faster; still voxels grey).
    #[arg(long, value_enum, default_value_t = Layer::Semantics)]
    pub layer: Layer,
    /// The three official panels side by side (semantics | LiDAR mask | camera mask).
    #[arg(long)]
    pub panels: bool,
    /// Image size WIDTHxHEIGHT (camera views use the image's own size).
    #[arg(long, default_value = "1280x720")]
    pub size: String,
    /// Orbit: direction from the target to the eye, degrees (180 = from behind).
    #[arg(long, default_value_t = 180.0)]
    pub yaw: f64,
    /// Orbit: eye elevation, degrees (90 = straight down).
    #[arg(long, default_value_t = 80.0)]
    pub pitch: f64,
    /// Orbit: eye distance in metres.
    #[arg(long, default_value_t = 100.0)]
    pub distance: f64,
    /// Classes to hide, by name (comma-separated).
    #[arg(long, value_delimiter = ',')]
    pub hide: Vec<String>,
    /// Only draw z indices LO:HI (inclusive).
    #[arg(long)]
    pub z_range: Option<String>,
    /// Draw the difference against this label's semantics (added green, removed red,
    /// relabelled yellow).
    #[arg(long)]
    pub diff: Option<PathBuf>,
    /// Voxel opacity over the camera image (camera views).
    #[arg(long, default_value_t = 0.6)]
    pub opacity: f32,
    /// Do not draw the ego vehicle.
    #[arg(long)]
    pub no_ego: bool,
    /// Output PNG.
    #[arg(long)]
    pub out: PathBuf,
}

fn parse_pair<T: std::str::FromStr>(s: &str, sep: char, what: &str) -> Result<(T, T)> {
    let bad = || Error::Invalid(format!("{what} {s}: expected A{sep}B"));
    let (a, b) = s.split_once(sep).ok_or_else(bad)?;
    Ok((
        a.trim().parse().map_err(|_| bad())?,
        b.trim().parse().map_err(|_| bad())?,
    ))
}

fn load_rgba(frame: &CameraFrame, w: u32, h: u32) -> Result<Vec<u8>> {
    let img = frame.decode_image()?.to_rgba8();
    if img.dimensions() != (w, h) {
        return Err(Error::bad_file(
            &frame.image_path,
            format!(
                "image is {:?}, the calibration says {w}x{h}",
                img.dimensions()
            ),
        ));
    }
    Ok(img.into_raw())
}

pub fn run(a: RenderArgs) -> Result<()> {
    let (label, camera) = inputs(&a)?;
    let (mut w, mut h) = parse_pair::<u32>(&a.size, 'x', "--size")?;
    let view = match (a.view.as_str(), &camera) {
        ("persp", _) => View::Orbit {
            target: DVec3::ZERO,
            yaw_deg: a.yaw,
            pitch_deg: a.pitch,
            distance: a.distance,
            fov_y_deg: 50.0,
        },
        ("bev", _) => View::Bev {
            center: DVec3::ZERO,
            height_m: (label.grid.max()[0] - label.grid.min[0]) * 1.02,
        },
        (v, Some((cam, _))) if v.starts_with("camera:") => {
            w = cam.width;
            h = cam.height;
            View::Camera(cam.clone())
        }
        (v, None) if v.starts_with("camera:") => {
            return Err(Error::Invalid(format!(
                "--view {v} needs a nuScenes-layout root and --token (a label file has no cameras)"
            )));
        }
        (v, _) => {
            return Err(Error::Invalid(format!(
                "--view {v}: expected persp, bev or camera:CHANNEL"
            )));
        }
    };
    let mut options = LayerOptions {
        layer: a.layer,
        unobserved_free_layers: Some(OFFICIAL_UNOBSERVED_FLOOR),
        flow: label.flow.as_deref(),
        ..Default::default()
    };
    for name in &a.hide {
        let id = label.taxonomy().id_of(name).ok_or_else(|| {
            Error::Invalid(format!(
                "--hide {name}: no such class in {}",
                label.taxonomy().name
            ))
        })?;
        options.hidden_classes.push(id);
    }
    if let Some(z) = &a.z_range {
        options.z_range = Some(parse_pair::<usize>(z, ':', "--z-range")?);
    }
    let other = a.diff.as_ref().map(load_label).transpose()?;
    if let (Some(d), Some(other)) = (&a.diff, &other) {
        if other.grid.dims != label.grid.dims {
            return Err(Error::bad_file(
                d,
                format!(
                    "grid {:?} differs from the rendered label's {:?}",
                    other.grid.dims, label.grid.dims
                ),
            ));
        }
        options.diff_against = Some(&other.semantics);
    }
    let gpu = Gpu::headless()?;
    let overlay = match (&camera, &view) {
        (Some((cam, frame)), View::Camera(_)) => Some(load_rgba(frame, cam.width, cam.height)?),
        _ => None,
    };
    let layers = if a.panels {
        vec![Layer::Semantics, Layer::LidarMask, Layer::CameraMask]
    } else {
        vec![options.layer]
    };
    let frame = Frame {
        view: &view,
        width: w,
        height: h,
        background: [255; 4],
        ego: !a.no_ego && !matches!(view, View::Camera(_)),
        overlay: overlay.as_deref().map(|o| (o, a.opacity)),
        ids: false,
    };
    let image = render_still(&gpu, &label, &options, &layers, &frame)?;
    let out_w = image.width;
    occ3d_core::io::png::save_png(&a.out, out_w, h, &image.rgba)?;
    println!(
        "wrote {} ({out_w}x{h}, {} on {:?})",
        a.out.display(),
        gpu.info.name,
        gpu.info.backend
    );
    Ok(())
}

type CameraChoice = Option<(occ3d_core::geometry::PinholeCamera, CameraFrame)>;

fn inputs(a: &RenderArgs) -> Result<(OccLabel, CameraChoice)> {
    if a.input.is_file() || a.token.is_none() {
        return Ok((read_shown(&a.input, None)?.label, None));
    }
    let token = a.token.as_deref().expect("checked");
    let ds = open_scenes(&a.input, None)?;
    for name in ds.scene_names() {
        let seq = ds.sequence(&name)?;
        let Some(kf) = seq.keyframes.iter().find(|k| k.token == token) else {
            continue;
        };
        let label_path = a
            .labels
            .clone()
            .unwrap_or_else(|| truth_dir(&a.input, &seq.name, token).join(LABEL_FILE));
        let label = load_label(&label_path)?;
        let camera = match a.view.strip_prefix("camera:") {
            Some(channel) => {
                let cam = kf
                    .cameras
                    .iter()
                    .find(|c| c.camera.name == channel)
                    .ok_or_else(|| {
                        Error::Invalid(format!(
                            "keyframe {token} has no camera {channel} ({})",
                            kf.cameras
                                .iter()
                                .map(|c| c.camera.name.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ))
                    })?;
                Some((seq.camera_in_keyframe(kf, cam), cam.clone()))
            }
            None => None,
        };
        return Ok((label, camera));
    }
    Err(Error::bad_file(
        &a.input,
        format!("no keyframe with token {token}"),
    ))
}
