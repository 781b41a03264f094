//! `occ3d-studio check`: quality of generated labels, by 3D-2D consistency against the 2D
//! semantic masks, by label-free measures (held-out LiDAR agreement, dynamic trail rate,
//! temporal consistency of the static world) and, for synthetic scenes, against exact truth,
//! with the rank correlation of each measure with the truth.

use std::path::PathBuf;

use super::check_report::print_report;
use occ3d_core::error::Result;
use occ3d_core::quality::check::check_roots;

/// Check generated labels: 3D-2D consistency (paper Section 4.1), label-free measures and truth
/// quality, over one or more roots.
///
/// 3D-2D consistency, for every camera with a 2D mask: the 2D region of interest is everything
/// at or below the highest projected point of the keyframe's own LiDAR sweep in each image
/// column; each ROI pixel's ray finds the first occupied voxel, whose class is compared with the
/// pixel's. Prints per-class IoU, recall and precision and the mIoU, and per camera mIoU.
///
/// Label-free measures, per keyframe and per scene, on any root:
///
/// - held-out LiDAR agreement: returns the label was not built from (the keyframe's own sweep
///   when generated with `aggregation.hold_out_keyframe = true`, and the static points of the two
///   nearest sweeps beyond each end of the aggregation window) are cast from their sensor
///   through the label; the share of rays whose first occupied voxel lies within 1, 2 and 4 m of
///   the return, and the share of returns in free voxels;
/// - dynamic trail rate: of the voxels a moving annotated object's box swept at other times of
///   the scene (outside every box of the keyframe), the share filled with a class that is not
///   flat ground;
/// - temporal consistency: each keyframe's label is mapped through the ego poses onto the next
///   keyframe's; over the voxels both LiDAR masks observed, the static occupancy (flat classes,
///   manmade, vegetation) is compared as an IoU and the voxels static in both as a class
///   agreement.
///
/// Where the scene has `truth/`: per-class IoU and mIoU against the truth inside its camera mask
/// and overall, the geometric IoU, and for each measure its Spearman rank correlation with the
/// keyframes' truth mIoU (1: it orders keyframes exactly as the truth does). When several roots
/// label the same keyframes (one scene generated with different configurations), also how often
/// each measure prefers the label with the higher truth mIoU.
#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// Roots written by `generate` (each holding generation.json and gts/); the report, and its
    /// rank correlations, cover all of them.
    #[arg(required = true)]
    pub roots: Vec<PathBuf>,
    /// The nuScenes-layout scene root of every root (default: the one each generation.json
    /// records).
    #[arg(long)]
    pub scene_root: Option<PathBuf>,
    /// Write the full report, per keyframe rows included, as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

pub fn run(args: CheckArgs) -> Result<()> {
    let (report, taxonomy) = check_roots(&args.roots, args.scene_root.as_deref())?;
    print_report(&report, taxonomy);
    if let Some(path) = &args.json {
        let json = serde_json::to_string_pretty(&report).expect("serialisable");
        occ3d_core::io::npz::write_atomic(path, json.as_bytes())?;
    }
    Ok(())
}
