//! Dataset evaluation: walks the ground truth, matches each frame's prediction by token, inflates
//! only the arrays the chosen mask needs, and accumulates one dataset-level confusion matrix
//! (and optionally RayIoU counts) over both cores.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use glam::DVec3;
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::io::labels::{LabelFile, Layer, read_prediction};
use crate::label::Flavour;
use crate::metrics::{ConfusionMatrix, RayIouCounts, rayiou};
use crate::release::{Annotations, GtFrame, find_gt_frames, index_predictions};

/// Which voxels are scored.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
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
/// once per frame scored, with the number of frames to score.
pub fn evaluate(
    gt: &Path,
    pred: &Path,
    options: EvalOptions,
    tick: &(dyn Fn(usize) + Sync),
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
    let empty = || {
        (
            ConfusionMatrix::new(n),
            RayIouCounts::new(n),
            Buffers::default(),
        )
    };
    let ctx = FrameContext {
        flavour,
        options,
        annotations: annotations.as_ref(),
        dirs: &dirs,
    };
    let (confusion, rays, _) = jobs
        .par_iter()
        .try_fold(empty, |(mut cm, mut rc, mut buffers), job| {
            score_frame(job, &ctx, &mut cm, &mut rc, &mut buffers)?;
            tick(jobs.len());
            Ok::<_, Error>((cm, rc, buffers))
        })
        .try_reduce(empty, |(mut a, mut ar, buffers), (b, br, _)| {
            a.merge(&b);
            ar.merge(&br);
            Ok((a, ar, buffers))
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

/// What every frame of one evaluation shares.
struct FrameContext<'a> {
    flavour: Flavour,
    options: EvalOptions,
    annotations: Option<&'a Annotations>,
    dirs: &'a [DVec3],
}

/// The confusion matrix of one frame's prediction `pred` against `gt`, scored under `mask` as
/// [`evaluate`] scores each frame (what a per-keyframe mIoU is computed from).
pub fn score_alone(gt: &GtFrame, pred: &Path, mask: MaskKind) -> Result<ConfusionMatrix> {
    let flavour = LabelFile::open(&gt.path)?.flavour();
    let n = flavour.taxonomy().num_classes();
    let ctx = FrameContext {
        flavour,
        options: EvalOptions {
            mask,
            allow_missing: false,
            ray_iou: false,
        },
        annotations: None,
        dirs: &[],
    };
    let job = Job {
        gt,
        pred: pred.to_path_buf(),
    };
    let mut cm = ConfusionMatrix::new(n);
    let mut rays = RayIouCounts::new(n);
    score_frame(&job, &ctx, &mut cm, &mut rays, &mut Buffers::default())?;
    Ok(cm)
}

/// Inflate buffers reused from frame to frame (semantics, mask, prediction).
#[derive(Default)]
struct Buffers([Vec<u8>; 3]);

fn score_frame(
    job: &Job<'_>,
    ctx: &FrameContext<'_>,
    cm: &mut ConfusionMatrix,
    rays: &mut RayIouCounts,
    buffers: &mut Buffers,
) -> Result<()> {
    let [sem_buf, mask_buf, pred_buf] = std::mem::take(&mut buffers.0);
    let mut file = LabelFile::open(&job.gt.path)?;
    if file.flavour() != ctx.flavour {
        return Err(Error::bad_file(
            file.path(),
            "mixes Occ3D-nuScenes and Occ3D-Waymo frames",
        ));
    }
    let semantics = file.read_array(Layer::Semantics, sem_buf)?;
    let dims = file.dims().expect("semantics read");
    let mask = match ctx.options.mask {
        MaskKind::None => None,
        MaskKind::Lidar => Some(file.read_array(Layer::MaskLidar, mask_buf)?),
        MaskKind::Camera => {
            let mut m = file.read_array(Layer::MaskCamera, mask_buf)?;
            if ctx.flavour == Flavour::Waymo {
                let infov = file.read(Layer::Infov)?;
                for (a, b) in m.data_mut().iter_mut().zip(infov.as_slice()) {
                    *a &= *b;
                }
            }
            Some(m)
        }
    };
    let pred = read_prediction(&job.pred, ctx.flavour, dims, pred_buf)?;
    cm.add(
        semantics.data(),
        pred.data(),
        mask.as_ref().map(|m| m.data()),
    );
    if !ctx.dirs.is_empty() {
        let grid = file.grid(dims)?;
        let lidar = DVec3::from(rayiou::NUSCENES_LIDAR_ORIGIN);
        let candidates = ctx
            .annotations
            .and_then(|a| a.keyframe_lidar_origins(&job.gt.token, lidar))
            .unwrap_or_else(|| vec![lidar]);
        let origins = rayiou::pick_origins(&candidates);
        rays.add_frame(&grid, semantics.data(), pred.data(), &origins, ctx.dirs);
    }
    buffers.0 = [
        semantics.into_buffer(),
        mask.map(|m| m.into_buffer()).unwrap_or_default(),
        pred.into_buffer(),
    ];
    Ok(())
}
