//! Dataset evaluation: walks the ground truth, matches each frame's prediction by token, inflates
//! only the arrays the chosen mask needs, and accumulates one dataset-level confusion matrix
//! (and optionally RayIoU counts) over both cores. Occ3D ground truth is read with its masks
//! here; OpenOcc v2 ground truth, with its flow, in [`openocc`].

mod openocc;
pub mod plot;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::formats::{self, Format, openocc_v2};
use crate::geometry::Pose;
use crate::io::labels::{LabelFile, Layer, read_prediction};
use crate::label::Flavour;
use crate::metrics::distance_bands::BandedConfusion;
use crate::metrics::fscore::FScoreSums;
use crate::metrics::rayiou::{self, FlowErrors, Origin, RayCaster, RayConvention, origins};
use crate::metrics::{ConfusionMatrix, RayIouCounts};
use crate::release::layout::ReleaseLayout;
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
    /// Also compute RayIoU, with rays cast by this convention.
    pub ray_iou: Option<RayConvention>,
    /// The predictions' format when it is not the ground truth's own: each prediction is read
    /// in it and converted to the ground truth's grid and classes ([`formats::resample`]).
    pub pred_format: Option<Format>,
    /// Also compute the 2023 challenge's F-score.
    pub fscore: bool,
    /// Also score each band of distance from the ego vehicle.
    pub by_distance: bool,
}

impl EvalOptions {
    /// The official metric alone under `mask`: every prediction required, in the ground
    /// truth's format, and nothing else computed.
    pub fn new(mask: MaskKind) -> EvalOptions {
        EvalOptions {
            mask,
            allow_missing: false,
            ray_iou: None,
            pred_format: None,
            fscore: false,
            by_distance: false,
        }
    }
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
    /// How RayIoU's rays were cast, when requested.
    pub ray_convention: Option<RayConvention>,
    /// What RayIoU cast per frame, in ground-truth order (empty without RayIoU).
    pub ray_frames: Vec<RayFrame>,
    /// The ground truth's format.
    pub gt_format: Format,
    /// Flow errors of the true-positive rays, with RayIoU on ground truth that carries flow
    /// (OpenOcc v2).
    pub flow: Option<FlowErrors>,
    /// The F-score's sums, when requested.
    pub fscore: Option<FScoreSums>,
    /// The confusion matrix of each distance band, when requested.
    pub by_distance: Option<BandedConfusion>,
}

/// The flow scores of an OpenOcc v2 evaluation with RayIoU.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FlowScores {
    /// AVE per class, m/s (`None`: not a flow class, or no true positive).
    pub ave: Vec<Option<f64>>,
    /// mAVE, m/s.
    pub mave: Option<f64>,
    /// `0.9 RayIoU + 0.1 max(1 - mAVE, 0)`, RayIoU as a fraction.
    pub occ_score: Option<f64>,
}

impl EvalReport {
    /// The flow scores, where the ground truth carries flow and RayIoU was cast.
    pub fn flow_scores(&self) -> Option<FlowScores> {
        let (flow, rays) = (self.flow.as_ref()?, self.ray_iou.as_ref()?);
        let mave = flow.mave();
        Some(FlowScores {
            ave: flow.ave(),
            mave,
            occ_score: rays
                .ray_iou()
                .zip(mave)
                .map(|(iou, mave)| rayiou::occ_score(iou / 100.0, mave)),
        })
    }
}

/// The rays RayIoU cast for one frame.
#[derive(Clone, Debug, serde::Serialize)]
pub struct RayFrame {
    /// The frame's sample token.
    pub token: String,
    /// The origins the rays started from.
    pub origins: Vec<Origin>,
    /// Rays kept (those whose ground truth is not free).
    pub rays_kept: u64,
}

/// One worker's running totals.
struct Totals {
    confusion: ConfusionMatrix,
    rays: RayIouCounts,
    flow: FlowErrors,
    fscore: FScoreSums,
    bands: BandedConfusion,
    /// `(job index, frame)`.
    ray_frames: Vec<(usize, RayFrame)>,
}

impl Totals {
    fn new(n: usize) -> Totals {
        Totals {
            confusion: ConfusionMatrix::new(n),
            rays: RayIouCounts::new(n),
            flow: FlowErrors::new(n, &openocc_v2::FLOW_CLASSES),
            fscore: FScoreSums::new(),
            bands: BandedConfusion::new(n),
            ray_frames: Vec::new(),
        }
    }

