//! Dataset evaluation: walks the ground truth, matches each frame's prediction by token, inflates
//! only the arrays the chosen mask needs, and accumulates one dataset-level confusion matrix
//! (and optionally RayIoU counts) over both cores.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use glam::DVec3;
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::io::labels::{LabelFile, Layer, load_prediction};
use crate::label::Flavour;
use crate::metrics::{ConfusionMatrix, RayIouCounts, rayiou};
use crate::release::{Annotations, GtFrame, find_gt_frames, index_predictions};

/// Which voxels are scored.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum MaskKind {
    /// `mask_camera` (Waymo: `infov AND final_voxel_state`) — the official metric.
    Camera,
    /// `mask_lidar` (Waymo: `origin_voxel_state`).
    Lidar,
    /// Every voxel.
    None,
}

/// Options of [`evaluate`].
#[derive(Clone, Copy, Debug)]
pub struct EvalOptions {
    /// Voxels to score.
    pub mask: MaskKind,
    /// Skip frames without a prediction instead of failing.
    pub allow_missing: bool,
    /// Also compute RayIoU.
    pub ray_iou: bool,
}

/// The result of an evaluation.
#[derive(Clone, Debug, serde::Serialize)]
pub struct EvalReport {
    /// Frames scored.
    pub frames: usize,
    /// Tokens without a prediction (only with `allow_missing`).
    pub missing: Vec<String>,
    /// Class names by id.
    pub class_names: Vec<String>,
    /// Mask used.
    pub mask: MaskKind,
    /// Dataset-level `hist[gt][pred]`.
    pub confusion: ConfusionMatrix,
    /// RayIoU counts when requested.
    pub ray_iou: Option<RayIouCounts>,
}

/// One frame and its prediction.
struct Job<'a> {
    gt: &'a GtFrame,
    pred: PathBuf,
}

/// Evaluates the predictions under `pred` against the ground truth under `gt` (a release root,
/// a `gts` folder or a single label file; a prediction folder or a single file). `tick` is called
/// once per frame done.
pub fn evaluate(
    gt: &Path,
    pred: &Path,
    options: EvalOptions,
    tick: &(dyn Fn() + Sync),
) -> Result<EvalReport> {
    let frames = find_gt_frames(gt)?;
    let (jobs, missing) = match_predictions(&frames, pred)?;
    if !missing.is_empty() && !options.allow_missing {
        let shown: Vec<&str> = missing.iter().take(10).map(String::as_str).collect();
        return Err(Error::bad_file(
            pred,
            format!(
                "{} of {} frames have no prediction (<token>.npz or <token>/labels.npz): {}{} \
                 (pass --allow-missing to score the rest)",
                missing.len(),
                frames.len(),
                shown.join(", "),
                if missing.len() > shown.len() {
                    ", ..."
                } else {
                    ""
                }
            ),
        ));
    }
    if jobs.is_empty() {
        return Err(Error::bad_file(
            pred,
            "no prediction matches any ground-truth frame",
        ));
    }
    let flavour = LabelFile::open(&jobs[0].gt.path)?.flavour();
    let annotations = load_annotations(gt)?;
    let dirs = if options.ray_iou {
        rayiou::ray_directions()
    } else {
        Vec::new()
    };
    let n = flavour.taxonomy().num_classes();
    let empty = || (ConfusionMatrix::new(n), RayIouCounts::new(n));
    let (confusion, rays) = jobs
        .par_iter()
        .try_fold(empty, |(mut cm, mut rc), job| {
            score_frame(
                job,
                flavour,
                options,
                annotations.as_ref(),
                &dirs,
                &mut cm,
                &mut rc,
            )?;
            tick();
            Ok::<_, Error>((cm, rc))
        })
        .try_reduce(empty, |(mut a, mut ar), (b, br)| {
            a.merge(&b);
            ar.merge(&br);
            Ok((a, ar))
        })?;
    Ok(EvalReport {
        frames: jobs.len(),
        missing,
        class_names: flavour
            .taxonomy()
            .classes
            .iter()
            .map(|c| c.name.to_string())
            .collect(),
        mask: options.mask,
        confusion,
        ray_iou: options.ray_iou.then_some(rays),
    })
}

/// Number of ground-truth frames under `gt` (for progress bars).
pub fn count_frames(gt: &Path) -> Result<usize> {
    Ok(find_gt_frames(gt)?.len())
}

fn match_predictions<'a>(
    frames: &'a [GtFrame],
    pred: &Path,
) -> Result<(Vec<Job<'a>>, Vec<String>)> {
    if pred.is_file() {
        if frames.len() != 1 {
            return Err(Error::bad_file(
                pred,
                format!(
                    "a single prediction file cannot cover {} ground-truth frames",
                    frames.len()
                ),
            ));
        }
        return Ok((
            vec![Job {
                gt: &frames[0],
                pred: pred.to_path_buf(),
            }],
            Vec::new(),
        ));
    }
    if !pred.is_dir() {
        return Err(Error::io(
            pred,
            std::io::Error::from(std::io::ErrorKind::NotFound),
        ));
    }
    let index: BTreeMap<String, PathBuf> = index_predictions(pred)?;
    let mut jobs = Vec::new();
    let mut missing = Vec::new();
    for f in frames {
        match index.get(&f.token) {
            Some(p) => jobs.push(Job {
                gt: f,
                pred: p.clone(),
            }),
            None => missing.push(f.token.clone()),
        }
    }
    Ok((jobs, missing))
}

fn load_annotations(gt: &Path) -> Result<Option<Annotations>> {
    let candidates = [gt.join("annotations.json"), gt.join("../annotations.json")];
    match candidates.iter().find(|p| p.is_file()) {
        Some(p) => Annotations::load(p).map(Some),
        None => Ok(None),
    }
}

fn score_frame(
    job: &Job<'_>,
    flavour: Flavour,
    options: EvalOptions,
    annotations: Option<&Annotations>,
    dirs: &[DVec3],
    cm: &mut ConfusionMatrix,
    rays: &mut RayIouCounts,
) -> Result<()> {
    let mut file = LabelFile::open(&job.gt.path)?;
    if file.flavour() != flavour {
        return Err(Error::bad_file(
            file.path(),
            "mixes Occ3D-nuScenes and Occ3D-Waymo frames",
        ));
    }
    let semantics = file.read(Layer::Semantics)?;
    let mask = match options.mask {
        MaskKind::None => None,
        MaskKind::Lidar => Some(file.read(Layer::MaskLidar)?),
        MaskKind::Camera => {
            let mut m = file.read(Layer::MaskCamera)?;
            if flavour == Flavour::Waymo {
                let infov = file.read(Layer::Infov)?;
                for (a, b) in m.as_mut_slice().iter_mut().zip(infov.as_slice()) {
                    *a &= *b;
                }
            }
            Some(m)
        }
    };
    let pred = load_prediction(&job.pred, flavour, semantics.dims())?;
    cm.add(
        semantics.as_slice(),
        pred.as_slice(),
        mask.as_ref().map(|m| m.as_slice()),
    );
    if !dirs.is_empty() {
        let grid = file.grid(semantics.dims())?;
        let lidar = DVec3::from(rayiou::NUSCENES_LIDAR_ORIGIN);
        let candidates = annotations
            .and_then(|a| a.keyframe_lidar_origins(&job.gt.token, lidar))
            .unwrap_or_else(|| vec![lidar]);
        let origins = rayiou::pick_origins(&candidates);
        rays.add_frame(&grid, semantics.as_slice(), pred.as_slice(), &origins, dirs);
    }
    Ok(())
}
