//! `occ3d-studio synth`: generate a synthetic driving scene in the nuScenes layout or as a Waymo
//! Open Dataset segment.

use std::path::PathBuf;
use std::time::Instant;

use occ3d_core::error::{Error, Result};
use occ3d_core::format::thousands;
use occ3d_synth::realism::Realism;
use occ3d_synth::waymo::generate_waymo;
use occ3d_synth::{SynthConfig, generate_scenes};

/// Generate a synthetic driving sequence with exact ground truth, in the nuScenes v1.0 layout.
///
/// A procedural street (road with lanes, raised sidewalks and curbs, terrain, a parking pad,
/// buildings, walls, fences, trees, poles, signs, barriers, cones, parked and moving cars, a
/// truck, a bus, a trailer, a construction vehicle whose arm sticks out of its box, walking
/// pedestrians, cyclists, motorcycles and unlabelled general objects; optionally dark or glassy
/// surfaces, unannotated movers, a lagging camera and thin structures) is driven through by a car
/// with a 32-beam spinning LiDAR and six cameras. Writes `v1.0-mini/*.json`, `samples/`,
/// `sweeps/`, `lidarseg/`, `semantic2d/<camera>/<token>.png` (Occ3D ids, 255 = sky),
/// `truth/<scene>/<token>/labels.npz` (exact occupancy and masks from true lines of sight) and
/// `synth-report.json`. The same options always give byte-identical files.
///
/// With `--format waymo` the car carries the Waymo rig (a 64-beam TOP LiDAR, five cameras) and
/// the drive is written as a Waymo Open Dataset v1 segment,
/// `segment-synth-<seed>_with_camera_labels.tfrecord` (range images with per-pixel poses, camera
/// JPEGs, laser boxes, 3D segmentation labels at 2 Hz), with Occ3D-Waymo truth per frame in
/// `truth/<segment>/<timestamp>/` (`labels.npz` on the 0.4 m grid, `labels_fine.npz` on the 0.1 m
/// grid with `--fine-truth`, and the simulated points as `points.npy`).
#[derive(clap::Args, Debug)]
pub struct SynthArgs {
    /// Output folder (the nuScenes dataroot).
    #[arg(long)]
    pub out: PathBuf,
    /// Seed of the street layout, traffic and noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Scenes to write into the one dataroot, with seeds SEED, SEED+1, ... (a multi-scene root,
    /// as a nuScenes download is).
    #[arg(long, default_value_t = 1)]
    pub scenes: u64,
    /// Length of the drive in seconds (keyframes every 0.5 s).
    #[arg(long, default_value_t = 4.0)]
    pub seconds: f64,
    /// Layout of the output: a nuScenes v1.0 dataroot or a Waymo Open Dataset segment.
    #[arg(long, value_enum, default_value_t = Format::Nuscenes)]
    pub format: Format,
    /// LiDAR rate in Hz; even (keyframes are at 2 Hz). Default: nuScenes' 20, Waymo's 10.
    #[arg(long)]
    pub lidar_hz: Option<u32>,
    /// Sweeps on either side of a keyframe whose ideal rays define the truth LiDAR mask.
    #[arg(long, default_value_t = 10)]
    pub truth_window: usize,
    /// Write no truth labels (no `truth/`): for large roots that test scale (merge, review),
    /// where the exact occupancy, most of synth's time, is not needed. nuScenes layout only.
    #[arg(long, conflicts_with_all = ["fine_truth", "fine_truth_voxel"])]
    pub no_truth: bool,
    /// Waymo: also write the truth on the 0.1 m Occ3D-Waymo grid (1600x1600x64; slow, large).
    #[arg(long)]
    pub fine_truth: bool,
    /// Camera image size, WIDTHxHEIGHT (Waymo: the width of the front images; the heights follow
    /// the dataset's aspect ratios).
    #[arg(long, default_value = "800x450")]
    pub size: String,
    /// Move the sensor during each LiDAR sweep (motion distortion).
    #[arg(long)]
    pub lidar_motion: bool,
    /// LiDAR range noise, standard deviation in metres.
    #[arg(long, default_value_t = 0.02)]
    pub range_noise: f64,
    /// Probability that a LiDAR return is lost.
    #[arg(long, default_value_t = 0.03)]
    pub dropout: f64,
    /// Error of the recorded ego poses: translation sigma in metres.
    #[arg(long, default_value_t = 0.0)]
    pub pose_noise_m: f64,
    /// Error of the recorded ego poses: yaw sigma in degrees.
    #[arg(long, default_value_t = 0.0)]
    pub pose_noise_deg: f64,
    /// LiDAR-camera calibration error: rotation sigma of the recorded camera extrinsics, degrees.
    #[arg(long, default_value_t = 0.0)]
    pub calibration_error_deg: f64,
    /// LiDAR-camera calibration error: translation sigma of the recorded extrinsics, metres.
    #[arg(long, default_value_t = 0.0)]
    pub calibration_error_m: f64,
    /// Pedestrians' arm swing amplitude in degrees (non-rigid motion; 0 = rigid).
    #[arg(long, default_value_t = 25.0)]
    pub arm_swing: f64,
    /// Also write truth on a finer grid (`labels_fine.npz`) with this voxel size in metres.
    #[arg(long)]
    pub fine_truth_voxel: Option<f64>,
    /// Dark or glassy surfaces (a third of the vehicles, a quarter of the manmade objects): the
    /// probability that a LiDAR return on them is lost.
    #[arg(long, default_value_t = 0.0)]
    pub dark_dropout: f64,
    /// Dark or glassy surfaces: extra LiDAR range noise on them, standard deviation in metres.
    #[arg(long, default_value_t = 0.0)]
    pub dark_range_noise: f64,
    /// Moving objects nobody annotated (pedestrians, cars, cyclists in turn): aggregation smears
    /// them into trails.
    #[arg(long, default_value_t = 0)]
    pub unboxed_movers: usize,
    /// Each camera image is taken this many milliseconds after the timestamp it records.
    #[arg(long, default_value_t = 0.0)]
    pub camera_lag_ms: f64,
    /// Add bollards, thin sign posts and railings along both sidewalks.
    #[arg(long)]
    pub thin_structures: bool,
}

