//! `occ3d-studio generate`: run the label generation pipeline over the scenes of a nuScenes
//! dataroot or of Waymo segments and write an Occ3D release tree.

use std::path::{Path, PathBuf};

use occ3d_core::batch::generate::{GenerateRequest, generate as run_generate};
use occ3d_core::batch::shard::Shard;
use occ3d_core::error::{Error, Result};
use occ3d_core::format::thousands;
use occ3d_core::pipeline::config::UnlabelledRule;
use occ3d_core::pipeline::{KeyframeStats, PipelineConfig, Timings};

use super::camera_caster::camera_caster;
use super::generate_progress::Reporter;
use super::merge::report_failures;

/// Generate Occ3D labels from a nuScenes-layout dataset or Waymo Open Dataset segments (paper
/// Section 3.3).
///
/// Per scene: dynamic/static split by the annotated boxes, multi-frame aggregation, KNN labels
/// for unlabelled sweeps, TSDF mesh and ground fitting, voxelisation, LiDAR and camera
/// visibility, image-guided refinement with the 2D masks (when the scene has them) and
/// general-object instances. Writes `gts/<scene>/<token>/labels.npz`, a record per scene under
/// `scenes/`, and `annotations.json` and `generation.json` under `--out`. Keyframes run in
/// parallel; the output does not depend on the thread count. A keyframe that fails is reported
/// with its token and the others still complete.
///
/// Given a `.tfrecord` segment or a folder of them, each segment is a scene and every frame a
/// keyframe (token: its timestamp), labelled in Occ3D-Waymo classes with the `infov` mask and
/// the frame's pose, from the TOP LiDAR's first returns, the laser boxes and the 3D segmentation
/// labels where a frame has them (KNN for the rest). Keys a `--config` leaves out (all of them
/// without one) take the defaults with the Occ3D-Waymo class names; the 0.4 m grid is the default, the 0.1 m grid a `grid` setting.
///
/// For a cluster, run one task per shard (`--shard I/N`, or a Slurm array / Kubernetes Indexed
/// Job, read from the environment) into the same `--out`, then `occ3d-studio merge OUT`. A scene
/// whose inputs and configuration are unchanged since its record was written is kept, so a
/// killed task is simply run again.
#[derive(clap::Args, Debug)]
pub struct GenerateArgs {
    /// The nuScenes dataroot (holding v1.0-*/, samples/, sweeps/, lidarseg/), or a Waymo
    /// segment (`.tfrecord`) or folder of segments.
    #[arg(required_unless_present = "print_config")]
    pub root: Option<PathBuf>,
    /// Scenes to generate (repeatable); all scenes when left out.
    #[arg(long = "scene")]
    pub scenes: Vec<String>,
    /// Output release root.
    #[arg(long, required_unless_present = "print_config")]
    pub out: Option<PathBuf>,
    /// Pipeline configuration, JSON or TOML (see docs/PIPELINE.md); defaults otherwise.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Table folder name, when the root holds several v1.0-* folders.
    #[arg(long)]
    pub version: Option<String>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// This task's share, I/N (0-based): scenes I, I+N, I+2N, ... of the run. Without it,
    /// SLURM_ARRAY_TASK_ID/COUNT or JOB_COMPLETION_INDEX with OCC3D_SHARD_COUNT; else all.
    #[arg(long)]
    pub shard: Option<String>,
    /// Regenerate scenes even when their record says the labels are current.
    #[arg(long)]
    pub force: bool,
    /// Also write flow labels: each voxel of an annotated object gets its box's velocity (m/s,
    /// ego frame, `[vx, vy]`), written as `flow` beside `semantics` as OpenOcc v2 lays it out
    /// (`flow.enabled` in the configuration).
    #[arg(long)]
    pub flow: bool,
    /// Progress as JSON lines on stdout instead of progress bars.
    #[arg(long)]
    pub json: bool,
    /// Print per-stage timings.
    #[arg(long)]
    pub timings: bool,
    /// Cast the camera-visibility rays on a GPU (wgpu compute, f64 shaders); the labels are
    /// bit-identical to the CPU's, the default.
    #[arg(long)]
    pub gpu: bool,
    /// Print the default configuration as JSON and exit.
    #[arg(long, exclusive = true)]
    pub print_config: bool,
}

