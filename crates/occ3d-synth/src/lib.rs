//! Synthetic driving scenes with exact ground truth: a procedural street ([`world`]), a spinning
//! LiDAR ([`lidar`]) and six cameras ([`camera`]) ray cast against the same solids, exact
//! occupancy ([`truth`]), all written in the nuScenes v1.0 layout (`writer`) so that every
//! reader of nuScenes, ours and the official devkit, reads them.

pub mod bvh;
pub mod camera;
mod exact_label;
pub mod lidar;
pub mod realism;
pub mod rig;
pub mod solid;
mod tables_out;
pub mod truth;
pub mod waymo;
pub mod waymo_rig;
pub mod world;
mod writer;

use std::path::Path;

use glam::{DQuat, DVec3, Vec3};
use rayon::prelude::*;

use bvh::Bvh;
use exact_label::{TruthRig, exact_flow, exact_label};
use occ3d_core::error::{Error, Result};
use occ3d_core::geometry::{PinholeCamera, Pose};
use occ3d_core::grid::GridSpec;
use occ3d_core::label::{Flavour, OccLabel};
use occ3d_core::rng::Rng;
use realism::Realism;
use world::World;

pub use writer::SynthReport;

/// Everything that shapes a generated scene. Same config, same bytes.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SynthConfig {
    /// Seed of the street layout, traffic and sensor noise.
    pub seed: u64,
    /// Length of the drive in seconds.
    pub seconds: f64,
    /// LiDAR rate in Hz (nuScenes: 20); keyframes come at 2 Hz, so it must be even.
    pub lidar_hz: u32,
    /// Camera image width and height in pixels.
    pub image_size: [u32; 2],
    /// Move the sensor during each sweep (rolling-shutter-like LiDAR motion).
    pub lidar_motion: bool,
    /// LiDAR range noise (standard deviation, m).
    pub range_noise: f64,
    /// Probability that a LiDAR return is lost.
    pub dropout: f64,
    /// Error of the recorded ego poses: translation sigma (m) and yaw sigma (degrees).
    pub pose_noise: [f64; 2],
    /// Error of the recorded camera extrinsics: rotation sigma (degrees), translation sigma (m).
    pub calibration_error: [f64; 2],
    /// Amplitude of the pedestrians' arm swing in degrees (0 = rigid bodies).
    pub arm_swing_deg: f64,
    /// Also write truth on a finer grid with this voxel size (same range).
    pub fine_truth_voxel: Option<f64>,
    /// Sweeps on either side of a keyframe whose ideal rays define the truth LiDAR mask.
    pub truth_window: usize,
    /// Write the truth labels. Off for roots that only test scale: the exact occupancy is most of
    /// a scene's time. Left out of the report when on, so default scenes keep their bytes.
    #[serde(skip_serializing_if = "is_true")]
    pub truth: bool,
    /// Optional realism (dark surfaces, unboxed movers, camera lag, thin structures); left out
    /// of the report when all off, so default scenes keep their bytes.
    #[serde(skip_serializing_if = "Realism::is_off")]
    pub realism: Realism,
}

impl Default for SynthConfig {
    fn default() -> Self {
        SynthConfig {
            seed: 0,
            seconds: 4.0,
            lidar_hz: 20,
            image_size: [800, 450],
            lidar_motion: false,
            range_noise: 0.02,
            dropout: 0.03,
            pose_noise: [0.0, 0.0],
            calibration_error: [0.0, 0.0],
            arm_swing_deg: 25.0,
            fine_truth_voxel: None,
            truth_window: 10,
            truth: true,
            realism: Realism::default(),
        }
    }
}

impl SynthConfig {
    fn validate(&self) -> Result<()> {
        let bad = |m: &str| Err(Error::Invalid(format!("synth: {m}")));
        if !(self.seconds.is_finite() && self.seconds > 0.0 && self.seconds <= 60.0) {
            return bad("--seconds must be in (0, 60]");
        }
        if self.lidar_hz < 2 || !self.lidar_hz.is_multiple_of(2) || self.lidar_hz > 40 {
            return bad("--lidar-hz must be even, 2..40 (keyframes are at 2 Hz)");
        }
        if self.image_size.iter().any(|&s| !(16..=4096).contains(&s)) {
            return bad("image sides must be 16..4096 pixels");
        }
        let knobs = [
            self.range_noise,
            self.dropout,
            self.pose_noise[0],
            self.pose_noise[1],
            self.calibration_error[0],
            self.calibration_error[1],
            self.arm_swing_deg,
        ];
        let realism = self.realism.knobs();
        if knobs
            .iter()
            .chain(&realism)
            .any(|v| !v.is_finite() || *v < 0.0)
            || self.dropout >= 1.0
            || self.realism.dark_dropout > 1.0
        {
            return bad("noise knobs must be finite and non-negative, dropout below 1");
        }
        if self.realism.camera_lag_ms > 1000.0 || self.realism.unboxed_movers > 1000 {
            return bad("--camera-lag-ms must be at most 1000 and --unboxed-movers at most 1000");
        }
        if let Some(v) = self.fine_truth_voxel
            && GridSpec::from_range(GridSpec::OCC3D_NUSCENES.range(), [v; 3]).is_err()
        {
            return bad("--fine-truth-voxel must divide 80 m and 6.4 m (e.g. 0.2 or 0.1)");
        }
        if !self.truth && self.fine_truth_voxel.is_some() {
            return bad("a fine truth needs the truth: no --fine-truth-voxel with --no-truth");
        }
        Ok(())
    }
}

