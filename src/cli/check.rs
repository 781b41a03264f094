//! `occ3d-studio check`: quality of generated labels, by 3D-2D consistency against the 2D
//! semantic masks, by label-free measures (held-out LiDAR agreement, dynamic trail rate,
//! temporal consistency of the static world) and, for synthetic scenes, against exact truth,
//! with the rank correlation of each measure with the truth.

use std::path::{Path, PathBuf};

use super::check_report::{CheckReport, KeyframeRow, TemporalPair, print_report};
use occ3d_core::error::{Error, Result};
use occ3d_core::io::load_label;
use occ3d_core::pipeline::output::{GenerationRecord, label_path, open_source};
use occ3d_core::quality::keyframe::KeyframeMeasures;
use occ3d_core::quality::label_free::SceneEvidence;
use occ3d_core::quality::temporal::temporal_agreement;
use occ3d_core::quality::truth::TruthQuality;
use occ3d_core::release::truth_label_path;
use occ3d_core::scene::source::SceneSource;
use occ3d_core::taxonomy::OCC3D_NUSCENES;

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
    let mut sources = Vec::new();
    for root in &args.roots {
        sources.push(open_source(root, args.scene_root.as_deref())?);
    }
    let taxonomy = sources
        .first()
        .map_or(&OCC3D_NUSCENES, |(ds, _)| ds.flavour().taxonomy());
    if let Some((i, _)) = sources
        .iter()
        .enumerate()
        .find(|(_, (ds, _))| ds.flavour().taxonomy() != taxonomy)
    {
        return Err(Error::Invalid(format!(
            "{}: its labels are not {} labels as those of {} are; check them apart",
            args.roots[i].display(),
            taxonomy.name,
            args.roots[0].display()
        )));
    }
    let mut report = CheckReport::new(taxonomy.num_classes());
    for (root, (ds, record)) in args.roots.iter().zip(&sources) {
        let before = report.rows.len();
        check_root(root, ds.as_ref(), record, &mut report)?;
        if report.rows.len() == before {
            return Err(Error::bad_file(
                root,
                "no generated keyframe of the source scenes found under gts/",
            ));
        }
    }
    report.finish();
    print_report(&report, taxonomy);
    if let Some(path) = &args.json {
        let json = serde_json::to_string_pretty(&report).expect("serialisable");
        occ3d_core::io::npz::write_atomic(path, json.as_bytes())?;
    }
    Ok(())
}

fn check_root(
    root: &Path,
    ds: &dyn SceneSource,
    record: &GenerationRecord,
    report: &mut CheckReport,
) -> Result<()> {
    let taxonomy = ds.flavour().taxonomy();
    let n = taxonomy.num_classes();
    for name in ds.scene_names() {
        let name = name.as_str();
        let seq = ds.sequence(name)?;
        let evidence = SceneEvidence::new(&seq, &record.config)?;
        let mut previous = None;
        for (kf, keyframe) in seq.keyframes.iter().enumerate() {
            let path = label_path(root, name, &keyframe.token);
            if !path.is_file() {
                previous = None;
                continue;
            }
            let label = load_label(&path)?;
            let ego = seq.sweeps[keyframe.lidar].ego_to_global;
            let temporal = previous.take().map(|(earlier, earlier_ego, token)| {
                let to_later = ego.inverse().compose(&earlier_ego);
                let agreement = temporal_agreement(taxonomy, &earlier, &label, &to_later);
                report.temporal.push(TemporalPair {
                    scene: name.to_string(),
                    earlier: token,
                    later: keyframe.token.clone(),
                    agreement,
                });
                agreement
            });
            let measures =
                KeyframeMeasures::of(taxonomy, (&seq, &evidence), kf, &record.config, &label)?;
            for cam in &measures.cameras {
                report.add_camera(&cam.camera, &cam.hist);
            }
            let truth_path = truth_label_path(ds.root(), name, &keyframe.token, label.grid.dims)?;
            let truth_miou = if let Some(truth_path) = truth_path {
                let mut one = TruthQuality::new(n);
                one.add(&label, &load_label(&truth_path)?)?;
                report.add_truth(&one);
                one.in_camera_mask.miou()
            } else {
                None
            };
            report.add_row(KeyframeRow {
                root: root.to_path_buf(),
                source: std::fs::canonicalize(ds.root()).unwrap_or_else(|_| ds.root().into()),
                scene: name.to_string(),
                keyframe: keyframe.token.clone(),
                consistency_miou: measures.consistency(n).miou(),
                label_free: measures.label_free,
                temporal_with_previous: temporal,
                truth_miou,
            });
            previous = Some((label, ego, keyframe.token.clone()));
        }
    }
    Ok(())
}
