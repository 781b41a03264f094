//! `occ3d-studio convert`: a label from one format to another (classes mapped, grid resampled
//! by voxel centre through the LiDAR extrinsic), with what the conversion lost.

use std::path::PathBuf;

use occ3d_core::error::Result;
use occ3d_core::format::thousands;
use occ3d_core::formats::{self, Format, LidarExtrinsic};

/// Convert a label file to another format. Lossy where grids or classes differ: each output
/// voxel takes the class of the input voxel its centre falls in; the report says how many
/// voxels a round trip back changes.
#[derive(clap::Args, Debug)]
pub struct ConvertArgs {
    /// The input label file (or folder), of any format `info` reads.
    pub input: PathBuf,
    /// The output format: occ3d, openocc-v1, openocc-v2, surroundocc, openoccupancy,
    /// semantickitti (occ3d-waymo and semantickitti from themselves only).
    #[arg(long, value_parser = Format::parse)]
    pub to: Format,
    /// The output file (SemanticKITTI: the frame's path without extension, or any of its files).
    #[arg(long)]
    pub out: PathBuf,
    /// The input's format, instead of detecting it.
    #[arg(long, value_parser = Format::parse)]
    pub format: Option<Format>,
    /// The top LiDAR's pose in the ego frame, `tx,ty,tz,qw,qx,qy,qz`, for conversions between
    /// LiDAR-frame formats (SurroundOcc) and ego-frame ones (Occ3D, OpenOcc v2). Without it,
    /// the keyframe's LiDAR recorded in the root's annotations.json, else nuScenes' LIDAR_TOP
    /// with a warning.
    #[arg(long, value_parser = LidarExtrinsic::parse)]
    pub lidar_extrinsic: Option<LidarExtrinsic>,
}

pub fn run(args: ConvertArgs) -> Result<()> {
    let input = formats::read(&args.input, args.format)?;
    let extrinsic = match args.lidar_extrinsic {
        Some(given) => given,
        None if input.format.frame() != args.to.frame() => recorded_or_default(&args, &input)?,
        None => LidarExtrinsic::nuscenes_default(),
    };
    let (out, report) = formats::convert(&input, args.to, &extrinsic)?;
    formats::write(&args.out, &out)?;
    println!(
        "wrote {} ({}, {} occupied voxels) from {} ({})",
        args.out.display(),
        args.to,
        thousands(out.occupied()),
        args.input.display(),
        input.format
    );
    if report.losses.outside > 0 {
        println!(
            "{} output voxels lie outside the input grid: free, unobserved",
            thousands(report.losses.outside)
        );
    }
    if report.losses.ignored > 0 {
        println!(
            "{} output voxels come from a class {} ignores: free, unobserved",
            thousands(report.losses.ignored),
            input.taxonomy().name
        );
    }
    for (class, n) in &report.losses.unmapped {
        println!(
            "{} output voxels of class '{class}' have no {} class: written free",
            thousands(*n),
            out.taxonomy().name
        );
    }
    println!(
        "lossy: a round trip back to {} changes the class of {} of {} voxels",
        input.format,
        thousands(report.round_trip_changed),
        thousands(report.round_trip_voxels)
    );
    Ok(())
}

/// The LiDAR extrinsic of the input's keyframe from its root's `annotations.json`, or nuScenes'
/// default with a warning.
fn recorded_or_default(args: &ConvertArgs, input: &formats::FormatLabel) -> Result<LidarExtrinsic> {
    if let Some((extrinsic, path)) = LidarExtrinsic::from_annotations(&args.input)? {
        println!("LiDAR extrinsic of this keyframe from {}", path.display());
        return Ok(extrinsic);
    }
    eprintln!(
        "warning: {} and {} use different frames, no --lidar-extrinsic was given and no \
         annotations.json above the input records this keyframe's LiDAR: assuming nuScenes' \
         LIDAR_TOP (0.94 m forward, 1.84 m up, yaw -90 deg)",
        input.format, args.to
    );
    Ok(LidarExtrinsic::nuscenes_default())
}