/// The synthetic street's frame placed in a "global" frame away from the origin, so that
/// readers must apply the poses.
fn street_to_global() -> Pose {
    Pose {
        rotation: DQuat::from_rotation_z(0.4),
        translation: DVec3::new(612.0, 1187.0, 0.0),
    }
}

/// One simulated LiDAR sweep.
struct SimSweep {
    time: f64,
    returns: Vec<lidar::Return>,
}

/// One simulated camera image.
struct SimImage {
    time: f64,
    rendered: camera::Rendered,
}

/// An annotated object at a keyframe, in the street frame.
struct SimBox {
    object: usize,
    pose: Pose,
    num_lidar_pts: u32,
}

/// One simulated keyframe.
struct SimKeyframe {
    sweep: usize,
    boxes: Vec<SimBox>,
    images: Vec<SimImage>,
    truth: Option<OccLabel>,
    fine_truth: Option<OccLabel>,
}

fn is_true(b: &bool) -> bool {
    *b
}

/// Everything a scene consists of before it is written.
struct Simulation {
    world: World,
    sweeps: Vec<SimSweep>,
    keyframes: Vec<SimKeyframe>,
    cameras: Vec<PinholeCamera>,
}

/// Generates the scene of `config` under `out` (created if needed) and reports what it wrote.
pub fn generate(config: &SynthConfig, out: &Path) -> Result<SynthReport> {
    Ok(generate_scenes(config, 1, out)?.remove(0))
}

/// Generates `count` scenes into one dataset root under `out`: scene `k` is the scene of
/// `config` with seed `config.seed + k`, and all share one set of tables, as the scenes of a
/// nuScenes download do. `synth-report.json` holds the config and one report per scene (for
/// one scene, its report alone, as it always did).
pub fn generate_scenes(config: &SynthConfig, count: u64, out: &Path) -> Result<Vec<SynthReport>> {
    config.validate()?;
    if !(1..=100).contains(&count) {
        return Err(Error::Invalid("synth: --scenes must be 1..100".into()));
    }
    let mut tables = tables_out::Tables::default();
    let mut reports = Vec::new();
    for k in 0..count {
        let scene = SynthConfig {
            seed: config.seed + k,
            ..config.clone()
        };
        let sim = simulate(&scene)?;
        reports.push(writer::write(&scene, &sim, out, &mut tables)?);
    }
    tables.write(&out.join("v1.0-mini"))?;
    let json = match reports.as_slice() {
        [report] => serde_json::json!({ "config": config, "report": report }),
        _ => serde_json::json!({ "config": config, "reports": reports }),
    };
    let text = serde_json::to_string_pretty(&json).expect("json");
    occ3d_core::io::npz::write_atomic(&out.join("synth-report.json"), text.as_bytes())?;
    Ok(reports)
}

/// The street of `config`, with its realism applied.
fn world_of(config: &SynthConfig) -> World {
    let mut world = World::generate(config.seed, config.seconds, config.arm_swing_deg);
    config
        .realism
        .apply(&mut world, config.seed, config.seconds);
    world
}

/// The LiDAR noise of `config`.
fn noise_of(config: &SynthConfig) -> lidar::Noise {
    lidar::Noise {
        range_sigma: config.range_noise,
        dropout: config.dropout,
        dark: config
            .realism
            .has_dark_surfaces()
            .then_some(lidar::DarkNoise {
                range_sigma: config.realism.dark_range_noise,
                dropout: config.realism.dark_dropout,
            }),
    }
}

/// Every sweep of the drive (`config.lidar_hz` of them a second, from time 0), scanned with
/// `pattern` from a LiDAR mounted at `sensor_to_ego`.
fn sweeps_of(
    config: &SynthConfig,
    world: &World,
    pattern: &dyn lidar::ScanPattern,
    sensor_to_ego: Pose,
) -> Vec<SimSweep> {
    let hz = config.lidar_hz as f64;
    let n_sweeps = (config.seconds * hz).round() as usize + 1;
    let noise = noise_of(config);
    (0..n_sweeps)
        .into_par_iter()
        .map(|i| {
            let time = i as f64 / hz;
            let bvh = Bvh::new(world.parts_at(time));
            let sensor_at = |f: f64| {
                let t = if config.lidar_motion {
                    time + f / hz
                } else {
                    time
                };
                world.ego.pose(t).compose(&sensor_to_ego)
            };
            let mut rng = Rng::new(mix(config.seed, 1, i as u64));
            SimSweep {
                time,
                returns: lidar::scan(&bvh, pattern, &sensor_at, Some((noise, &mut rng))),
            }
        })
        .collect()
}

