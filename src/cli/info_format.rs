//! `info` on the formats beside Occ3D's own: grid and frame, the class histogram in the
//! format's own classes, masks or ignored voxels, flow statistics and unused arrays.

use std::path::Path;

use occ3d_core::error::Result;
use occ3d_core::format::thousands;
use occ3d_core::formats::FormatLabel;

/// Flow statistics of a label: voxels that move, and their speeds (m/s).
#[derive(Debug, serde::Serialize)]
pub struct FlowStats {
    moving_voxels: u64,
    mean_speed: f64,
    max_speed: f64,
}

pub fn flow_stats(flow: &[[f32; 2]]) -> FlowStats {
    let speeds: Vec<f64> = flow
        .iter()
        .map(|v| (v[0] as f64).hypot(v[1] as f64))
        .filter(|&s| s > 0.0)
        .collect();
    FlowStats {
        moving_voxels: speeds.len() as u64,
        mean_speed: speeds.iter().sum::<f64>() / speeds.len().max(1) as f64,
        max_speed: speeds.iter().copied().fold(0.0, f64::max),
    }
}

/// The line of a label's flow statistics.
pub fn print_flow(f: &FlowStats) {
    println!(
        "flow: {} moving voxels, mean speed {:.2} m/s, max {:.2} m/s",
        thousands(f.moving_voxels),
        f.mean_speed,
        f.max_speed
    );
}

/// Prints `label` (read from `path`) as a table, or as JSON.
pub fn print(path: &Path, label: &FormatLabel, json: bool) -> Result<()> {
    let taxonomy = label.taxonomy();
    let hist = label.class_histogram();
    let count = |m: &Option<occ3d_core::Dense3<u8>>| m.as_ref().map(|m| m.count_nonzero() as u64);
    let flow = label.flow.as_deref().map(flow_stats);
    if json {
        let classes: Vec<_> = taxonomy
            .classes
            .iter()
            .map(|c| serde_json::json!({"id": c.id, "name": c.name, "voxels": hist[c.id as usize]}))
            .collect();
        let doc = serde_json::json!({
            "file": path, "format": label.format, "flavour": taxonomy.name,
            "frame": label.format.frame(), "grid": label.grid, "voxels": label.grid.len(),
            "occupied": label.occupied(), "free": hist[taxonomy.free_id() as usize],
            "mask_lidar": count(&label.mask_lidar), "mask_camera": count(&label.mask_camera),
            "ignored": count(&label.ignored), "flow": flow,
            "unused_arrays": label.unused_keys, "classes": classes,
        });
        println!("{}", serde_json::to_string_pretty(&doc).expect("json"));
        return Ok(());
    }
    println!("file:    {}", path.display());
    println!("format:  {} ({})", label.format, taxonomy.name);
    println!("frame:   {:?}", label.format.frame());
    println!("grid:    {}", label.grid);
    println!();
    println!("{:>3}  {:<22}{:>10}", "id", "class", "voxels");
    for c in taxonomy.classes {
        println!(
            "{:>3}  {:<22}{:>10}",
            c.id,
            c.name,
            thousands(hist[c.id as usize])
        );
    }
    println!();
    println!("occupied voxels: {}", thousands(label.occupied()));
    for (name, n) in [
        ("LiDAR-observed voxels", count(&label.mask_lidar)),
        ("camera-observed voxels", count(&label.mask_camera)),
        ("ignored voxels", count(&label.ignored)),
    ] {
        if let Some(n) = n {
            println!("{name}: {}", thousands(n));
        }
    }
    if label.mask_lidar.is_none() && label.mask_camera.is_none() {
        println!("masks: none in this format");
    }
    if let Some(f) = flow {
        print_flow(&f);
    }
    if !label.unused_keys.is_empty() {
        println!("not read: {}", label.unused_keys.join(", "));
    }
    Ok(())
}
