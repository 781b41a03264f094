//! What a nuScenes-layout root holds, before anything runs: its table folder, the scenes with
//! keyframe and sweep counts (listed and present), cameras and resolutions, boxes by category,
//! lidarseg labels and 2D masks, the tables it lacks, and what `generate` will do about each gap.

use std::collections::BTreeMap;
use std::path::PathBuf;

use super::{LIDAR_CHANNEL, NuScenes};
use crate::error::Result;
use crate::pipeline::config::UnlabelledRule;

/// One camera channel of a scene.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct CameraSummary {
    /// Channel (`CAM_FRONT`).
    pub channel: String,
    /// Image width and height in pixels (of the first keyframe).
    pub resolution: [u32; 2],
    /// Keyframe images whose file exists.
    pub images_present: usize,
    /// Keyframe images with a 2D semantic mask (`semantic2d/`).
    pub masks: usize,
}

/// One scene.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct SceneSummary {
    /// Scene name.
    pub name: String,
    /// Keyframes (samples).
    pub keyframes: usize,
    /// LIDAR_TOP sample_data rows reachable from the keyframes.
    pub lidar_rows_listed: usize,
    /// Of those, rows whose point file exists.
    pub lidar_files_present: usize,
    /// Keyframes whose own LIDAR_TOP point file is absent (they cannot be generated).
    pub keyframes_without_points: usize,
    /// Keyframe sweeps with lidarseg labels.
    pub keyframes_with_lidarseg: usize,
    /// Cameras.
    pub cameras: Vec<CameraSummary>,
    /// Annotated boxes over all keyframes, by category.
    pub boxes: BTreeMap<String, usize>,
}

/// A whole root.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct DatasetSummary {
    /// The root.
    pub root: PathBuf,
    /// Its table folder.
    pub table_dir: PathBuf,
    /// The LiDAR channel generation reads.
    pub lidar: String,
    /// Optional tables the folder lacks.
    pub missing_tables: Vec<String>,
    /// Whether any sample_data has lidarseg labels.
    pub lidarseg: bool,
    /// Every scene.
    pub scenes: Vec<SceneSummary>,
    /// What `generate` will do about each gap, one line each.
    pub plan: Vec<String>,
}

/// Describes `ds`; fails as `generate` would on tables it cannot read.
pub fn describe(ds: &NuScenes) -> Result<DatasetSummary> {
    let mut scenes = Vec::new();
    for name in ds.scene_names() {
        let seq = ds.sequence(name)?;
        let mut boxes = BTreeMap::new();
        let mut cameras: Vec<CameraSummary> = Vec::new();
        for kf in &seq.keyframes {
            for b in &kf.boxes {
                *boxes.entry(b.category.clone()).or_insert(0) += 1;
            }
            for c in &kf.cameras {
                let at = match cameras.iter().position(|s| s.channel == c.camera.name) {
                    Some(at) => at,
                    None => {
                        cameras.push(CameraSummary {
                            channel: c.camera.name.clone(),
                            resolution: [c.camera.width, c.camera.height],
                            images_present: 0,
                            masks: 0,
                        });
                        cameras.len() - 1
                    }
                };
                cameras[at].images_present += usize::from(c.image_path.is_file());
                cameras[at].masks += usize::from(c.semantic_path.is_some());
            }
        }
        let own = |kf: &super::Keyframe| &seq.sweeps[kf.lidar];
        let keyframes_without_points = seq
            .keyframes
            .iter()
            .filter(|kf| !own(kf).points_path.is_file())
            .count();
        let keyframes_with_lidarseg = seq
            .keyframes
            .iter()
            .filter(|kf| own(kf).lidarseg_path.is_some())
            .count();
        scenes.push(SceneSummary {
            name: seq.name.clone(),
            keyframes: seq.keyframes.len(),
            lidar_rows_listed: seq.sweeps_listed,
            lidar_files_present: seq
                .sweeps
                .iter()
                .filter(|s| s.points_path.is_file())
                .count(),
            keyframes_without_points,
            keyframes_with_lidarseg,
            cameras,
            boxes,
        });
    }
    let plan = plan(ds, &scenes);
    Ok(DatasetSummary {
        root: ds.root().to_path_buf(),
        table_dir: ds.table_dir().to_path_buf(),
        lidar: LIDAR_CHANNEL.to_string(),
        missing_tables: ds.missing_tables().to_vec(),
        lidarseg: ds.has_lidarseg(),
        scenes,
        plan,
    })
}

fn plan(ds: &NuScenes, scenes: &[SceneSummary]) -> Vec<String> {
    let mut plan: Vec<String> = ds
        .missing_tables()
        .iter()
        .map(|t| format!("{t}.json missing: not needed for labels, ignored"))
        .collect();
    for s in scenes {
        let has_masks = s.cameras.iter().any(|c| c.masks > 0);
        if s.keyframes_with_lidarseg == 0 {
            let how = match UnlabelledRule::Auto.for_scene(has_masks, false) {
                UnlabelledRule::Paint => {
                    "painted with the class of the 2D mask pixel they project to (by height \
                     where no camera sees them)"
                }
                _ => {
                    "labelled by their height above the local ground (driveable_surface / manmade)"
                }
            };
            plan.push(format!(
                "{}: no lidarseg labels{}: KNN has nothing to label points from, so with the \
                 default unlabelled.rule (auto) static points are {how}",
                s.name,
                if has_masks { ", 2D masks" } else { "" }
            ));
        }
        if s.lidar_files_present < s.lidar_rows_listed {
            let mode = if s.lidar_files_present == s.keyframes {
                "keyframe-only aggregation (2 Hz)"
            } else {
                "aggregation over the sweeps present"
            };
            plan.push(format!(
                "{}: {} of {} LIDAR_TOP files present: {mode}",
                s.name, s.lidar_files_present, s.lidar_rows_listed
            ));
        }
        if s.keyframes_without_points > 0 {
            plan.push(format!(
                "{}: {} keyframe point files absent: those keyframes fail, the others are written",
                s.name, s.keyframes_without_points
            ));
        }
        if s.cameras.iter().all(|c| c.masks == 0) {
            plan.push(format!(
                "{}: no 2D semantic masks: image-guided refinement and the 3D-2D consistency \
                 check are skipped",
                s.name
            ));
        }
    }
    plan
}
