//! How the report of `check` is printed.

use std::collections::BTreeSet;

use super::quality_table::{print_consistency, print_truth};
use occ3d_core::format::percent;
use occ3d_core::quality::check::{
    CheckReport, KeyframeRow, PAIR_MIN_TRUTH_GAP, PairedChoice, RankCorrelation, TemporalPair,
};
use occ3d_core::quality::lidar_agreement::{DEPTH_TOLERANCES_M, LidarAgreement};
use occ3d_core::quality::temporal::TemporalAgreement;
use occ3d_core::quality::trails::TrailCounts;
use occ3d_core::taxonomy::Taxonomy;

/// Prints the whole report.
pub fn print_report(report: &CheckReport, taxonomy: &Taxonomy) {
    if report.per_camera.is_empty() {
        println!(
            "3D-2D consistency: not computed for the {} keyframes: it needs 2D semantic masks \
             (semantic2d/<CHANNEL>/<sample_data token>.png under the dataroot), and no camera of theirs has one",
            report.rows.len()
        );
    } else {
        println!("3D-2D consistency over {} keyframes", report.rows.len());
        print_consistency(&report.consistency, taxonomy);
        for (cam, h) in &report.per_camera {
            println!("  {cam:<18} mIoU {}", percent(h.miou()));
        }
    }
    print_label_free(&report.rows);
    print_temporal(&report.temporal);
    if let Some(t) = &report.truth {
        print_truth(t, taxonomy);
        print_rank_correlation(&report.rank_correlation);
        print_paired_choice(&report.paired_choice);
    }
}

fn scenes<'a, T>(items: &'a [T], scene: impl Fn(&'a T) -> &'a str) -> BTreeSet<&'a str> {
    items.iter().map(scene).collect()
}

fn print_label_free(rows: &[KeyframeRow]) {
    let [a, b, c] = DEPTH_TOLERANCES_M;
    println!(
        "held-out LiDAR agreement (depth within {a}/{b}/{c} m, returns in free voxels) and \
         dynamic trail rate"
    );
    for scene in scenes(rows, |r| r.scene.as_str()) {
        let of_scene: Vec<&KeyframeRow> = rows.iter().filter(|r| r.scene == scene).collect();
        let (mut held_out, mut trails) = (LidarAgreement::default(), TrailCounts::default());
        for r in &of_scene {
            held_out.merge(&r.label_free.held_out);
            trails.merge(&r.label_free.trails);
        }
        println!("  {scene:<18} {}", label_free_line(&held_out, &trails));
        for r in of_scene {
            println!(
                "    {}  {} ({} held-out sweeps){}",
                r.keyframe,
                label_free_line(&r.label_free.held_out, &r.label_free.trails),
                r.label_free.held_out_sweeps,
                r.truth_miou.map_or(String::new(), |t| format!(
                    ", truth mIoU {}",
                    percent(Some(t))
                ))
            );
        }
    }
    if rows.iter().all(|r| r.label_free.held_out.rays == 0) {
        println!(
            "  no held-out returns: every sweep near each keyframe was aggregated into its label; \
             generate with aggregation.hold_out_keyframe = true to measure the agreement"
        );
    }
}

fn label_free_line(h: &LidarAgreement, t: &TrailCounts) -> String {
    let held_out = if h.rays == 0 {
        "no held-out returns".to_string()
    } else {
        format!(
            "{} rays: {}/{}/{}, in free {}",
            h.rays,
            percent(h.depth_agreement(0)),
            percent(h.depth_agreement(1)),
            percent(h.depth_agreement(2)),
            percent(h.free_rate()),
        )
    };
    format!(
        "{held_out}; trail rate {} of {} swept voxels",
        percent(t.rate()),
        t.swept
    )
}

fn print_temporal(pairs: &[TemporalPair]) {
    if pairs.is_empty() {
        println!("temporal consistency: no two consecutive keyframes of a scene have labels");
        return;
    }
    println!("temporal consistency of the static world (voxels LiDAR-observed in both keyframes)");
    for scene in scenes(pairs, |p| p.scene.as_str()) {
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

fn print_rank_correlation(rows: &[RankCorrelation]) {
    println!(
        "how each measure ranks keyframes by truth mIoU (Spearman rho; 1 = as the truth does)"
    );
    for r in rows {
        println!(
            "  {:<40} rho {:>6} over {} keyframes",
            r.measure,
            r.rho.map_or("n/a".to_string(), |v| format!("{v:.2}")),
            r.keyframes
        );
    }
}

fn print_paired_choice(rows: &[PairedChoice]) {
    if rows.iter().all(|r| r.pairs == 0) {
        return;
    }
    println!(
        "which of two labels of the same keyframe (two roots) each measure prefers, over pairs \
         whose truth mIoU differs by {PAIR_MIN_TRUTH_GAP} or more"
    );
    for r in rows {
        println!(
            "  {:<40} picks the better label in {} of {} pairs",
            r.measure, r.picks_better, r.pairs
        );
    }
}
