//! `occ3d-studio eval`: the official mIoU (and optionally RayIoU) of predictions against ground
//! truth.

use std::path::PathBuf;

use indicatif::{ProgressBar, ProgressStyle};

use occ3d_core::error::Result;
use occ3d_core::eval::{EvalOptions, EvalReport, MaskKind, evaluate};
use occ3d_core::format::percent;
use occ3d_core::metrics::distance_bands::{BANDS, band_name};
use occ3d_core::metrics::rayiou::{RayConvention, THRESHOLDS};

/// Score predictions against Occ3D ground truth with the official challenge metric.
///
/// One dataset-level confusion matrix is summed over all voxels of all frames where the mask is
/// set; per-class IoU and mIoU (the mean over all classes but free, NaN classes skipped) are
/// printed with 2 decimals as the official script does. The ground truth is a release root
/// (holding `gts/<scene>/<token>/labels.npz`), a `gts` folder, or one `labels.npz`. Predictions
/// are found by sample token: `<token>.npz` anywhere below `--pred`, or the same tree layout
/// (`<scene>/<token>/labels.npz`); their array may be named `semantics`, `arr_0` or `pred`.
#[derive(clap::Args, Debug)]
pub struct EvalArgs {
    /// Ground truth: release root, gts folder or a single labels.npz.
    #[arg(long)]
    pub gt: PathBuf,
    /// Predictions: folder of <token>.npz (or the gts tree layout) or a single file.
    #[arg(long)]
    pub pred: PathBuf,
    /// Voxels to score: camera (official), lidar, or none (all voxels).
    #[arg(long, value_enum, default_value_t = MaskKind::Camera)]
    pub mask: MaskKind,
    /// Score the frames that have predictions instead of failing on missing ones.
    #[arg(long)]
    pub allow_missing: bool,
    /// Also compute RayIoU at 1, 2 and 4 m (SparseOcc's ray-based metric).
    ///
    /// Rays (39 pitches x 360 azimuths) start from up to 8 keyframe LiDAR positions of the
    /// frame's scene that lie within 39 m, taken from `annotations.json` in or above GT: each
    /// keyframe's own calibrated LiDAR when the file records it (this project's releases do),
    /// else the nuScenes LIDAR_TOP calibration (0.986, 0, 1.840) m in that keyframe's ego frame.
    /// Without `annotations.json` every frame gets that one fixed origin in its own ego frame.
    ///
    /// Convention in force: SparseOcc's own (`loaders/ray_metrics.py` and its CUDA ray caster
    /// at af4d9df), so the figures compare with published ones: origins and ray end points in
    /// float32 voxel units, the start voxel the truncated origin (a ray leaving it at once still
    /// hits it, at depth 0), ties between axes to the later axis, at most 1001 steps, float32
    /// depths. --rayiou-exact casts exactly instead.
    #[arg(long, verbatim_doc_comment)]
    pub rayiou: bool,
    /// RayIoU with exact float64 rays instead of SparseOcc's conventions (implies --rayiou).
    ///
    /// The start voxel is the one the ray runs through from its origin, and nothing is rounded
    /// to float32. NOT comparable with published RayIoU figures: on the nuScenes LiDAR origin,
    /// whose y = 0 is a voxel face, the rays towards -y start in another voxel.
    #[arg(long, verbatim_doc_comment)]
    pub rayiou_exact: bool,
    /// The predictions' format when it is not the ground truth's (openocc-v2): each is
    /// converted to the ground truth's grid and classes before scoring.
    #[arg(long, value_parser = occ3d_core::formats::Format::parse)]
    pub pred_format: Option<occ3d_core::formats::Format>,
    /// Also compute the CVPR 2023 challenge's F-score of occupied voxels (precision and recall
    /// of voxel centres within 0.4 m, in the chosen mask), the mean over frames.
    #[arg(long)]
    pub fscore: bool,
    /// Also report mIoU by horizontal distance of the voxel from the ego vehicle: 0-20, 20-30,
    /// 30-40 m and the grid's corners beyond.
    #[arg(long)]
    pub by_distance: bool,
    /// Write the full-precision report (per-class IoU, confusion matrix) as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Draw the confusion matrix (rows ground truth, columns prediction, shaded by share of
    /// the row) as DIR/confusion.png, and with --by-distance one per band
    /// (DIR/confusion_0-20m.png, ...).
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
}

pub fn run(args: EvalArgs) -> Result<()> {
    let bar = ProgressBar::new(0);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} frames {per_sec} eta {eta}")
            .expect("template"),
    );
    let options = EvalOptions {
        mask: args.mask,
        allow_missing: args.allow_missing,
        ray_iou: match (args.rayiou, args.rayiou_exact) {
            (_, true) => Some(RayConvention::Exact),
            (true, false) => Some(RayConvention::SparseOcc),
            (false, false) => None,
        },
        pred_format: args.pred_format,
        fscore: args.fscore,
        by_distance: args.by_distance,
    };
    let report = evaluate(&args.gt, &args.pred, options, &|total| {
        bar.set_length(total as u64);
        bar.inc(1);
    });
    bar.finish_and_clear();
    let report = report?;
    print_report(&report);
    if let Some(path) = &args.json {
        let json = report_json(&report);
        occ3d_core::io::npz::write_atomic(path, json.as_bytes())?;
    }
    if let Some(dir) = &args.plot {
        write_plots(dir, &report)?;
    }
    Ok(())
}

