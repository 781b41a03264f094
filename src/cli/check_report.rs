//! The report of `check`: its counts, per-keyframe rows, and how it is printed.

use std::collections::BTreeSet;
use std::path::PathBuf;

use super::quality_table::{print_consistency, print_truth};
use occ3d_core::format::percent;
use occ3d_core::metrics::ConfusionMatrix;
use occ3d_core::quality::label_free::LabelFree;
use occ3d_core::quality::lidar_agreement::{DEPTH_TOLERANCES_M, LidarAgreement};
use occ3d_core::quality::rank::spearman;
use occ3d_core::quality::temporal::TemporalAgreement;
use occ3d_core::quality::trails::TrailCounts;
use occ3d_core::quality::truth::TruthQuality;
use occ3d_core::taxonomy::Taxonomy;

/// The temporal consistency of two consecutive keyframes.
#[derive(serde::Serialize)]
pub struct TemporalPair {
    pub scene: String,
    pub earlier: String,
    pub later: String,
    pub agreement: TemporalAgreement,
}

/// Every measure of one keyframe.
#[derive(serde::Serialize)]
pub struct KeyframeRow {
    pub root: PathBuf,
    /// The dataroot the label was generated from.
    pub source: PathBuf,
    pub scene: String,
    pub keyframe: String,
    /// 3D-2D consistency mIoU over its cameras with masks.
    pub consistency_miou: Option<f64>,
    pub label_free: LabelFree,
    /// Temporal consistency with the scene's previous keyframe.
    pub temporal_with_previous: Option<TemporalAgreement>,
    /// Truth mIoU inside the truth's camera mask.
    pub truth_miou: Option<f64>,
}

/// One measure's rank correlation with the truth mIoU.
#[derive(serde::Serialize)]
pub struct RankCorrelation {
    pub measure: &'static str,
    /// Keyframes with both the measure and truth.
    pub keyframes: usize,
    /// Spearman's rho, signed so that 1 means "orders keyframes as the truth does".
    pub rho: Option<f64>,
}

/// How often one measure picks the better of two labels of the same keyframe (two roots).
#[derive(serde::Serialize)]
pub struct PairedChoice {
    pub measure: &'static str,
    /// Pairs of labels of one keyframe whose truth mIoU differs by at least
    /// [`PAIR_MIN_TRUTH_GAP`] and that both have the measure.
    pub pairs: usize,
    /// Of those, the pairs where the label the measure prefers has the higher truth mIoU.
    pub picks_better: usize,
}

/// Truth mIoU points two labels of a keyframe must differ by for the pair to count.
pub const PAIR_MIN_TRUTH_GAP: f64 = 0.5;

/// The whole report.
#[derive(serde::Serialize)]
pub struct CheckReport {
    pub consistency: ConfusionMatrix,
    pub per_camera: Vec<(String, ConfusionMatrix)>,
    pub temporal: Vec<TemporalPair>,
    pub truth: Option<TruthQuality>,
    pub rows: Vec<KeyframeRow>,
    pub rank_correlation: Vec<RankCorrelation>,
    pub paired_choice: Vec<PairedChoice>,
}

/// A label-free measure of a row, oriented so that higher is better.
type Measure = (&'static str, fn(&KeyframeRow) -> Option<f64>);

const MEASURES: [Measure; 6] = [
    ("3D-2D consistency mIoU", |r| r.consistency_miou),
    ("held-out depth within 1 m", |r| {
        r.label_free.held_out.depth_agreement(0)
    }),
    ("held-out depth within 2 m", |r| {
        r.label_free.held_out.depth_agreement(1)
    }),
    ("held-out returns not in free voxels", |r| {
        r.label_free.held_out.free_rate().map(|v| 100.0 - v)
    }),
    ("no dynamic trail (100 - trail rate)", |r| {
        r.label_free.trails.rate().map(|v| 100.0 - v)
    }),
    ("temporal static IoU with previous", |r| {
        r.temporal_with_previous.and_then(|t| t.static_iou())
    }),
];

impl CheckReport {
    /// Empty, for `n` classes.
    pub fn new(n: usize) -> CheckReport {
        CheckReport {
            consistency: ConfusionMatrix::new(n),
            per_camera: Vec::new(),
            temporal: Vec::new(),
            truth: None,
            rows: Vec::new(),
            rank_correlation: Vec::new(),
            paired_choice: Vec::new(),
        }
    }

    /// Adds one camera image's consistency.
    pub fn add_camera(&mut self, camera: &str, hist: &ConfusionMatrix) {
        self.consistency.merge(hist);
        match self.per_camera.iter_mut().find(|(c, _)| c == camera) {
            Some((_, h)) => h.merge(hist),
            None => self.per_camera.push((camera.to_string(), hist.clone())),
        }
    }

    /// Adds one keyframe's truth comparison.
    pub fn add_truth(&mut self, one: &TruthQuality) {
        match &mut self.truth {
            Some(t) => t.merge(one),
            None => self.truth = Some(one.clone()),
        }
    }

    /// Adds a keyframe.
    pub fn add_row(&mut self, row: KeyframeRow) {
        self.rows.push(row);
    }

    /// Computes the rank correlations and paired choices of the rows.
    pub fn finish(&mut self) {
        self.paired_choice = MEASURES
            .iter()
            .map(|(measure, get)| paired_choice(measure, *get, &self.rows))
            .collect();
        self.rank_correlation = MEASURES
            .iter()
            .map(|(measure, get)| {
                let pairs: Vec<(f64, f64)> = self
                    .rows
                    .iter()
                    .filter_map(|r| Some((get(r)?, r.truth_miou?)))
                    .collect();
                RankCorrelation {
                    measure,
                    keyframes: pairs.len(),
                    rho: spearman(&pairs),
                }
            })
            .collect();
    }
}

/// Over every two rows of the same keyframe (from different roots) whose truth differs enough:
/// how often `get` prefers the one with the higher truth.
fn paired_choice(
    measure: &'static str,
    get: fn(&KeyframeRow) -> Option<f64>,
    rows: &[KeyframeRow],
) -> PairedChoice {
    let mut out = PairedChoice {
        measure,
        pairs: 0,
        picks_better: 0,
    };
    for (i, a) in rows.iter().enumerate() {
        for b in &rows[i + 1..] {
            if (&a.source, &a.scene, &a.keyframe) != (&b.source, &b.scene, &b.keyframe) {
                continue;
            }
            let (Some(ta), Some(tb), Some(ma), Some(mb)) =
                (a.truth_miou, b.truth_miou, get(a), get(b))
            else {
                continue;
            };
            if (ta - tb).abs() < PAIR_MIN_TRUTH_GAP {
                continue;
            }
            out.pairs += 1;
            out.picks_better += usize::from((ma - mb) * (ta - tb) > 0.0);
        }
    }
    out
}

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
