//! The review queue: every keyframe of a root with its review and the measures of its label —
//! occupied and camera-observed voxels, general objects, edits in effect in its journal, and on
//! request, for generated roots, the quality measures of its source scene, and with a prediction
//! folder, the prediction's mIoU. The measures are
//! cached in `<root>/review-cache.json`, keyed by a BLAKE3 hash of the label file and its
//! journal, so a changed or edited label is measured again and the others are not. Sortable by
//! any column; keyframes without the sorted measure come last.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use super::prediction::{PredictionScore, score_prediction};
use super::quality::{QualityMeasures, measure_quality};
use super::state::{Review, ReviewFile};
use crate::edit::journal::{in_effect, journal_path, read_journal};
use crate::error::{Error, Result};
use crate::io::load_label;
use crate::io::npz::write_atomic;
use crate::release::GtFrame;
use crate::release::layout::{LABEL_FILE, ReleaseLayout};

/// What a keyframe's label holds, for the queue.
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct LabelMeasures {
    /// Voxels of a class other than free.
    pub occupied: usize,
    /// Voxels of `mask_camera`.
    pub camera_observed: usize,
    /// Distinct general-object instances.
    pub general_objects: usize,
    /// Commands in effect in the label's journal.
    pub edits: usize,
}

/// One row of the queue.
#[derive(Clone, Debug, PartialEq)]
pub struct QueueRow {
    pub scene: String,
    pub token: String,
    /// The label file or folder.
    pub path: PathBuf,
    pub review: Review,
    pub measures: LabelMeasures,
    /// When asked for and the root is a generated one.
    pub quality: Option<QualityMeasures>,
    /// The prediction's mIoU against the label, percent, when a prediction was given for the
    /// keyframe (and some class is present).
    pub prediction_miou: Option<f64>,
}

/// What the queue measures besides the labels.
#[derive(Clone, Copy, Debug, Default)]
pub struct QueueOptions<'a> {
    /// The quality measures of a generated root's source scene.
    pub with_quality: bool,
    /// Prediction files by token (`release::index_predictions`), scored against the labels.
    pub predictions: Option<&'a BTreeMap<String, PathBuf>>,
}

/// A column to sort by.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Column {
    /// Scene, then token.
    Keyframe,
    Status,
    Occupied,
    CameraObserved,
    GeneralObjects,
    Edits,
    /// 3D-2D consistency mIoU (lowest first is worst first).
    Consistency,
    /// Held-out returns in free voxels (highest first is worst first).
    ReturnsInFree,
    /// Dynamic trail rate (highest first is worst first).
    TrailRate,
    /// The prediction's mIoU (lowest first is worst first).
    PredictionMiou,
}

/// Every keyframe of `root` (its `frames`, as [`find_gt_frames`](crate::release::find_gt_frames)
/// lists them) with its review (from `reviews`) and measures, in keyframe order, with what
/// `options` asks for besides; the measure cache is read and brought up to date.
pub fn build_queue(
    root: &Path,
    frames: &[GtFrame],
    reviews: &ReviewFile,
    options: QueueOptions<'_>,
) -> Result<Vec<QueueRow>> {
    build_queue_counting(root, frames, reviews, options, &AtomicUsize::new(0))
}

/// [`build_queue`], adding one to `measured` as each keyframe's label measures are ready (for a
/// progress figure while it runs on another thread).
pub fn build_queue_counting(
    root: &Path,
    frames: &[GtFrame],
    reviews: &ReviewFile,
    options: QueueOptions<'_>,
    measured: &AtomicUsize,
) -> Result<Vec<QueueRow>> {
    let cached = measure_all(root, frames, options, measured)?;
    Ok(frames
        .iter()
        .cloned()
        .zip(cached)
        .map(|(f, c)| QueueRow {
            // A score kept from an earlier prediction folder is not this one's.
            prediction_miou: options
                .predictions
                .and_then(|p| p.get(&f.token))
                .and(c.prediction.as_ref())
                .and_then(|p| p.miou),
            review: reviews.get(&f.scene, &f.token),
            scene: f.scene,
            token: f.token,
            path: f.path,
            measures: c.measures,
            quality: if options.with_quality {
                c.quality
            } else {
                None
            },
        })
        .collect())
}

/// Sorts `rows` by `column`, ties by keyframe; `descending` reverses the column's order only,
/// and rows without the measure come last either way.
pub fn sort_queue(rows: &mut [QueueRow], column: Column, descending: bool) {
    let key = |r: &QueueRow| -> Option<f64> {
        let (m, q) = (&r.measures, r.quality.unwrap_or_default());
        match column {
            Column::Keyframe => Some(0.0),
            Column::Status => Some(r.review.status as u8 as f64),
            Column::Occupied => Some(m.occupied as f64),
            Column::CameraObserved => Some(m.camera_observed as f64),
            Column::GeneralObjects => Some(m.general_objects as f64),
            Column::Edits => Some(m.edits as f64),
            Column::Consistency => q.consistency_miou,
            Column::ReturnsInFree => q.returns_in_free,
            Column::TrailRate => q.trail_rate,
            Column::PredictionMiou => r.prediction_miou,
        }
    };
    rows.sort_by(|a, b| {
        let by_column = match (key(a), key(b)) {
            (Some(x), Some(y)) if descending => y.total_cmp(&x),
            (Some(x), Some(y)) => x.total_cmp(&y),
            // The row with the measure first.
            (x, y) => y.is_some().cmp(&x.is_some()),
        };
        by_column.then_with(|| (&a.scene, &a.token).cmp(&(&b.scene, &b.token)))
    });
}