/// Output layouts of `synth`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// nuScenes v1.0 tables, sweeps and samples.
    Nuscenes,
    /// A Waymo Open Dataset v1 `.tfrecord` segment.
    Waymo,
}

fn parse_size(s: &str) -> Result<[u32; 2]> {
    let bad = || Error::Invalid(format!("--size {s}: expected WIDTHxHEIGHT, e.g. 800x450"));
    let (w, h) = s.split_once('x').ok_or_else(bad)?;
    Ok([w.parse().map_err(|_| bad())?, h.parse().map_err(|_| bad())?])
}

pub fn run(a: SynthArgs) -> Result<()> {
    let start = Instant::now();
    for line in write(&a)? {
        println!("{line}");
    }
    println!("done in {:.1} s", start.elapsed().as_secs_f64());
    Ok(())
}

/// `synth`'s options as a command line gives them, for the quality suite's scenes.
#[derive(clap::Parser, Debug)]
#[command(name = "synth", no_binary_name = true)]
struct SynthCommandLine {
    #[command(flatten)]
    args: SynthArgs,
}

/// `synth` with `options` (no `--out`) writing into `out`, or the first line of why not.
fn parse_options(
    options: &[String],
    out: &std::path::Path,
) -> std::result::Result<SynthArgs, String> {
    use clap::Parser;
    let mut line = vec!["--out".to_string(), out.display().to_string()];
    line.extend(options.iter().cloned());
    SynthCommandLine::try_parse_from(&line)
        .map(|c| c.args)
        .map_err(|e| {
            let text = e.to_string();
            let first = text.lines().next().unwrap_or_default();
            format!(
                "synth {}: {}",
                options.join(" "),
                first.trim_start_matches("error: ")
            )
        })
}

