//! `occ3d-studio info`: grid, class histogram and mask counts of one label file.

use std::path::PathBuf;

use occ3d_core::error::Result;
use occ3d_core::format::thousands;
use occ3d_core::formats::{self, Format};
use occ3d_core::io::load_label;

use super::info_format;

/// Print the grid, the per-class voxel histogram (with LiDAR- and camera-observed counts) and
/// the mask statistics of a label file.
///
/// Accepts an Occ3D-nuScenes `labels.npz`, a folder holding one, the older three-file form
/// (`semantics.npz`, `mask_lidar.npz`, `mask_camera.npz`) or an Occ3D-Waymo npz, and every
/// other format of `convert` (detected, or named with `--format`).
#[derive(clap::Args, Debug)]
pub struct InfoArgs {
    /// Label file or folder.
    pub path: PathBuf,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// The file's format, instead of detecting it: occ3d, occ3d-waymo, openocc-v1,
    /// openocc-v2, surroundocc, openoccupancy, semantickitti, uniocc.
    #[arg(long, value_parser = Format::parse)]
    pub format: Option<Format>,
}

pub fn run(args: InfoArgs) -> Result<()> {
    let format = match args.format {
        Some(f) => f,
        None => formats::detect(&args.path)?,
    };
    if !matches!(format, Format::Occ3d | Format::Occ3dWaymo) {
        let label = formats::read(&args.path, Some(format))?;
        return info_format::print(&args.path, &label, args.json);
    }
    let label = load_label(&args.path)?;
    let taxonomy = label.taxonomy();
    let hist = label.class_histogram();
    let lidar = label.masked_histogram(&label.mask_lidar);
    let camera = label.masked_histogram(&label.mask_camera);
    let n_lidar = label.mask_lidar.count_nonzero() as u64;
    let n_camera = label.mask_camera.count_nonzero() as u64;
    let free = taxonomy.free_id() as usize;
    let camera_outside_lidar = label
        .mask_camera
        .as_slice()
        .iter()
        .zip(label.mask_lidar.as_slice())
        .filter(|&(&c, &l)| c != 0 && l == 0)
        .count() as u64;
    let occupied_unobserved: u64 = (0..free).map(|c| hist[c] - lidar[c]).sum();
    let go_instances = label
        .go_instances
        .as_ref()
        .map(|g| g.as_slice().iter().copied().max().unwrap_or(0));
    let flow = label.flow.as_deref().map(info_format::flow_stats);
    if args.json {
        let classes: Vec<_> = taxonomy
            .classes
            .iter()
            .map(|c| {
                serde_json::json!({
                    "id": c.id, "name": c.name, "voxels": hist[c.id as usize],
                    "lidar_observed": lidar[c.id as usize], "camera_observed": camera[c.id as usize],
                })
            })
            .collect();
        let doc = serde_json::json!({
            "file": args.path, "flavour": taxonomy.name, "grid": label.grid,
            "voxels": label.grid.len(), "free": hist[free], "occupied": label.grid.len() as u64 - hist[free],
            "mask_lidar": n_lidar, "mask_camera": n_camera,
            "mask_camera_outside_lidar": camera_outside_lidar,
            "occupied_unobserved_by_lidar": occupied_unobserved,
            "go_instances": go_instances, "flow": flow, "classes": classes,
        });
        println!("{}", serde_json::to_string_pretty(&doc).expect("json"));
        return Ok(());
    }
    println!("file:    {}", args.path.display());
    println!("flavour: {}", taxonomy.name);
    println!("grid:    {}", label.grid);
    println!("voxels:  {}", thousands(label.grid.len() as u64));
    println!();
    println!(
        "{:>3}  {:<22}{:>10}{:>10}{:>10}",
        "id", "class", "voxels", "lidar", "camera"
    );
    for c in taxonomy.classes {
        let i = c.id as usize;
        println!(
            "{:>3}  {:<22}{:>10}{:>10}{:>10}",
            c.id,
            c.name,
            thousands(hist[i]),
            thousands(lidar[i]),
            thousands(camera[i])
        );
    }
    println!();
    let total = label.grid.len() as f64;
    println!("free voxels:            {}", thousands(hist[free]));
    println!(
        "occupied voxels:        {}",
        thousands(label.grid.len() as u64 - hist[free])
    );
    println!(
        "LiDAR-observed voxels:  {} ({:.2} %)",
        thousands(n_lidar),
        n_lidar as f64 / total * 100.0
    );
    println!(
        "camera-observed voxels: {} ({:.2} %)",
        thousands(n_camera),
        n_camera as f64 / total * 100.0
    );
    println!(
        "camera mask inside LiDAR mask: {}",
        if camera_outside_lidar == 0 {
            "yes".to_string()
        } else {
            format!("no ({} voxels outside)", thousands(camera_outside_lidar))
        }
    );
    println!(
        "occupied but LiDAR-unobserved: {}",
        thousands(occupied_unobserved)
    );
    if let Some(n) = go_instances {
        println!("general-object instances: {n}");
    }
    if let Some(f) = &flow {
        info_format::print_flow(f);
    }
    Ok(())
}
