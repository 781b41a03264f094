//! `occ3d-studio generate`: run the label generation pipeline over the scenes of a nuScenes
//! dataroot or of Waymo segments and write an Occ3D release tree.

use std::path::{Path, PathBuf};
use std::time::Instant;

use occ3d_core::batch::merge::merge;
use occ3d_core::batch::run::{RunSettings, run_scene};
use occ3d_core::batch::shard::Shard;
use occ3d_core::error::{Error, Result};
use occ3d_core::format::thousands;
use occ3d_core::pipeline::config::UnlabelledRule;
use occ3d_core::pipeline::output::relative;
use occ3d_core::pipeline::{KeyframeStats, PipelineConfig, Timings};
use occ3d_core::scene::source::open_scenes;

use super::camera_caster::camera_caster;
use super::generate_progress::{Reporter, Totals};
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

/// The shard of `--shard`, else the scheduler's, else the whole run; with where it came from.
fn this_shard(flag: Option<&str>) -> Result<(Shard, &'static str)> {
    if let Some(text) = flag {
        return Ok((Shard::parse(text)?, "--shard"));
    }
    Ok(Shard::from_env(|k| std::env::var(k).ok())?.unwrap_or((Shard::WHOLE, "no shard given")))
}

fn generate(args: &GenerateArgs, root: &Path, out: &Path) -> Result<()> {
    let start = Instant::now();
    let (shard, shard_source) = this_shard(args.shard.as_deref())?;
    let ds = open_scenes(root, args.version.as_deref())?;
    for w in ds.warnings() {
        eprintln!("warning: {w}");
    }
    let config = match &args.config {
        Some(p) => PipelineConfig::load_for(p, ds.flavour())?,
        None => PipelineConfig::for_flavour(ds.flavour()),
    };
    config.validate()?;
    let config = &config;
    let known = ds.scene_names();
    let plan: Vec<String> = if args.scenes.is_empty() {
        known.clone()
    } else {
        args.scenes.clone()
    };
    if let Some(unknown) = plan.iter().find(|s| !known.contains(s)) {
        return Err(Error::Invalid(format!(
            "--scene {unknown}: no such scene in {} (it has {})",
            root.display(),
            known.join(", ")
        )));
    }
    let mine = shard.take(&plan);
    let reporter = Reporter::new(args.json);
    if !shard.is_whole() {
        reporter.shard(&shard.to_string(), shard_source, &mine, plan.len());
    }
    let timings = Timings::default();
    let cameras_cast_by = camera_caster(args.gpu)?;
    let settings = RunSettings {
        dataset: ds.as_ref(),
        out,
        config,
        plan: &plan,
        source: relative(root, out),
        version: args.version.clone(),
        force: args.force,
        timings: &timings,
        cameras_cast_by: cameras_cast_by.as_ref(),
    };
    let mut totals = Totals::default();
    let mut stats = KeyframeStats::default();
    let mut failures = Vec::new();
    for name in mine {
        let progress = reporter.scene(name);
        let outcome = run_scene(&settings, name, &|p| progress.on(p))?;
        progress.finish(&outcome);
        totals.add(&outcome);
        outcome
            .record
            .keyframes
            .values()
            .for_each(|s| add_stats(&mut stats, s));
        failures.extend(outcome.record.failures);
    }
    let merged = if shard.is_whole() {
        let m = merge(out)?;
        Some(format!(
            "wrote {} keyframes of {} scenes to {} ({} points aggregated, {} mesh and {} ground samples, {} voxels refined, {} general objects)",
            m.keyframes,
            m.scenes,
            out.display(),
            thousands(stats.points as u64),
            thousands(stats.mesh_samples as u64),
            thousands(stats.ground_samples as u64),
            thousands(stats.refined_voxels as u64),
            stats.general_objects,
        ))
    } else {
        eprintln!(
            "shard {shard} done; once every shard has finished, run: occ3d-studio merge {}",
            out.display()
        );
        None
    };
    reporter.summary(&totals, start.elapsed().as_secs_f64(), merged.as_deref());
    if stats.unlabelled > 0 {
        warn_unlabelled(&stats, config);
    }
    if args.timings {
        print_timings(&timings, totals.keyframes_written.max(1));
    }
    report_failures(&failures, totals.keyframes_written + totals.keyframes_kept)
}

fn warn_unlabelled(totals: &KeyframeStats, config: &PipelineConfig) {
    let fate = match config.unlabelled.rule {
        UnlabelledRule::HeightSplit => format!(
            "labelled {} / {} by height above the local ground (unlabelled.rule; per \
             keyframe in generation.json)",
            config.unlabelled.ground_class, config.unlabelled.other_class
        ),
        UnlabelledRule::Drop => "dropped (unlabelled.rule = \"drop\")".to_string(),
    };
    eprintln!(
        "warning: {} static points had no labelled neighbour within knn.max_distance (no \
         lidarseg labels, or sweeps far from the labelled keyframes): {fate}",
        thousands(totals.unlabelled as u64)
    );
}

fn add_stats(total: &mut KeyframeStats, s: &KeyframeStats) {
    total.points += s.points;
    total.unlabelled += s.unlabelled;
    total.labelled_by_rule += s.labelled_by_rule;
    total.mesh_samples += s.mesh_samples;
    total.ground_samples += s.ground_samples;
    total.refined_voxels += s.refined_voxels;
    total.general_objects += s.general_objects;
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
