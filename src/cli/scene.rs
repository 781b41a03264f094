//! `occ3d-studio scene`: what a nuScenes-layout root holds and what `generate` will do with it.

use std::path::PathBuf;

use occ3d_core::datasets::nuscenes::NuScenes;
use occ3d_core::datasets::nuscenes::describe::describe;
use occ3d_core::datasets::waymo::describe::{SegmentSummary, describe_segment};
use occ3d_core::datasets::waymo::segment::WaymoSegment;
use occ3d_core::datasets::waymo::sequence::segment_files;
use occ3d_core::error::{Error, Result};
use occ3d_core::format::thousands;

/// Describe a nuScenes-layout dataset root, or Waymo Open Dataset segments (a `.tfrecord` file
/// or a folder of them), before generating from it.
///
/// Prints the table folder; each scene's keyframes, LIDAR_TOP rows listed and files present,
/// lidarseg labels, cameras with resolutions, images and 2D masks, and boxes by category; the
/// tables the root lacks; and what `generate` will do about each gap.
#[derive(clap::Args, Debug)]
pub struct SceneArgs {
    /// Dataset root (holding v1.0-*/ and samples/), a Waymo segment `.tfrecord`, or a folder of
    /// segments.
    pub root: PathBuf,
    /// Table folder under the root, when there are several v1.0-* folders.
    #[arg(long)]
    pub version: Option<String>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: SceneArgs) -> Result<()> {
    if let Some(segments) = segment_files(&args.root)? {
        return describe_waymo(&segments, args.json);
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

/// The Waymo segments `root` names: itself when it is a `.tfrecord` file, the `.tfrecord` files
/// in it (sorted) when it is a folder of them; `None` otherwise.
/// Waymo Open Dataset segment files, each described in turn; a segment that cannot be opened
/// or has frames that fail is reported and the others still described.
fn describe_waymo(segments: &[PathBuf], json: bool) -> Result<()> {
    let mut summaries = Vec::new();
    let mut failures = Vec::new();
    for path in segments {
        match WaymoSegment::open(path) {
            Ok(segment) => summaries.push(describe_segment(&segment)),
            // One segment that does not open: its one-line error is the whole answer.
            Err(e) if segments.len() == 1 => return Err(e),
            Err(e) => failures.push(e.to_string()),
        }
    }
    if json {
        let value = if segments.len() == 1 && summaries.len() == 1 {
            serde_json::to_value(&summaries[0])
        } else {
            serde_json::to_value(&summaries)
        };
        let text = value
            .and_then(|v| serde_json::to_string_pretty(&v))
            .map_err(|e| Error::Invalid(format!("JSON output: {e}")))?;
        println!("{text}");
    } else {
        for s in &summaries {
            print_segment(s);
        }
    }
    let frames: usize = summaries.iter().map(|s| s.frames).sum();
    failures.extend(summaries.iter().flat_map(|s| s.failures.iter().cloned()));
    for f in &failures {
        eprintln!("failed: {f}");
    }
    if failures.is_empty() {
        Ok(())
    } else {
        Err(Error::Invalid(format!(
            "{} failures beside {frames} frames described (see above)",
            failures.len()
        )))
    }
}

fn print_segment(s: &SegmentSummary) {
    println!("segment     {}", s.path.display());
    println!("context     {}", s.context);
    let span = s.time_span_us.map_or(0.0, |[a, b]| (b - a) as f64 / 1e6);
    println!("frames      {} over {span:.1} s", s.frames);
    for l in &s.lidars {
        let beams = if l.beam_inclinations == 0 {
            "uniform".to_string()
        } else {
            format!("{} explicit", l.beam_inclinations)
        };
        println!(
            "  LiDAR {:<11} {} frames with a first return, {} with a second, {} with 3D segmentation; beam inclinations {beams}",
            l.name, l.frames_with_return1, l.frames_with_return2, l.frames_with_segmentation,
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
    println!();
}
