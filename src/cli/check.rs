//! `occ3d-studio check`: quality of generated labels, by 3D-2D consistency against the 2D
//! semantic masks, by the temporal consistency of the static world (no truth or masks needed)
//! and, for synthetic scenes, against exact truth.

use std::path::PathBuf;

use super::generate::open_source;
use super::quality_table::{print_consistency, print_truth};
use occ3d_core::error::{Error, Result};
use occ3d_core::io::load_label;
use occ3d_core::metrics::ConfusionMatrix;
use occ3d_core::pipeline::output::label_path;
use occ3d_core::quality::consistency::Labels3d;
use occ3d_core::quality::temporal::{TemporalAgreement, temporal_agreement};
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
///
/// Temporal consistency needs neither masks nor truth: each keyframe's label is mapped through
/// the ego poses onto the next keyframe's, and over the voxels both LiDAR masks observed, the
/// static occupancy (flat classes, manmade, vegetation) is compared as an IoU and the voxels
/// static in both as a class agreement. Printed per consecutive pair and per scene.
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
    temporal: Vec<TemporalPair>,
    truth: Option<TruthQuality>,
}

/// The temporal consistency of two consecutive keyframes.
#[derive(serde::Serialize)]
struct TemporalPair {
    scene: String,
    earlier: String,
    later: String,
    agreement: TemporalAgreement,
}

pub fn run(args: CheckArgs) -> Result<()> {
    let (ds, record) = open_source(&args.root, args.scene_root.as_deref())?;
    let taxonomy = &OCC3D_NUSCENES;
    let n = taxonomy.num_classes();
    let mut report = CheckReport {
        keyframes: 0,
        consistency: ConfusionMatrix::new(n),
        per_camera: Vec::new(),
        temporal: Vec::new(),
        truth: None,
    };
    let truth_root = ds.root().join("truth");
    for name in ds.scene_names() {
        let seq = ds.sequence(name)?;
        let mut previous = None;
        for (kf, keyframe) in seq.keyframes.iter().enumerate() {
            let path = label_path(&args.root, name, &keyframe.token);
            if !path.is_file() {
                previous = None;
                continue;
            }
            let label = load_label(&path)?;
            let ego = seq.sweeps[keyframe.lidar].ego_to_global;
            if let Some((earlier, earlier_ego, token)) = previous.take() {
                let to_later = ego.inverse().compose(&earlier_ego);
                report.temporal.push(TemporalPair {
                    scene: name.to_string(),
                    earlier: token,
                    later: keyframe.token.clone(),
                    agreement: temporal_agreement(taxonomy, &earlier, &label, &to_later),
                });
            }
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
            previous = Some((label, ego, keyframe.token.clone()));
        }
    }
    if report.keyframes == 0 {
        return Err(Error::bad_file(
            &args.root,
            "no generated keyframe of the source scenes found under gts/",
        ));
    }
    if report.per_camera.is_empty() {
        println!(
            "3D-2D consistency: not computed for the {} keyframes: it needs 2D semantic masks \
             (semantic2d/<CHANNEL>/<sample_data token>.png under the dataroot), and no camera of theirs has one",
            report.keyframes
        );
    } else {
        println!("3D-2D consistency over {} keyframes", report.keyframes);
        print_consistency(&report.consistency, taxonomy);
        for (cam, h) in &report.per_camera {
            println!("  {cam:<18} mIoU {}", occ3d_core::format::percent(h.miou()));
        }
    }
    print_temporal(&report.temporal);
    if let Some(t) = &report.truth {
        print_truth(t, taxonomy);
    }
    if let Some(path) = &args.json {
        let json = serde_json::to_string_pretty(&report).expect("serialisable");
        occ3d_core::io::npz::write_atomic(path, json.as_bytes())?;
    }
    Ok(())
}

fn print_temporal(pairs: &[TemporalPair]) {
    if pairs.is_empty() {
        println!("temporal consistency: no two consecutive keyframes of a scene have labels");
        return;
    }
    let percent = occ3d_core::format::percent;
    println!("temporal consistency of the static world (voxels LiDAR-observed in both keyframes)");
    for scene in pairs
        .iter()
        .map(|p| p.scene.as_str())
        .collect::<std::collections::BTreeSet<_>>()
    {
        let mut total = TemporalAgreement::default();
        let of_scene: Vec<&TemporalPair> = pairs.iter().filter(|p| p.scene == scene).collect();
        for p in &of_scene {
            total.merge(&p.agreement);
        }
        println!(
            "  {scene:<18} static IoU {}, class agreement {} ({} keyframe pairs)",
            percent(total.static_iou()),
            percent(total.class_agreement()),
            of_scene.len()
        );
        for p in of_scene {
            println!(
                "    {} -> {}  static IoU {}, class agreement {}",
                p.earlier,
                p.later,
                percent(p.agreement.static_iou()),
                percent(p.agreement.class_agreement())
            );
        }
    }
}