fn simulate(config: &SynthConfig) -> Result<Simulation> {
    let world = world_of(config);
    let sweeps = sweeps_of(config, &world, &lidar::Hdl32, rig::lidar_to_ego());
    let n_sweeps = sweeps.len();
    let cameras = rig::cameras(config.image_size[0], config.image_size[1]);
    let per_key = (config.lidar_hz / 2) as usize;
    let keyframes = (0..n_sweeps)
        .step_by(per_key)
        .collect::<Vec<_>>()
        .into_par_iter()
        .map(|i| keyframe(config, &world, &sweeps, &cameras, i))
        .collect::<Result<Vec<_>>>()?;
    Ok(Simulation {
        world,
        sweeps,
        keyframes,
        cameras,
    })
}

/// Camera `c` fires `c * 8 ms` after the keyframe LiDAR, as nuScenes' cameras fire in turn.
fn image_time(keyframe_time: f64, c: usize) -> f64 {
    keyframe_time + 0.008 * c as f64
}

/// Objects farther than this from the ego get no box.
const ANNOTATION_RANGE: f64 = 60.0;

fn keyframe(
    config: &SynthConfig,
    world: &World,
    sweeps: &[SimSweep],
    cameras: &[PinholeCamera],
    i: usize,
) -> Result<SimKeyframe> {
    let time = sweeps[i].time;
    let ego = world.ego.pose(time);
    let lidar_pose = ego.compose(&rig::lidar_to_ego());
    let points_street: Vec<DVec3> = sweeps[i]
        .returns
        .iter()
        .map(|r| lidar_pose.transform_point(Vec3::from(r.point.xyz).as_dvec3()))
        .collect();
    let boxes = world
        .objects
        .iter()
        .enumerate()
        .filter_map(|(o, obj)| {
            let (a, pose) = obj.box_at(time)?;
            if (obj.pose(time).translation - ego.translation).length() > ANNOTATION_RANGE {
                return None;
            }
            let inv = pose.inverse();
            let num = points_street
                .iter()
                .filter(|p| a.contains_local(inv.transform_point(**p)))
                .count() as u32;
            Some(SimBox {
                object: o,
                pose,
                num_lidar_pts: num,
            })
        })
        .collect();
    let images = cameras
        .iter()
        .enumerate()
        .map(|(c, cam)| {
            let t = image_time(time, c);
            // A lagging camera records `t` but sees the world as it is later.
            let taken = t + config.realism.camera_lag_ms / 1000.0;
            // The cameras sit above the body and see nothing of the ego car.
            let ego_object = world.objects.len() as u32;
            let bvh = Bvh::new(
                world
                    .parts_at(taken)
                    .into_iter()
                    .filter(|p| p.object != ego_object)
                    .collect(),
            );
            SimImage {
                time: t,
                rendered: camera::render(&bvh, cam, &world.ego.pose(taken)),
            }
        })
        .collect();
    let truth = config
        .truth
        .then(|| {
            let mut label =
                truth_label(config, world, sweeps, cameras, i, GridSpec::OCC3D_NUSCENES)?;
            label.flow = Some(exact_flow(world, time, &label));
            Ok::<_, Error>(label)
        })
        .transpose()?;
    let fine_truth = match config.fine_truth_voxel {
        Some(v) => Some(truth_label(
            config,
            world,
            sweeps,
            cameras,
            i,
            GridSpec::from_range(GridSpec::OCC3D_NUSCENES.range(), [v; 3])
                .map_err(Error::Invalid)?,
        )?),
        None => None,
    };
    Ok(SimKeyframe {
        sweep: i,
        boxes,
        images,
        truth,
        fine_truth,
    })
}

/// The exact label of keyframe `i` (sweep index) on `grid`, from the ideal rays of the sweeps
/// within `truth_window` of it.
fn truth_label(
    config: &SynthConfig,
    world: &World,
    sweeps: &[SimSweep],
    cameras: &[PinholeCamera],
    i: usize,
    grid: GridSpec,
) -> Result<OccLabel> {
    let lo = i.saturating_sub(config.truth_window);
    let hi = (i + config.truth_window).min(sweeps.len() - 1);
    let directions = lidar::ScanPattern::directions(&lidar::Hdl32);
    let rig = TruthRig {
        flavour: Flavour::Nuscenes,
        class_of: &truth::nuscenes_class,
        cameras,
        sensors: sweeps[lo..=hi]
            .iter()
            .map(|s| world.ego.pose(s.time).compose(&rig::lidar_to_ego()))
            .collect(),
        directions: &directions,
        max_range: lidar::MAX_RANGE,
    };
    exact_label(world, sweeps[i].time, grid, &rig)
}

/// A seed for stream `kind`, item `i` of the scene seeded `seed`.
fn mix(seed: u64, kind: u64, i: u64) -> u64 {
    let mut r = Rng::new(
        seed ^ kind.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ i.wrapping_mul(0xd1b5_4a32_d192_ed03),
    );
    r.next_u64()
}
