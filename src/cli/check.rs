//! `occ3d-studio check`: quality of generated labels, by 3D-2D consistency against the 2D
//! semantic masks and, for synthetic scenes, against exact truth.

use std::path::PathBuf;

use super::generate::open_source;
use super::quality_table::{print_consistency, print_truth};
use occ3d_core::error::{Error, Result};
use occ3d_core::io::load_label;
use occ3d_core::metrics::ConfusionMatrix;
use occ3d_core::pipeline::output::label_path;
use occ3d_core::quality::consistency::Labels3d;
use occ3d_core::quality::truth::TruthQuality;
use occ3d_core::quality::{keyframe_consistency, single_frame_points};
use occ3d_core::taxonomy::OCC3D_NUSCENES;

/// Check generated labels: 3D-2D consistency (paper Section 4.1) and truth quality.
///
/// For every keyframe under `<root>/gts` and every camera with a 2D mask: the 2D region of
/// interest is everything at or below the highest projected point of the keyframe's own LiDAR
/// sweep in each image column; each ROI pixel's ray finds the first occupied voxel, whose class is
/// compared with the pixel's. Prints per-class IoU, recall and precision and the mIoU, per camera
/// mIoU, and, where the scene has `truth/`, per-class IoU and mIoU against the truth inside its
/// camera mask and overall, and the geometric IoU.
#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// A root written by `generate` (holding generation.json and gts/).
    pub root: PathBuf,
    /// The nuScenes-layout scene root (default: the one recorded in generation.json).
    #[arg(long)]
    pub scene_root: Option<PathBuf>,
    /// Write the full report as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// The whole report.
#[derive(serde::Serialize)]
struct CheckReport {
    keyframes: usize,
    consistency: ConfusionMatrix,
    per_camera: Vec<(String, ConfusionMatrix)>,
    truth: Option<TruthQuality>,
}

pub fn run(args: CheckArgs) -> Result<()> {
    let (ds, record) = open_source(&args.root, args.scene_root.as_deref())?;
    let taxonomy = &OCC3D_NUSCENES;
    let n = taxonomy.num_classes();
    let mut report = CheckReport {
        keyframes: 0,
        consistency: ConfusionMatrix::new(n),
        per_camera: Vec::new(),
        truth: None,
    };
    let truth_root = ds.root().join("truth");
    for name in ds.scene_names() {
        let seq = ds.sequence(name)?;
        for (kf, keyframe) in seq.keyframes.iter().enumerate() {
            let path = label_path(&args.root, name, &keyframe.token);
            if !path.is_file() {
                continue;
            }
            let label = load_label(&path)?;
            let single = single_frame_points(&seq, kf, &record.config.split)?;
            let labels = Labels3d::Voxels {
                grid: &label.grid,
                semantics: &label.semantics,
            };
            for cam in keyframe_consistency(&seq, kf, taxonomy, labels, &single)? {
                report.consistency.merge(&cam.hist);
                match report.per_camera.iter_mut().find(|(c, _)| *c == cam.camera) {
                    Some((_, h)) => h.merge(&cam.hist),
                    None => report.per_camera.push((cam.camera, cam.hist)),
                }
            }
            let truth_path = truth_root
                .join(name)
                .join(&keyframe.token)
                .join("labels.npz");
            if truth_path.is_file() {
                let truth = load_label(&truth_path)?;
                report
                    .truth
                    .get_or_insert_with(|| TruthQuality::new(n))
                    .add(&label, &truth)?;
            }
            report.keyframes += 1;
        }
    }
    if report.keyframes == 0 {
        return Err(Error::bad_file(
            &args.root,
            "no generated keyframe of the source scenes found under gts/",
        ));
    }
    println!("3D-2D consistency over {} keyframes", report.keyframes);
    print_consistency(&report.consistency, taxonomy);
    for (cam, h) in &report.per_camera {
        println!("  {cam:<18} mIoU {}", occ3d_core::format::percent(h.miou()));
    }
    if let Some(t) = &report.truth {
        print_truth(t, taxonomy);
    }
    if let Some(path) = &args.json {
        let json = serde_json::to_string_pretty(&report).expect("serialisable");
        occ3d_core::io::npz::write_atomic(path, json.as_bytes())?;
    }
    Ok(())
}