/// What "worst first" sorts `rows` by, `(column, descending)`: the share of held-out returns in
/// free voxels, highest first, when some row has it; else the 3D-2D consistency mIoU, lowest
/// first (an aggregation window as long as the scene leaves no sweep to hold out).
pub fn worst_first(rows: &[QueueRow]) -> (Column, bool) {
    let held_out = rows
        .iter()
        .any(|r| r.quality.is_some_and(|q| q.returns_in_free.is_some()));
    match held_out {
        true => (Column::ReturnsInFree, true),
        false => (Column::Consistency, false),
    }
}

/// The label file of a frame found on disk.
fn label_file(frame: &GtFrame) -> PathBuf {
    if frame.path.is_dir() {
        frame.path.join(LABEL_FILE)
    } else {
        frame.path.clone()
    }
}

#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
struct CachedMeasures {
    /// BLAKE3 of the label file, then of its journal ("" when none).
    key: String,
    measures: LabelMeasures,
    /// Once measured.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    quality: Option<QualityMeasures>,
    /// The last prediction scored against this label.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    prediction: Option<PredictionScore>,
}

/// The measures of every frame, from the cache where its key still matches.
fn measure_all(
    root: &Path,
    frames: &[GtFrame],
    options: QueueOptions<'_>,
    measured: &AtomicUsize,
) -> Result<Vec<CachedMeasures>> {
    let cache_path = ReleaseLayout::of(root).review_cache();
    // A cache that does not read is rebuilt: it holds nothing that cannot be recomputed.
    let cache: BTreeMap<String, CachedMeasures> = std::fs::read_to_string(&cache_path)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or_default();
    let rel = |f: &GtFrame| {
        f.path
            .strip_prefix(root)
            .unwrap_or(&f.path)
            .to_string_lossy()
            .into_owned()
    };
    let fresh: Vec<Result<CachedMeasures>> = frames
        .par_iter()
        .map(|f| {
            let key = label_key(f)?;
            let mut row = match cache.get(&rel(f)) {
                Some(c) if c.key == key => c.clone(),
                _ => CachedMeasures {
                    measures: measure(f)?,
                    key,
                    quality: None,
                    prediction: None,
                },
            };
            let prediction = options.predictions.and_then(|p| p.get(&f.token));
            if let Some(path) = prediction {
                row.prediction = Some(score_prediction(f, path, row.prediction.as_ref())?);
            }
            measured.fetch_add(1, Ordering::Relaxed);
            Ok(row)
        })
        .collect();
    let mut out: Vec<CachedMeasures> = fresh.into_iter().collect::<Result<_>>()?;
    if options.with_quality {
        let missing: Vec<usize> = (0..out.len())
            .filter(|&i| out[i].quality.is_none())
            .collect();
        if !missing.is_empty() {
            for (i, q) in measure_quality(root, frames, &missing)? {
                out[i].quality = Some(q);
            }
        }
    }
    let updated: BTreeMap<String, CachedMeasures> =
        frames.iter().map(rel).zip(out.iter().cloned()).collect();
    if updated != cache {
        let json = serde_json::to_string_pretty(&updated).expect("serialisable cache");
        write_atomic(&cache_path, json.as_bytes())?;
    }
    Ok(out)
}

fn label_key(frame: &GtFrame) -> Result<String> {
    let label = label_file(frame);
    let hash = |p: &Path| -> Result<String> {
        match std::fs::read(p) {
            Ok(bytes) => Ok(blake3::hash(&bytes).to_hex().to_string()),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound && p != label => Ok(String::new()),
            Err(e) => Err(Error::io(p, e)),
        }
    };
    Ok(format!("{}{}", hash(&label)?, hash(&journal_path(&label))?))
}

fn measure(frame: &GtFrame) -> Result<LabelMeasures> {
    let label = load_label(&frame.path)?;
    let free = label.taxonomy().free_id();
    let journal = journal_path(&label_file(frame));
    let edits = if journal.is_file() {
        in_effect(&read_journal(&journal)?).len()
    } else {
        0
    };
    let general_objects = label.go_instances.as_ref().map_or(0, |g| {
        let mut ids: Vec<u16> = g.as_slice().iter().copied().filter(|&i| i != 0).collect();
        ids.sort_unstable();
        ids.dedup();
        ids.len()
    });
    Ok(LabelMeasures {
        occupied: label
            .semantics
            .as_slice()
            .iter()
            .filter(|&&s| s != free)
            .count(),
        camera_observed: label.mask_camera.count_nonzero(),
        general_objects,
        edits,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(returns_in_free: Option<f64>) -> QueueRow {
        QueueRow {
            scene: "s".into(),
            token: "t".into(),
            path: PathBuf::new(),
            review: Review::default(),
            measures: LabelMeasures::default(),
            quality: Some(QualityMeasures {
                consistency_miou: Some(50.0),
                returns_in_free,
                trail_rate: None,
            }),
            prediction_miou: None,
        }
    }

    #[test]
    fn worst_first_falls_back_to_consistency_without_held_out_returns() {
        let some = [row(None), row(Some(3.0))];
        assert_eq!(worst_first(&some), (Column::ReturnsInFree, true));
        assert_eq!(
            worst_first(&[row(None), row(None)]),
            (Column::Consistency, false)
        );
        assert_eq!(worst_first(&[]), (Column::Consistency, false));
    }
}