/// The confusion matrices of `r` as PNGs in `dir`.
fn write_plots(dir: &std::path::Path, r: &EvalReport) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| occ3d_core::error::Error::io(dir, e))?;
    let colours: Vec<[u8; 3]> = r
        .gt_format
        .taxonomy()
        .classes
        .iter()
        .map(|c| c.color)
        .collect();
    let mut plots = vec![(
        "confusion.png".to_string(),
        format!("{} frames, {} mask", r.frames, mask_name(r.mask)),
        &r.confusion,
    )];
    if let Some(bands) = &r.by_distance {
        for (&(lo, hi), cm) in BANDS.iter().zip(&bands.confusion) {
            let band = band_name((lo, hi));
            plots.push((format!("confusion_{band}m.png"), format!("{band} m"), cm));
        }
    }
    for (file, what, cm) in plots {
        let title = format!("Rows: ground truth, columns: prediction, % of each row. {what}");
        let (w, h, rgba) =
            occ3d_core::eval::plot::confusion_png(cm, &r.class_names, &colours, &title);
        let path = dir.join(&file);
        occ3d_core::io::png::save_png(&path, w, h, &rgba)?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

fn print_report(r: &EvalReport) {
    let iou = r.confusion.iou();
    let scored = r.class_names.len() - 1;
    if !r.missing.is_empty() {
        println!("skipped {} frames without a prediction", r.missing.len());
    }
    for (name, v) in r.class_names.iter().zip(&iou).take(scored) {
        println!("===> {name} - IoU = {}", percent(v.map(|v| v * 100.0)));
    }
    println!(
        "===> mIoU of {} samples ({} mask): {}",
        r.frames,
        mask_name(r.mask),
        percent(r.confusion.miou())
    );
    if let Some(rays) = &r.ray_iou {
        let per = rays.per_threshold();
        println!(
            "===> RayIoU ({} rays): {} rays kept from {} origins",
            convention_name(r),
            r.ray_frames.iter().map(|f| f.rays_kept).sum::<u64>(),
            r.ray_frames.iter().map(|f| f.origins.len()).sum::<usize>()
        );
        for (t, v) in THRESHOLDS.iter().zip(&per) {
            println!("===> RayIoU@{t} = {}", percent(*v));
        }
        println!("===> RayIoU = {}", percent(rays.ray_iou()));
    }
    if let Some(bands) = &r.by_distance {
        for (&(lo, hi), cm) in BANDS.iter().zip(&bands.confusion) {
            println!(
                "===> mIoU {} m: {}",
                band_name((lo, hi)),
                percent(cm.miou())
            );
        }
    }
    if let Some((accuracy, completeness, f)) = r.fscore.as_ref().and_then(|s| s.means()) {
        println!("===> F-score = {f:.4} (accuracy {accuracy:.4}, completeness {completeness:.4})");
    }
    if let Some(flow) = r.flow_scores() {
        let number = |v: Option<f64>| v.map_or("nan".to_string(), |v| format!("{v:.4}"));
        for (name, ave) in r.class_names.iter().zip(&flow.ave) {
            if ave.is_some() {
                println!("===> {name} - AVE = {} m/s", number(*ave));
            }
        }
        println!("===> mAVE = {} m/s", number(flow.mave));
        println!("===> Occ score = {}", number(flow.occ_score));
    }
}

fn convention_name(r: &EvalReport) -> &'static str {
    match r.ray_convention {
        Some(RayConvention::Exact) => "exact",
        _ => "SparseOcc",
    }
}

fn mask_name(m: MaskKind) -> &'static str {
    match m {
        MaskKind::Camera => "camera",
        MaskKind::Lidar => "lidar",
        MaskKind::None => "no",
    }
}

fn report_json(r: &EvalReport) -> String {
    let iou = r.confusion.iou();
    let per_class: serde_json::Map<String, serde_json::Value> = r
        .class_names
        .iter()
        .zip(&iou)
        .take(r.class_names.len() - 1)
        .map(|(n, v)| (n.clone(), serde_json::json!(v.map(|v| v * 100.0))))
        .collect();
    let rays = r.ray_iou.as_ref().map(|c| {
        serde_json::json!({
            "thresholds_m": THRESHOLDS, "per_threshold": c.per_threshold(), "ray_iou": c.ray_iou(),
            "per_class": c.iou(), "counts": c, "convention": r.ray_convention,
            "frames": r.ray_frames,
        })
    });
    let doc = serde_json::json!({
        "frames": r.frames, "mask": r.mask, "missing": r.missing, "miou": r.confusion.miou(),
        "iou_per_class": per_class, "confusion_matrix": r.confusion.rows(), "class_names": r.class_names,
        "rayiou": rays, "gt_format": r.gt_format, "flow": r.flow_scores(),
        "by_distance": r.by_distance.as_ref().map(|b| {
            BANDS.iter().zip(&b.confusion).map(|(&(lo, hi), cm)| serde_json::json!({
                "band_m": band_name((lo, hi)), "min_m": lo, "max_m": hi.is_finite().then_some(hi),
                "miou": cm.miou(), "iou_per_class": cm.iou().iter().take(r.class_names.len() - 1)
                    .map(|v| v.map(|v| v * 100.0)).collect::<Vec<_>>(),
            })).collect::<Vec<_>>()
        }),
        "fscore": r.fscore.as_ref().map(|s| {
            let (accuracy, completeness, f_score) = s.means().unwrap_or((f64::NAN, f64::NAN, f64::NAN));
            serde_json::json!({"f_score": f_score, "accuracy": accuracy, "completeness": completeness, "sums": s})
        }),
    });
    serde_json::to_string_pretty(&doc).expect("json") + "\n"
}
