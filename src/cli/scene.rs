//! `occ3d-studio scene`: what a nuScenes-layout root holds and what `generate` will do with it.

use std::path::PathBuf;

use occ3d_core::error::{Error, Result};
use occ3d_core::format::thousands;
use occ3d_core::scene::describe::describe;
use occ3d_core::scene::nuscenes::NuScenes;

/// Describe a nuScenes-layout dataset root before generating from it.
///
/// Prints the table folder; each scene's keyframes, LIDAR_TOP rows listed and files present,
/// lidarseg labels, cameras with resolutions, images and 2D masks, and boxes by category; the
/// tables the root lacks; and what `generate` will do about each gap.
#[derive(clap::Args, Debug)]
pub struct SceneArgs {
    /// Dataset root (holding v1.0-*/ and samples/).
    pub root: PathBuf,
    /// Table folder under the root, when there are several v1.0-* folders.
    #[arg(long)]
    pub version: Option<String>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: SceneArgs) -> Result<()> {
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
