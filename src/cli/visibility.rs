//! `occ3d-studio visibility`: recompute the LiDAR and camera masks of a label file from a point
//! set with sensor origins and, optionally, the cameras of a nuScenes keyframe or Waymo frame.

use std::path::PathBuf;
use std::time::Instant;

use occ3d_core::datasets::source::{find_keyframe, open_scenes};
use occ3d_core::error::{Error, Result};
use occ3d_core::geometry::PinholeCamera;
use occ3d_core::io::point_array::read_point_array;
use occ3d_core::io::{load_label, save_label};
use occ3d_core::pipeline::config::SplitConfig;
use occ3d_core::quality::single_frame_rays;
use occ3d_core::visibility::CameraVisibilityOptions;
use occ3d_core::visibility::recompute::{CameraInputs, recompute_masks};

use super::camera_caster::camera_caster;

/// Recompute `mask_lidar` and `mask_camera` of a label file and write the label with them.
///
/// The LiDAR mask (the paper's Algorithm 2) comes from a ray from each point's sensor origin to
/// the point: `--points P.npy --origins O.npy` (N x 3 float32 or float64, in the label's ego
/// frame, one origin per point), or, with `--scene-root` and `--token`, the keyframe's own
/// LIDAR_TOP sweep (the sensor's position as every ray's origin, the ego vehicle's own returns
/// left out; for a Waymo segment, the frame's TOP LiDAR first returns). A ray whose origin
/// equals its point marks only that voxel.
///
/// The camera mask (Algorithm 3) comes from the keyframe's cameras over the label's occupancy
/// when `--scene-root` and `--token` are given. Without them the file's camera observation is
/// kept, limited to what the new LiDAR mask observes.
///
/// The label is written atomically to `--out`; semantics and every other array stay as they
/// were.
#[derive(clap::Args, Debug)]
pub struct VisibilityArgs {
    /// The label file (labels.npz of Occ3D-nuScenes or Occ3D-Waymo).
    pub label: PathBuf,
    /// The points, an N x 3 .npy array in the label's ego frame.
    #[arg(long, requires = "origins")]
    pub points: Option<PathBuf>,
    /// The sensor origin of each point, an N x 3 .npy array.
    #[arg(long, requires = "points")]
    pub origins: Option<PathBuf>,
    /// A nuScenes-layout dataroot, or a Waymo segment or folder of them, holding the keyframe
    /// (for its cameras, and its own sweep when no points are given).
    #[arg(long, requires = "token")]
    pub scene_root: Option<PathBuf>,
    /// The keyframe's `sample` token (Waymo: the frame's timestamp in microseconds).
    #[arg(long, requires = "scene_root")]
    pub token: Option<String>,
    /// Cast one camera ray every this many pixels in each direction (1: every pixel).
    #[arg(long, default_value_t = 1)]
    pub pixel_stride: u32,
    /// Where to write the label with the new masks.
    #[arg(long)]
    pub out: PathBuf,
    /// Print the ray casting time apart from file IO.
    #[arg(long)]
    pub timings: bool,
    /// Cast the camera rays on a GPU (wgpu compute, f64 shaders); the masks are bit-identical
    /// to the CPU's, the default. Needs the keyframe's cameras (`--scene-root`, `--token`).
    #[arg(long, requires = "scene_root")]
    pub gpu: bool,
}

pub fn run(a: VisibilityArgs) -> Result<()> {
    if a.pixel_stride == 0 {
        return Err(Error::Invalid("--pixel-stride must be at least 1".into()));
    }
    let io_start = Instant::now();
    let mut label = load_label(&a.label)?;
    let keyframe = match (&a.scene_root, &a.token) {
        (Some(root), Some(token)) => Some(find_keyframe(open_scenes(root, None)?.as_ref(), token)?),
        _ => None,
    };
    let (points, origins) = match (&a.points, &a.origins, &keyframe) {
        (Some(p), Some(o), _) => {
            // Each read is a copy out of the page cache into fresh pages: one a core.
            let (points, origins) = rayon::join(|| read_point_array(p), || read_point_array(o));
            (points?, origins?)
        }
        (None, None, Some((seq, kf))) => single_frame_rays(seq, *kf, &SplitConfig::default())?,
        _ => {
            return Err(Error::Invalid(
                "give the rays: --points and --origins, or --scene-root and --token for the \
                 keyframe's own sweep"
                    .into(),
            ));
        }
    };
    let cameras: Option<Vec<PinholeCamera>> = keyframe.as_ref().map(|(seq, kf)| {
        let k = &seq.keyframes[*kf];
        k.cameras
            .iter()
            .map(|c| seq.camera_in_keyframe(k, c))
            .collect()
    });
    let io_ms = io_start.elapsed().as_secs_f64() * 1e3;
    let cast_by = camera_caster(a.gpu)?;
    let cast_start = Instant::now();
    let options = CameraVisibilityOptions {
        pixel_stride: a.pixel_stride,
    };
    let inputs = cameras.as_deref().map(|cameras| CameraInputs {
        cameras,
        options,
        cast_by: cast_by.as_ref(),
    });
    recompute_masks(&mut label, &points, &origins, inputs).map_err(|e| match e {
        Error::Invalid(m) => Error::Invalid(format!("{}: {m}", a.label.display())),
        other => other,
    })?;
    let cast_ms = cast_start.elapsed().as_secs_f64() * 1e3;
    let write_start = Instant::now();
    save_label(&a.out, &label)?;
    let write_ms = write_start.elapsed().as_secs_f64() * 1e3;
    let camera_note = match &cameras {
        Some(c) => format!("camera mask from {} cameras", c.len()),
        None => "camera mask: the file's, within the new LiDAR mask".into(),
    };
    println!(
        "wrote {}: {} rays, {} LiDAR-observed and {} camera-observed voxels ({camera_note})",
        a.out.display(),
        points.len(),
        label.mask_lidar.count_nonzero(),
        label.mask_camera.count_nonzero()
    );
    if a.timings {
        println!(
            "timings: ray casting {cast_ms:.1} ms, reading {io_ms:.1} ms, writing {write_ms:.1} ms"
        );
    }
    Ok(())
}
