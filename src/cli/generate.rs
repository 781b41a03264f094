//! `occ3d-studio generate`: run the label generation pipeline over nuScenes-layout scenes and
//! write an Occ3D release tree.

use std::path::{Path, PathBuf};
use std::time::Instant;

use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use rayon::prelude::*;

use occ3d_core::error::{Error, Result};
use occ3d_core::format::thousands;
use occ3d_core::io::save_label;
use occ3d_core::pipeline::config::UnlabelledRule;
use occ3d_core::pipeline::output::{
    GenerationRecord, label_path, relative, scene_infos, write_index,
};
use occ3d_core::pipeline::{KeyframeStats, PipelineConfig, Timings, generate_keyframe, prepare};
use occ3d_core::release::Annotations;
use occ3d_core::scene::nuscenes::NuScenes;

/// Generate Occ3D labels from a nuScenes-layout dataset (paper Section 3.3).
///
/// Per scene: dynamic/static split by the annotated boxes, multi-frame aggregation, KNN labels
/// for unlabelled sweeps, TSDF mesh and ground fitting, voxelisation, LiDAR and camera
/// visibility, image-guided refinement with the 2D masks (when the scene has them) and
/// general-object instances. Writes `gts/<scene>/<token>/labels.npz`, `annotations.json` and
/// `generation.json` under `--out`. Keyframes run in parallel; the output does not depend on the
/// thread count. A keyframe that fails is reported with its token and the others still complete.
#[derive(clap::Args, Debug)]
pub struct GenerateArgs {
    /// The nuScenes dataroot (holding v1.0-*/, samples/, sweeps/, lidarseg/).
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
    /// Print per-stage timings.
    #[arg(long)]
    pub timings: bool,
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
    let config = match &args.config {
        Some(p) => PipelineConfig::load(p)?,
        None => PipelineConfig::default(),
    };
    config.validate()?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.unwrap_or(0))
        .build()
        .map_err(|e| Error::Invalid(format!("--threads: {e}")))?;
    let (Some(root), Some(out)) = (&args.root, &args.out) else {
        return Err(Error::Invalid(
            "generate needs a dataset root and --out".into(),
        ));
    };
    pool.install(|| generate(&args, root, out, &config))
}

fn generate(args: &GenerateArgs, root: &Path, out: &Path, config: &PipelineConfig) -> Result<()> {
    let start = Instant::now();
    let ds = NuScenes::open(root, args.version.as_deref())?;
    for w in ds.warnings() {
        eprintln!("warning: {w}");
    }
    let names: Vec<String> = if args.scenes.is_empty() {
        ds.scene_names().into_iter().map(String::from).collect()
    } else {
        args.scenes.clone()
    };
    let multi = MultiProgress::new();
    let style = ProgressStyle::with_template("{prefix:>12} {bar:30} {pos}/{len} keyframes {msg}")
        .expect("template");
    let timings = Timings::default();
    let mut annotations = Annotations::default();
    let mut failures: Vec<String> = Vec::new();
    let mut written = 0usize;
    let mut totals = KeyframeStats::default();
    let mut per_keyframe = std::collections::BTreeMap::new();
    for name in &names {
        let seq = ds.sequence(name)?;
        for note in &seq.notes {
            eprintln!("warning: {note}");
        }
        let bar = multi.add(ProgressBar::new(seq.keyframes.len() as u64));
        bar.set_style(style.clone());
        bar.set_prefix(name.clone());
        bar.set_message("loading sweeps");
        let prep = prepare(&seq, config, &timings)?;
        bar.set_message("");
        let results: Vec<Result<(String, KeyframeStats)>> = (0..seq.keyframes.len())
            .into_par_iter()
            .map(|kf| {
                let token = &seq.keyframes[kf].token;
                let result = generate_keyframe(&prep, kf, config, &timings).and_then(|r| {
                    let path = label_path(out, name, token);
                    let dir = path.parent().expect("gts/<scene>/<token>");
                    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
                    timings.time("9 write", || save_label(&path, &r.label))?;
                    Ok((token.clone(), r.stats))
                });
                bar.inc(1);
                result.map_err(|e| Error::Invalid(format!("scene {name} keyframe {token}: {e}")))
            })
            .collect();
        bar.finish();
        for r in results {
            match r {
                Ok((token, s)) => {
                    written += 1;
                    add_stats(&mut totals, &s);
                    per_keyframe.insert(token, s);
                }
                Err(e) => failures.push(e.to_string()),
            }
        }
        annotations.val_split.push(name.clone());
        annotations
            .scene_infos
            .insert(name.clone(), scene_infos(&seq, out));
    }
    let record = GenerationRecord {
        source: relative(root, out),
        version: args.version.clone(),
        config: config.clone(),
        keyframes: per_keyframe,
    };
    write_index(out, &annotations, &record)?;
    println!(
        "wrote {written} keyframes of {} scenes to {} in {:.2} s ({} points aggregated, {} mesh and {} ground samples, {} voxels refined, {} general objects)",
        names.len(),
        out.display(),
        start.elapsed().as_secs_f64(),
        thousands(totals.points as u64),
        thousands(totals.mesh_samples as u64),
        thousands(totals.ground_samples as u64),
        thousands(totals.refined_voxels as u64),
        totals.general_objects,
    );
    if totals.unlabelled > 0 {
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
    if args.timings {
        print_timings(&timings, written.max(1));
    }
    if failures.is_empty() {
        return Ok(());
    }
    for f in &failures {
        eprintln!("failed: {f}");
    }
    Err(Error::Invalid(format!(
        "{} of {} keyframes failed (see above); the others were written",
        failures.len(),
        failures.len() + written
    )))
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

/// The generated root's source scene and its dataset, for `check` and the inspector.
pub fn open_source(root: &Path, scene_root: Option<&Path>) -> Result<(NuScenes, GenerationRecord)> {
    let record = GenerationRecord::load(root)?;
    let source = scene_root.map_or_else(|| record.source_root(root), Path::to_path_buf);
    Ok((NuScenes::open(&source, record.version.as_deref())?, record))
}
