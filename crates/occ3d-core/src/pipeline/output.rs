//! Writes pipeline results in the Occ3D release layout (`crate::release::layout`): the labels,
//! `annotations.json` (ego poses, camera intrinsics/extrinsics, image paths, prev/next) and our
//! own `generation.json`, which records the source scene root (relative to the output) and the
//! configuration so that `check` and the inspector find the images, masks and truth.

use std::collections::BTreeMap;
use std::path::{Component, Path, PathBuf};

use super::KeyframeStats;
use super::config::PipelineConfig;
use crate::datasets::source::{SceneSource, open_scenes};
use crate::error::{Error, Result};
use crate::geometry::Pose;
use crate::io::npz::write_atomic;
use crate::release::layout::{ReleaseLayout, recorded_label_path};
use crate::release::{Annotations, CameraRecord, FrameRecord, PoseRecord};
use crate::scene::Sequence;

/// `generation.json`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GenerationRecord {
    /// The nuScenes-layout root the labels were generated from, relative to the output root
    /// when possible.
    pub source: PathBuf,
    /// The table folder (`v1.0-mini`), when one was named.
    pub version: Option<String>,
    /// The configuration used.
    pub config: PipelineConfig,
    /// What each stage did on each keyframe written, by sample token (among others, how many
    /// static points had no labelled neighbour and were labelled by the `unlabelled` rule).
    #[serde(default)]
    pub keyframes: BTreeMap<String, KeyframeStats>,
}

impl GenerationRecord {
    /// Reads `<root>/generation.json`.
    pub fn load(root: &Path) -> Result<GenerationRecord> {
        let path = ReleaseLayout::of(root).generation();
        let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
        serde_json::from_str(&text).map_err(|e| Error::bad_file(&path, e.to_string()))
    }

    /// The source root as a path usable from here.
    pub fn source_root(&self, root: &Path) -> PathBuf {
        if self.source.is_absolute() {
            self.source.clone()
        } else {
            root.join(&self.source)
        }
    }
}

/// The source dataset of the generated `root` (at `scene_root` when given, else where its
/// `generation.json` says), with that record.
pub fn open_source(
    root: &Path,
    scene_root: Option<&Path>,
) -> Result<(Box<dyn SceneSource>, GenerationRecord)> {
    let record = GenerationRecord::load(root)?;
    let source = scene_root.map_or_else(|| record.source_root(root), Path::to_path_buf);
    Ok((open_scenes(&source, record.version.as_deref())?, record))
}

fn pose_record(p: &Pose) -> PoseRecord {
    PoseRecord {
        translation: p.translation.to_array(),
        rotation: p.rotation_wxyz(),
    }
}

/// The `annotations.json` entries of `seq` (every keyframe, with paths relative to `out`).
pub fn scene_infos(seq: &Sequence, out: &Path) -> BTreeMap<String, FrameRecord> {
    let n = seq.keyframes.len();
    let mut frames = BTreeMap::new();
    for (i, kf) in seq.keyframes.iter().enumerate() {
        let token = |j: Option<usize>| j.map_or(String::new(), |j| seq.keyframes[j].token.clone());
        let camera_sensor = kf
            .cameras
            .iter()
            .map(|c| {
                let k = &c.camera.intrinsics;
                (
                    c.token.clone(),
                    CameraRecord {
                        img_path: relative(&c.image_path, out).to_string_lossy().into_owned(),
                        intrinsic: *k,
                        distortion: c.camera.lens.map(|l| l.distortion()),
                        extrinsic: pose_record(&c.camera.cam_to_ego),
                        ego_pose: pose_record(&c.ego_to_global),
                    },
                )
            })
            .collect();
        frames.insert(
            kf.token.clone(),
            FrameRecord {
                timestamp: kf.timestamp,
                ego_pose: pose_record(&seq.sweeps[kf.lidar].ego_to_global),
                gt_path: recorded_label_path(&seq.name, &kf.token),
                prev: token(i.checked_sub(1)),
                next: token((i + 1 < n).then_some(i + 1)),
                camera_sensor,
                lidar_extrinsic: Some(pose_record(&seq.sweeps[kf.lidar].sensor_to_ego)),
            },
        );
    }
    frames
}

/// Writes `annotations.json` and `generation.json` atomically.
pub fn write_index(out: &Path, annotations: &Annotations, record: &GenerationRecord) -> Result<()> {
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let json = |v: serde_json::Result<String>, p: &Path| {
        v.map_err(|e| Error::Invalid(format!("{}: {e}", p.display())))
    };
    let ann = ReleaseLayout::of(out).annotations();
    write_atomic(
        &ann,
        json(serde_json::to_string_pretty(annotations), &ann)?.as_bytes(),
    )?;
    let generation = ReleaseLayout::of(out).generation();
    write_atomic(
        &generation,
        json(serde_json::to_string_pretty(record), &generation)?.as_bytes(),
    )
}

/// `path` relative to `base` when both are relative or both absolute, else `path` as given.
pub fn relative(path: &Path, base: &Path) -> PathBuf {
    let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let (p, b) = (abs(path), abs(base));
    let pc: Vec<Component> = p.components().collect();
    let bc: Vec<Component> = b.components().collect();
    let common = pc.iter().zip(&bc).take_while(|(a, b)| a == b).count();
    if common == 0 {
        return p;
    }
    let mut out = PathBuf::new();
    for _ in common..bc.len() {
        out.push("..");
    }
    for c in &pc[common..] {
        out.push(c.as_os_str());
    }
    out
}