    fn merge(mut self, other: Totals) -> Totals {
        self.confusion.merge(&other.confusion);
        self.rays.merge(&other.rays);
        self.flow.merge(&other.flow);
        self.fscore.merge(&other.fscore);
        self.bands.merge(&other.bands);
        self.ray_frames.extend(other.ray_frames);
        self
    }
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
    let gt_format = formats::detect(&jobs[0].gt.path)?;
    let flavour = gt_format.flavour().unwrap_or(Flavour::Nuscenes);
    let with_flow = gt_format == Format::OpenOccV2;
    if with_flow && options.mask != MaskKind::None {
        return Err(Error::bad_file(
            &jobs[0].gt.path,
            "OpenOcc v2 ground truth has no masks: score it with --mask none",
        ));
    }
    let annotations = load_annotations(gt)?;
    let n = gt_format.taxonomy().num_classes();
    let caster = match options.ray_iou {
        Some(convention) if with_flow => Some(RayCaster::new(gt_format.grid(), n, convention)),
        Some(convention) => {
            let mut first = LabelFile::open(&jobs[0].gt.path)?;
            let dims = first.peek_dims()?;
            Some(RayCaster::new(first.grid(dims)?, n, convention))
        }
        None => None,
    };
    let ctx = FrameContext {
        flavour,
        options,
        annotations: annotations.as_ref(),
        caster: caster.as_ref(),
    };
    let totals = jobs
        .par_iter()
        .enumerate()
        .try_fold(
            || (Totals::new(n), Buffers::default()),
            |(mut totals, mut buffers), (index, job)| {
                let frame = match gt_format {
                    Format::OpenOccV2 => openocc::score_frame(job, &ctx, &mut totals)?,
                    _ => score_frame(job, &ctx, &mut totals, &mut buffers)?,
                };
                if let Some(frame) = frame {
                    totals.ray_frames.push((index, frame));
                }
                tick(jobs.len());
                Ok::<_, Error>((totals, buffers))
            },
        )
        .map(|r| r.map(|(totals, _)| totals))
        .try_reduce(|| Totals::new(n), |a, b| Ok(a.merge(b)))?;
    let mut ray_frames = totals.ray_frames;
    ray_frames.sort_by_key(|(index, _)| *index);
    Ok(EvalReport {
        frames: jobs.len(),
        missing,
        class_names: gt_format
            .taxonomy()
            .classes
            .iter()
            .map(|c| c.name.to_string())
            .collect(),
        mask: options.mask,
        confusion: totals.confusion,
        ray_iou: options.ray_iou.map(|_| totals.rays),
        ray_convention: options.ray_iou,
        ray_frames: ray_frames.into_iter().map(|(_, f)| f).collect(),
        gt_format,
        flow: (with_flow && options.ray_iou.is_some()).then_some(totals.flow),
        fscore: options.fscore.then_some(totals.fscore),
        by_distance: options.by_distance.then_some(totals.bands),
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
    let candidates = [
        ReleaseLayout::of(gt).annotations(),
        ReleaseLayout::of(&gt.join("..")).annotations(),
    ];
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
    caster: Option<&'a RayCaster>,
}

/// The confusion matrix of one frame's prediction `pred` against `gt`, scored under `mask` as
/// [`evaluate`] scores each frame (what a per-keyframe mIoU is computed from).
pub fn score_alone(gt: &GtFrame, pred: &Path, mask: MaskKind) -> Result<ConfusionMatrix> {
    let flavour = LabelFile::open(&gt.path)?.flavour();
    let n = flavour.taxonomy().num_classes();
    let ctx = FrameContext {
        flavour,
        options: EvalOptions::new(mask),
        annotations: None,
        caster: None,
    };
    let job = Job {
        gt,
        pred: pred.to_path_buf(),
    };
    let mut totals = Totals::new(n);
    score_frame(&job, &ctx, &mut totals, &mut Buffers::default())?;
    Ok(totals.confusion)
}

/// Inflate buffers reused from frame to frame (semantics, mask, prediction).
#[derive(Default)]
struct Buffers([Vec<u8>; 3]);

/// Adds one frame to the confusion matrix and, when RayIoU is asked for, to its counts, with
/// what its rays were cast from.
fn score_frame(
    job: &Job<'_>,
    ctx: &FrameContext<'_>,
    totals: &mut Totals,
    buffers: &mut Buffers,
) -> Result<Option<RayFrame>> {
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
    let pred = match ctx.options.pred_format {
        None => read_prediction(&job.pred, ctx.flavour, dims, pred_buf)?,
        Some(format) => converted_prediction(&job.pred, format, ctx.flavour, dims)?,
    };
    let mask_data = mask.as_ref().map(|m| m.data());
    totals
        .confusion
        .add(semantics.data(), pred.data(), mask_data);
    let geometric = ctx.options.fscore || ctx.options.by_distance;
    let grid = match geometric || ctx.caster.is_some() {
        true => Some(file.grid(dims)?),
        false => None,
    };
    if let Some(grid) = &grid
        && geometric
    {
        add_geometric(
            ctx,
            totals,
            grid,
            (semantics.data(), pred.data()),
            mask_data,
        );
    }
    if let Some(caster) = ctx.caster
        && grid.as_ref() != Some(caster.grid())
    {
        return Err(Error::bad_file(
            file.path(),
            "its grid differs from the first frame's: RayIoU casts one grid",
        ));
    }
    let ray_frame = cast_rays(
        ctx,
        &job.gt.token,
        (semantics.data(), pred.data()),
        &mut totals.rays,
        None,
    );
    buffers.0 = [
        semantics.into_buffer(),
        mask.map(|m| m.into_buffer()).unwrap_or_default(),
        pred.into_buffer(),
    ];
    Ok(ray_frame)
}

/// The prediction at `path`, read in `format` and brought to the ground truth's format (of
/// `flavour`), as a `uint8` array shaped `dims`.
fn converted_prediction(
    path: &Path,
    format: Format,
    flavour: Flavour,
    dims: [usize; 3],
) -> Result<crate::io::npy::NpyArray> {
    let to = Format::of_flavour(flavour);
    let data = formats::read_semantics_as(path, Some(format), to, None, dims)?.into_vec();
    Ok(
        crate::io::npy::NpyArray::new(crate::io::npy::DType::U8, dims.to_vec(), data)
            .expect("grid-sized"),
    )
}

/// The prediction at `path`, read in `format` and converted to format `to` (same frame only:
/// a frame change needs the rig's extrinsic, which `convert` takes).
fn prediction_as(path: &Path, format: Format, to: Format) -> Result<formats::FormatLabel> {
    formats::read_as(path, Some(format), to, None)
}

/// Adds one frame to the F-score and the distance bands, where the evaluation asks for them.
fn add_geometric(
    ctx: &FrameContext<'_>,
    totals: &mut Totals,
    grid: &crate::grid::GridSpec,
    (gt, pred): (&[u8], &[u8]),
    mask: Option<&[u8]>,
) {
    if ctx.options.fscore {
        let free = (totals.confusion.num_classes() - 1) as u8;
        totals.fscore.add_frame(grid, gt, pred, mask, free);
    }
    if ctx.options.by_distance {
        totals.bands.add_frame(grid, gt, pred, mask);
    }
}

/// The ground truth's and the prediction's flow per voxel, and the errors they add to.
type FlowInputs<'a> = (&'a [[f32; 2]], &'a [[f32; 2]], &'a mut FlowErrors);

/// Casts RayIoU's rays of frame `token` into `gt` and `pred` when the evaluation asks for
/// RayIoU, adding to `rays`, and to `flow` the flow errors of its true positives where flows
/// `(gt, pred, errors)` are given.
fn cast_rays(
    ctx: &FrameContext<'_>,
    token: &str,
    (gt, pred): (&[u8], &[u8]),
    rays: &mut RayIouCounts,
    mut flow: Option<FlowInputs<'_>>,
) -> Option<RayFrame> {
    let caster = ctx.caster?;
    let origins = frame_origins(ctx.annotations, token, caster.convention());
    let positions: Vec<_> = origins.iter().map(|o| o.position).collect();
    let rays_kept = rays.add_frame_with(caster, gt, pred, &positions, |ray| {
        if let Some((gt_flow, pred_flow, errors)) = &mut flow {
            errors.add_ray(ray, gt_flow, pred_flow);
        }
    });
    Some(RayFrame {
        token: token.to_string(),
        origins,
        rays_kept,
    })
}

/// RayIoU's origins for frame `token`: up to 8 keyframe LiDARs of its scene from
/// `annotations.json` (the nuScenes LIDAR_TOP calibration for keyframes that record none), or
/// that fixed LiDAR in the frame's own ego frame without annotations.
fn frame_origins(
    annotations: Option<&Annotations>,
    token: &str,
    convention: RayConvention,
) -> Vec<Origin> {
    let default_lidar = Pose {
        translation: rayiou::NUSCENES_LIDAR_ORIGIN.into(),
        ..Pose::IDENTITY
    };
    match annotations.and_then(|a| a.scene_lidars(token, default_lidar)) {
        Some((lidars, current)) => {
            origins::pick(origins::keyframe_origins(&lidars, current, convention))
        }
        None => vec![Origin::default_lidar()],
    }
}
