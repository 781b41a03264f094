//! `occ3d-studio scene`: what a nuScenes-layout root holds and what `generate` will do with it.

use std::path::PathBuf;

use occ3d_core::error::{Error, Result};
use occ3d_core::format::thousands;
use occ3d_core::scene::describe::describe;
use occ3d_core::scene::nuscenes::NuScenes;
use occ3d_core::waymo::describe::describe_segment;
use occ3d_core::waymo::segment::WaymoSegment;

/// Describe a nuScenes-layout dataset root, or a Waymo Open Dataset `.tfrecord` segment, before
/// generating from it.
///
/// Prints the table folder; each scene's keyframes, LIDAR_TOP rows listed and files present,
/// lidarseg labels, cameras with resolutions, images and 2D masks, and boxes by category; the
/// tables the root lacks; and what `generate` will do about each gap.
#[derive(clap::Args, Debug)]
pub struct SceneArgs {
    /// Dataset root (holding v1.0-*/ and samples/), or a Waymo segment `.tfrecord`.
    pub root: PathBuf,
    /// Table folder under the root, when there are several v1.0-* folders.
    #[arg(long)]
    pub version: Option<String>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: SceneArgs) -> Result<()> {
    if args.root.extension().is_some_and(|e| e == "tfrecord") {
        return describe_waymo(&args);
    }
    let ds = NuScenes::open(&args.root, args.version.as_deref())?;
    let summary = describe(&ds)?;
    if args.json {
        let text = serde_json::to_string_pretty(&summary)
            .map_err(|e| Error::Invalid(format!("JSON output: {e}")))?;
        println!("{text}");
        return Ok(());
    }
    println!("root        {}", summary.root.display());
    println!("tables      {}", summary.table_dir.display());
    let missing = if summary.missing_tables.is_empty() {
        "none".to_string()
    } else {
        summary.missing_tables.join(", ")
    };
    println!("missing     {missing}");
    println!(
        "lidarseg    {}",
        if summary.lidarseg { "yes" } else { "no" }
    );
    for s in &summary.scenes {
        println!();
        println!(
            "{}: {} keyframes, {} of {} {} files present, {} keyframes with lidarseg",
            s.name,
            s.keyframes,
            s.lidar_files_present,
            s.lidar_rows_listed,
            summary.lidar,
            s.keyframes_with_lidarseg
        );
        for c in &s.cameras {
            println!(
                "  {:<16} {}x{}  {} images, {} 2D masks",
                c.channel, c.resolution[0], c.resolution[1], c.images_present, c.masks
            );
        }
        let total: usize = s.boxes.values().sum();
        println!("  {} boxes:", thousands(total as u64));
        for (category, n) in &s.boxes {
            println!("    {category:<40} {n}");
        }
    }
    println!();
    if summary.plan.is_empty() {
        println!("generate: nothing missing");
    }
    for line in &summary.plan {
        println!("generate: {line}");
    }
    Ok(())
}

/// A Waymo Open Dataset segment file.
fn describe_waymo(args: &SceneArgs) -> Result<()> {
    let segment = WaymoSegment::open(&args.root)?;
    let s = describe_segment(&segment);
    if args.json {
        let text = serde_json::to_string_pretty(&s)
            .map_err(|e| Error::Invalid(format!("JSON output: {e}")))?;
        println!("{text}");
    } else {
        println!("segment     {}", s.path.display());
        println!("context     {}", s.context);
        let span = s.time_span_us.map_or(0.0, |[a, b]| (b - a) as f64 / 1e6);
        println!("frames      {} over {span:.1} s", s.frames);
        for l in &s.lidars {
            println!(
                "  LiDAR {:<11} {} frames with a first return, {} with a second, {} with 3D segmentation; beam inclinations {}",
                l.name,
                l.frames_with_return1,
                l.frames_with_return2,
                l.frames_with_segmentation,
                if l.beam_inclinations == 0 {
                    "uniform".to_string()
                } else {
                    format!("{} explicit", l.beam_inclinations)
                }
            );
        }
        for c in &s.cameras {
            println!(
                "  camera {:<11} {}x{}  {} images",
                c.name, c.resolution[0], c.resolution[1], c.images
            );
        }
        let total: usize = s.boxes.values().sum();
        println!("  {} laser boxes:", thousands(total as u64));
        for (kind, n) in &s.boxes {
            println!("    {kind:<12} {n}");
        }
    }
    for f in &s.failures {
        eprintln!("failed: {f}");
    }
    if s.failures.is_empty() {
        Ok(())
    } else {
        Err(Error::Invalid(format!(
            "{} of {} frames could not be read (see above)",
            s.failures.len(),
            s.failures.len() + s.frames
        )))
    }
}
