//! `occ3d-studio quality`: score label generation on the quality suite's synthetic scenes, whole
//! or one shard at a time, and write the suite's report.

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

use super::camera_caster::camera_caster;
use super::merge::print_suite_report;
use super::synth::{check_options, write_with_options};
use occ3d_core::batch::shard::Shard;
use occ3d_core::error::{Error, Result};
use occ3d_core::pipeline::PipelineConfig;
use occ3d_core::quality::suite::run::{RunOptions, SceneEvent, SuiteRun};
use occ3d_core::quality::suite::spec::{Split, SuiteScene, SuiteSpec};

/// The suite `quality` runs when given none.
const BUILT_IN_SUITE: &str = include_str!("../../assets/quality-suite.toml");

/// Score label generation on the quality suite: each scene is written by `synth`, generated
/// with the defaults (or `--config`), and scored against its exact truth inside the truth's
/// camera mask, as `check` scores it.
///
/// The report gives, per condition and split (tune seeds, on which defaults may be chosen, and
/// test seeds, only reported), the mean and worst scene truth mIoU, the whole-grid mIoU and the
/// geometric IoU; per class and per distance band the IoU of each condition's keyframes; and
/// each label-free measure's rank correlation with the truth. It is written as OUT/report.md and
/// OUT/report.json.
///
/// For a cluster, run one task per shard (`--shard I/N`, or a Slurm array / Kubernetes Indexed
/// Job, as `generate`), then `occ3d-studio merge OUT`. A scene whose record is current is kept,
/// so a resubmitted task redoes only what is missing; after changing the code, score into a new
/// folder or pass `--force`.
#[derive(clap::Args, Debug)]
pub struct QualityArgs {
    /// The run folder: suite.json, scenes/<name>/ (record.json, the generated labels), report.
    #[arg(long, required_unless_present = "list")]
    pub out: Option<PathBuf>,
    /// The suite file (TOML: [[condition]] with name, synth options, tune and test seeds;
    /// default: the built-in suite, assets/quality-suite.toml).
    #[arg(long)]
    pub suite: Option<PathBuf>,
    /// Only the scenes of this split.
    #[arg(long, value_enum)]
    pub split: Option<Split>,
    /// Only these scenes, by name (`<condition>-<seed>`, comma-separated).
    #[arg(long, value_delimiter = ',')]
    pub scenes: Vec<String>,
    /// Pipeline configuration (JSON or TOML) every scene is generated with.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// This task's share of the scenes, I/N (default: a scheduler's array index, else all).
    #[arg(long)]
    pub shard: Option<String>,
    /// Redo scenes whose record is current.
    #[arg(long)]
    pub force: bool,
    /// Keep each scene's synthetic dataroot (scenes/<name>/data) to inspect it.
    #[arg(long)]
    pub keep_data: bool,
    /// Print the scenes chosen and the `synth` options of each, and run nothing.
    #[arg(long)]
    pub list: bool,
}

pub fn run(args: QualityArgs) -> Result<()> {
    let (name, text) = match &args.suite {
        Some(p) => (
            p.display().to_string(),
            std::fs::read_to_string(p).map_err(|e| Error::io(p, e))?,
        ),
        None => ("the built-in suite".to_string(), BUILT_IN_SUITE.to_string()),
    };
    let spec = SuiteSpec::parse(&name, &text)?;
    let scenes = spec.select(args.split, &args.scenes)?;
    for s in &scenes {
        check_options(&s.synth_args)
            .map_err(|why| Error::bad_file(&name, format!("scene {}: {why}", s.name)))?;
    }
    if args.list {
        for s in &scenes {
            println!(
                "{:<28} {}  synth {}",
                s.name,
                s.split,
                s.synth_args.join(" ")
            );
        }
        return Ok(());
    }
    let Some(out) = args.out else {
        return Err(Error::Invalid(
            "quality: --out is needed to run the suite".into(),
        ));
    };
    let config = args
        .config
        .as_deref()
        .map(PipelineConfig::read_text)
        .transpose()?;
    let run = SuiteRun {
        spec,
        scenes,
        config,
    };
    let (shard, _) = Shard::of_task(args.shard.as_deref(), |k| std::env::var(k).ok())?;
    let caster = camera_caster(false)?;
    let mine = shard.take(&run.scenes).len();
    let done = AtomicUsize::new(0);
    let on_scene = |scene: &SuiteScene, event: SceneEvent<'_>| {
        let (r, how) = match event {
            SceneEvent::Started => {
                let k = done.load(Ordering::Relaxed) + 1;
                return eprintln!("scene {} ({k} of {mine}) ...", scene.name);
            }
            SceneEvent::Kept(r) => (r, "kept (record current)".to_string()),
            SceneEvent::Scored(r) => (r, format!("{:.0} s", r.seconds.total())),
        };
        done.fetch_add(1, Ordering::Relaxed);
        let miou = r.miou().map_or("-".into(), |v| format!("{v:.2}"));
        eprintln!("scene {}: truth mIoU {miou}, {how}", scene.name);
    };
    run.run(&RunOptions {
        out: &out,
        shard,
        force: args.force,
        keep_data: args.keep_data,
        cameras_cast_by: caster.as_ref(),
        synthesize: &|scene, out| write_with_options(&scene.synth_args, out),
        on_scene: &on_scene,
    })?;
    if !shard.is_whole() {
        eprintln!(
            "shard {shard} done; once every shard has finished, run: occ3d-studio merge {}",
            out.display()
        );
        return Ok(());
    }
    print_suite_report(&out)
}
