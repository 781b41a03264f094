//! Tables of the quality subcommands (`check`, `ablate`).

use occ3d_core::format::percent;
use occ3d_core::metrics::ConfusionMatrix;
use occ3d_core::metrics::distance_bands::{BANDS, band_name};
use occ3d_core::quality::truth::TruthQuality;
use occ3d_core::taxonomy::Taxonomy;

fn pct(v: Option<f64>) -> String {
    percent(v.map(|v| v * 100.0))
}

/// Per-class IoU / recall / precision of a `hist[2D][3D]` matrix and its mIoU.
pub fn print_consistency(h: &ConfusionMatrix, taxonomy: &Taxonomy) {
    let (iou, rec, prec) = (h.iou(), h.recall(), h.precision());
    println!(
        "  {:<22} {:>7} {:>7} {:>9}",
        "class", "IoU", "recall", "precision"
    );
    for c in 0..taxonomy.num_scored() {
        if iou[c].is_none() {
            continue;
        }
        println!(
            "  {:<22} {:>7} {:>7} {:>9}",
            taxonomy.name(c as u8),
            pct(iou[c]),
            pct(rec[c]),
            pct(prec[c])
        );
    }
    println!("  mIoU {}", percent(h.miou()));
}

/// Truth quality: per-class IoU in the camera mask and overall, mIoUs, geometric IoU, and the
/// camera-mask mIoU per distance band.
pub fn print_truth(t: &TruthQuality, taxonomy: &Taxonomy) {
    println!("against truth");
    let (masked, all) = (t.in_camera_mask.iou(), t.overall.iou());
    println!("  {:<22} {:>12} {:>9}", "class", "camera mask", "overall");
    for c in 0..taxonomy.num_scored() {
        if masked[c].is_none() && all[c].is_none() {
            continue;
        }
        println!(
            "  {:<22} {:>12} {:>9}",
            taxonomy.name(c as u8),
            pct(masked[c]),
            pct(all[c])
        );
    }
    let (geo_all, geo_masked) = t.geometric_iou();
    println!(
        "  mIoU {} (camera mask), {} (overall); geometric IoU {} (camera mask), {} (overall)",
        percent(t.in_camera_mask.miou()),
        percent(t.overall.miou()),
        pct(geo_masked),
        pct(geo_all)
    );
    let bands: Vec<String> = BANDS
        .iter()
        .zip(&t.by_distance_in_camera_mask.confusion)
        .map(|(b, m)| format!("{} m {}", band_name(*b), percent(m.miou())))
        .collect();
    println!("  mIoU by distance (camera mask): {}", bands.join(", "));
}
