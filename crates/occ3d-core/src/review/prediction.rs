//! The review queue's prediction column: a keyframe's mIoU of a prediction against its label,
//! scored alone as the benchmark scores each frame (camera mask, `eval::score_alone`), and
//! remembered with a BLAKE3 hash of the prediction file so that the cache knows when it changed.

use std::path::Path;

use crate::error::{Error, Result};
use crate::eval::{MaskKind, score_alone};
use crate::release::GtFrame;

/// One keyframe's prediction score.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PredictionScore {
    /// BLAKE3 of the prediction file.
    pub key: String,
    /// mIoU over the label's camera-observed voxels, percent (`None`: no class present).
    pub miou: Option<f64>,
}

/// The score of `prediction` against `frame`'s label; `known` is reused when it was made from
/// the same prediction file (the caller checks the label did not change).
pub fn score_prediction(
    frame: &GtFrame,
    prediction: &Path,
    known: Option<&PredictionScore>,
) -> Result<PredictionScore> {
    let bytes = std::fs::read(prediction).map_err(|e| Error::io(prediction, e))?;
    let key = blake3::hash(&bytes).to_hex().to_string();
    if let Some(k) = known.filter(|k| k.key == key) {
        return Ok(k.clone());
    }
    let miou = score_alone(frame, prediction, MaskKind::Camera)?.miou();
    Ok(PredictionScore { key, miou })
}
