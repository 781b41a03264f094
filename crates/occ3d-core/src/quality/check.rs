//! The report of `check` over generated roots: each keyframe's 3D-2D consistency, label-free
//! measures, temporal consistency with the scene's previous keyframe and, where the scene has
//! exact truth, its truth mIoU; and how well each measure ranks keyframes by truth. The command
//! line prints it; the Python package returns it.

use std::path::{Path, PathBuf};

use crate::datasets::source::SceneSource;
use crate::error::{Error, Result};
use crate::io::load_label;
use crate::metrics::ConfusionMatrix;
use crate::pipeline::output::{GenerationRecord, open_source};
use crate::quality::keyframe::KeyframeMeasures;
use crate::quality::label_free::{LabelFree, SceneEvidence};
use crate::quality::rank::spearman;
use crate::quality::temporal::{TemporalAgreement, temporal_agreement};
use crate::quality::truth::TruthQuality;
use crate::release::layout::ReleaseLayout;
use crate::release::truth_label_path;
use crate::taxonomy::{OCC3D_NUSCENES, Taxonomy};

/// The temporal consistency of two consecutive keyframes.
#[derive(serde::Serialize)]
pub struct TemporalPair {
    /// The scene.
    pub scene: String,
    /// The earlier keyframe's token.
    pub earlier: String,
    /// The later keyframe's token.
    pub later: String,
    /// Their agreement.
    pub agreement: TemporalAgreement,
}

/// Every measure of one keyframe.
#[derive(serde::Serialize)]
pub struct KeyframeRow {
    /// The generated root holding the label.
    pub root: PathBuf,
    /// The dataroot the label was generated from.
    pub source: PathBuf,
    /// The scene.
    pub scene: String,
    /// The keyframe's sample token.
    pub keyframe: String,
    /// 3D-2D consistency mIoU over its cameras with masks.
    pub consistency_miou: Option<f64>,
    /// The label-free measures.
    pub label_free: LabelFree,
    /// Temporal consistency with the scene's previous keyframe.
    pub temporal_with_previous: Option<TemporalAgreement>,
    /// Truth mIoU inside the truth's camera mask.
    pub truth_miou: Option<f64>,
}

/// One measure's rank correlation with the truth mIoU.
#[derive(serde::Serialize)]
pub struct RankCorrelation {
    /// The measure's name.
    pub measure: &'static str,
    /// Keyframes with both the measure and truth.
    pub keyframes: usize,
    /// Spearman's rho, signed so that 1 means "orders keyframes as the truth does".
    pub rho: Option<f64>,
}

/// How often one measure picks the better of two labels of the same keyframe (two roots).
#[derive(serde::Serialize)]
pub struct PairedChoice {
    /// The measure's name.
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
    /// 3D-2D consistency over every camera image, `hist[2D][3D]`.
    pub consistency: ConfusionMatrix,
    /// The same per camera channel.
    pub per_camera: Vec<(String, ConfusionMatrix)>,
    /// Consecutive keyframes' temporal consistency.
    pub temporal: Vec<TemporalPair>,
    /// Quality against exact truth, where the scenes have it.
    pub truth: Option<TruthQuality>,
    /// One row per keyframe.
    pub rows: Vec<KeyframeRow>,
    /// Each measure's rank correlation with the truth mIoU.
    pub rank_correlation: Vec<RankCorrelation>,
    /// How often each measure prefers the better of two labels of one keyframe.
    pub paired_choice: Vec<PairedChoice>,
}

/// A label-free measure of a row, oriented so that higher is better.
pub type Measure = (&'static str, fn(&KeyframeRow) -> Option<f64>);

/// Every measure the report ranks against the truth, by name.
pub const MEASURES: [Measure; 6] = [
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

/// Checks every generated keyframe of `roots` (each written by `generate`; its source scene is
/// the one its `generation.json` records, or `scene_root`). Returns the finished report and the
/// taxonomy of the labels.
pub fn check_roots(
    roots: &[PathBuf],
    scene_root: Option<&Path>,
) -> Result<(CheckReport, &'static Taxonomy)> {
    let mut sources = Vec::new();
    for root in roots {
        sources.push(open_source(root, scene_root)?);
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
            roots[i].display(),
            taxonomy.name,
            roots[0].display()
        )));
    }
    let mut report = CheckReport::new(taxonomy.num_classes());
    for (root, (ds, record)) in roots.iter().zip(&sources) {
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
    Ok((report, taxonomy))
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
            let path = ReleaseLayout::of(root).label(name, &keyframe.token);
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