pub fn run(args: GenerateArgs) -> Result<()> {
    if args.print_config {
        let json = serde_json::to_string_pretty(&PipelineConfig::default()).expect("serialisable");
        println!("{json}");
        return Ok(());
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.unwrap_or(0))
        .build()
        .map_err(|e| Error::Invalid(format!("--threads: {e}")))?;
    let (Some(root), Some(out)) = (&args.root, &args.out) else {
        return Err(Error::Invalid(
            "generate needs a dataset root and --out".into(),
        ));
    };
    pool.install(|| generate(&args, root, out))
}

fn generate(args: &GenerateArgs, root: &Path, out: &Path) -> Result<()> {
    let config = args
        .config
        .as_deref()
        .map(PipelineConfig::read_text)
        .transpose()?;
    let timings = Timings::default();
    let cameras_cast_by = camera_caster(args.gpu)?;
    let request = GenerateRequest {
        root,
        out,
        version: args.version.clone(),
        config,
        scenes: args.scenes.clone(),
        shard: Shard::of_task(args.shard.as_deref(), |k| std::env::var(k).ok())?,
        force: args.force,
        flow: args.flow,
        cameras_cast_by: cameras_cast_by.as_ref(),
        timings: &timings,
    };
    let reporter = Reporter::new(args.json);
    let summary = run_generate(&request, &|e| reporter.on(e)).map_err(|e| match e {
        Error::Invalid(m) if m.starts_with("scene ") => Error::Invalid(format!("--{m}")),
        other => other,
    })?;
    let merged = summary.merged.as_ref().map(|m| {
        let stats = &summary.stats;
        format!(
            "wrote {} keyframes of {} scenes to {} ({} points aggregated, {} mesh and {} ground samples, {} voxels refined, {} ground voxels relabelled, {} gaps filled, {} general objects)",
            m.keyframes,
            m.scenes,
            out.display(),
            thousands(stats.points as u64),
            thousands(stats.mesh_samples as u64),
            thousands(stats.ground_samples as u64),
            thousands(stats.refined_voxels as u64),
            thousands(stats.relabelled_ground as u64),
            thousands(stats.gaps_filled as u64),
            stats.general_objects,
        )
    });
    if merged.is_none() {
        eprintln!(
            "shard {} done; once every shard has finished, run: occ3d-studio merge {}",
            summary.shard,
            out.display()
        );
    }
    reporter.summary(&summary.totals, summary.seconds, merged.as_deref());
    if summary.stats.unlabelled > 0 {
        warn_unlabelled(&summary.stats, &summary.config);
    }
    let t = &summary.totals;
    if args.timings {
        print_timings(&timings, t.keyframes_written.max(1));
    }
    report_failures(&summary.failures, t.keyframes_written + t.keyframes_kept)
}

fn warn_unlabelled(totals: &KeyframeStats, config: &PipelineConfig) {
    let u = &config.unlabelled;
    let by_height = totals.labelled_by_rule - totals.painted;
    let height = format!(
        "{} labelled {} / {} by height above the local ground",
        thousands(by_height as u64),
        u.ground_class,
        u.other_class
    );
    let fate = match u.rule {
        UnlabelledRule::Drop => "dropped (unlabelled.rule = \"drop\")".to_string(),
        _ if totals.painted > 0 => format!(
            "{} painted from the 2D masks (unlabelled.rule = {}), {height} where no camera saw them",
            thousands(totals.painted as u64),
            if u.rule == UnlabelledRule::Auto {
                "auto: scenes with masks and no lidarseg"
            } else {
                "paint"
            }
        ),
        UnlabelledRule::Paint => format!("no camera saw them, so {height}"),
        UnlabelledRule::Auto => format!(
            "{height} (unlabelled.rule = auto paints from 2D masks only on scenes with masks and \
             no lidarseg)"
        ),
        UnlabelledRule::HeightSplit => format!("{height} (unlabelled.rule = height_split)"),
    };
    eprintln!(
        "warning: {} static points had no labelled neighbour within knn.max_distance (no \
         lidarseg labels, or sweeps far from the labelled keyframes): {fate}; per keyframe in \
         generation.json",
        thousands(totals.unlabelled as u64)
    );
}

fn print_timings(timings: &Timings, keyframes: usize) {
    println!("stage                     total s   per keyframe ms");
    let mut sum = 0.0;
    for (stage, secs, _) in timings.entries() {
        sum += secs;
        println!(
            "{stage:<24} {secs:>8.3} {:>16.1}",
            secs * 1e3 / keyframes as f64
        );
    }
    println!(
        "{:<24} {sum:>8.3} {:>16.1}",
        "all stages",
        sum * 1e3 / keyframes as f64
    );
}