/// Whether `synth` takes `options` (no `--out`); the first line of why not.
pub fn check_options(options: &[String]) -> std::result::Result<(), String> {
    let args = parse_options(options, std::path::Path::new("."))?;
    parse_size(&args.size).map_err(|e| e.to_string())?;
    Ok(())
}

/// Writes the scene that `synth` with `options` (no `--out`) writes, into `out`, quietly.
pub fn write_with_options(options: &[String], out: &std::path::Path) -> Result<()> {
    let args = parse_options(options, out).map_err(Error::Invalid)?;
    write(&args).map(|_| ())
}

/// Writes the scene or segment; returns what was written, a line per scene.
fn write(a: &SynthArgs) -> Result<Vec<String>> {
    let config = SynthConfig {
        seed: a.seed,
        seconds: a.seconds,
        lidar_hz: a.lidar_hz.unwrap_or(match a.format {
            Format::Nuscenes => 20,
            Format::Waymo => 10,
        }),
        truth_window: a.truth_window,
        truth: !a.no_truth,
        image_size: parse_size(&a.size)?,
        lidar_motion: a.lidar_motion,
        range_noise: a.range_noise,
        dropout: a.dropout,
        pose_noise: [a.pose_noise_m, a.pose_noise_deg],
        calibration_error: [a.calibration_error_deg, a.calibration_error_m],
        arm_swing_deg: a.arm_swing,
        fine_truth_voxel: a.fine_truth_voxel,
        realism: Realism {
            dark_dropout: a.dark_dropout,
            dark_range_noise: a.dark_range_noise,
            unboxed_movers: a.unboxed_movers,
            camera_lag_ms: a.camera_lag_ms,
            thin_structures: a.thin_structures,
        },
    };
    if a.format == Format::Waymo {
        return synth_waymo(a, &config).map(|line| vec![line]);
    }
    if a.fine_truth {
        return Err(Error::Invalid(
            "--fine-truth is for --format waymo; nuScenes scenes take --fine-truth-voxel".into(),
        ));
    }
    let reports = generate_scenes(&config, a.scenes, &a.out)?;
    Ok(reports
        .iter()
        .map(|report| {
            let points: usize = report.keyframes.iter().map(|k| k.lidar_points).sum();
            format!(
                "wrote scene {} to {}: {} sweeps, {} keyframes ({} keyframe points, {} boxes), {:.1} MB",
                report.scene,
                a.out.display(),
                report.sweeps,
                report.keyframes.len(),
                thousands(points as u64),
                report.keyframes.iter().map(|k| k.boxes).sum::<usize>(),
                report.bytes as f64 / 1e6,
            )
        })
        .collect())
}

fn synth_waymo(a: &SynthArgs, config: &SynthConfig) -> Result<String> {
    if a.scenes != 1 || a.fine_truth_voxel.is_some() || a.no_truth {
        return Err(Error::Invalid(
            "--format waymo writes one segment on the Occ3D-Waymo grids: no --scenes, \
             --fine-truth-voxel or --no-truth"
                .into(),
        ));
    }
    let report = generate_waymo(config, a.fine_truth, &a.out)?;
    Ok(format!(
        "wrote segment {} to {}: {} frames ({} points, {} boxes, {} with 3D segmentation), {:.1} MB",
        report.segment,
        a.out.join(&report.file).display(),
        report.frames.len(),
        thousands(report.frames.iter().map(|f| f.points as u64).sum()),
        report.frames.iter().map(|f| f.boxes).sum::<usize>(),
        report.frames.iter().filter(|f| f.segmentation).count(),
        report.bytes as f64 / 1e6,
    ))
}
