//! Quality checks of generated labels: 3D-2D consistency against the 2D semantic masks (paper
//! Section 4.1), quality against exact truth, temporal consistency of the static world (no
//! truth needed), the stage ablation of the paper's Table 2, and the quality suite over many
//! synthetic scenes.

pub mod ablation;
pub mod check;
pub mod consistency;
pub mod keyframe;
pub mod label_free;
pub mod lidar_agreement;
pub mod rank;
pub mod suite;
pub mod temporal;
pub mod trails;
pub mod truth;

use glam::{DVec3, Vec3};

use crate::error::Result;
use crate::metrics::ConfusionMatrix;
use crate::pipeline::config::SplitConfig;
use crate::pipeline::load_mask;
use crate::scene::Sequence;
use crate::taxonomy::Taxonomy;
use consistency::{Labels3d, image_consistency, roi_tops};

/// The consistency of one camera image.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CameraConsistency {
    /// Channel.
    pub camera: String,
    /// `hist[2D][3D]`.
    pub hist: ConfusionMatrix,
}

/// The keyframe's own sweep in its ego frame, ego-vehicle points removed (the ROI source).
pub fn single_frame_points(seq: &Sequence, kf: usize, split: &SplitConfig) -> Result<Vec<Vec3>> {
    Ok(single_frame_rays(seq, kf, split)?.0)
}

/// [`single_frame_points`] with the ego-frame origin of the LiDAR that measured each.
pub fn single_frame_rays(
    seq: &Sequence,
    kf: usize,
    split: &SplitConfig,
) -> Result<(Vec<Vec3>, Vec<Vec3>)> {
    let sweep = &seq.sweeps[seq.keyframes[kf].lidar];
    let (lo, hi) = (
        DVec3::from(split.ego_box_min),
        DVec3::from(split.ego_box_max),
    );
    let loaded = sweep.load_sweep_points(false)?;
    let to_ego = |p: DVec3| sweep.sensor_to_ego.transform_point(p).as_vec3();
    Ok(loaded
        .points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let ego = sweep
                .sensor_to_ego
                .transform_point(DVec3::from(p.xyz.map(f64::from)));
            (ego, i)
        })
        .filter(|(p, _)| !(p.cmpge(lo).all() && p.cmple(hi).all()))
        .map(|(p, i)| (p.as_vec3(), to_ego(loaded.origin_of(i))))
        .unzip())
}

/// 3D-2D consistency of keyframe `kf` for every camera with a 2D mask.
pub fn keyframe_consistency(
    seq: &Sequence,
    kf: usize,
    taxonomy: &Taxonomy,
    labels: Labels3d<'_>,
    single_frame: &[Vec3],
) -> Result<Vec<CameraConsistency>> {
    let keyframe = &seq.keyframes[kf];
    let mut out = Vec::new();
    for frame in &keyframe.cameras {
        let Some(path) = &frame.semantic_path else {
            continue;
        };
        let camera = seq.camera_in_keyframe(keyframe, frame);
        let mask = load_mask(path, &camera)?;
        let tops = roi_tops(&camera, single_frame);
        out.push(CameraConsistency {
            camera: camera.name.clone(),
            hist: image_consistency(taxonomy, &camera, &mask, &tops, labels),
        });
    }
    Ok(out)
}
