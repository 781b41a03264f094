//! What the inspector can open, found from one path: a single label file of any format, an
//! Occ3D release root (`gts/` + `annotations.json`, images under the root), a folder of another
//! format's files (`formats::folder`), or a root written by `generate` whose
//! `generation.json` points at its nuScenes-layout scene (then camera images, 2D masks, truth
//! and single-frame LiDAR for the consistency figures are available).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::compare::CompareWith;
use crate::datasets::source::open_scenes;
use crate::error::{Error, Result};
use crate::formats::folder::folder_frames;
use crate::geometry::Pose;
use crate::pipeline::KeyframeStats;
use crate::pipeline::output::GenerationRecord;
use crate::release::layout::{LABEL_FILE, ReleaseLayout};
use crate::release::{Annotations, GtFrame, find_gt_frames, index_predictions, truth_label_path};
use crate::scene::Sequence;

/// The share of a keyframe's points labelled by the unlabelled-points rule from which the
/// inspector says that its static labels come from the rule (a few far sweep points do not).
pub const RULE_LABELLED_NOTICE: f64 = 0.1;

/// What kind of thing was opened.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SourceKind {
    /// One label file of any format (or a folder holding one `labels.npz`).
    LabelFile,
    /// A release root: `gts/` and, when present, `annotations.json`; or a folder of label files
    /// in another format.
    Release,
    /// A `generate` output beside its nuScenes-layout scene.
    Generated,
}

/// One frame of a source.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FrameRef {
    /// Scene name ("" for a lone file).
    pub scene: String,
    /// Sample token.
    pub token: String,
    /// The label file.
    pub label: PathBuf,
}

/// An opened source: its frames in scene and time order.
#[derive(Clone)]
pub struct Source {
    /// The path opened.
    pub root: PathBuf,
    /// Its kind.
    pub kind: SourceKind,
    /// Frames, grouped by scene, in time order where the source says it.
    pub frames: Vec<FrameRef>,
    /// Release metadata (cameras), when present.
    pub annotations: Option<Annotations>,
    /// The scene sequences of a generated root, by scene name.
    pub sequences: BTreeMap<String, Sequence>,
    /// The dataset root of a generated root (a nuScenes dataroot, or the folder of its Waymo
    /// segments).
    pub scene_root: Option<PathBuf>,
    /// A generated root's `generation.json`: the configuration (which `check` uses too) and what
    /// each keyframe's stages did.
    pub generation: Option<GenerationRecord>,
    /// Prediction files by token, once a prediction folder is opened.
    pub predictions: BTreeMap<String, PathBuf>,
    /// The label set each frame is compared with ("B"), once one is chosen.
    pub compare: Option<CompareWith>,
}

/// One keyframe of a scene, with what a scene edit needs of it.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneKeyframe {
    /// Its index in `Source::frames`.
    pub frame: usize,
    /// Sample token.
    pub token: String,
    /// The label file.
    pub label: PathBuf,
    /// Ego -> global, from `annotations.json`.
    pub ego_to_global: Pose,
}

impl Source {
    /// The keyframes of `scene` in order, with their ego poses; `None` when the source has no ego
    /// pose for one of them (a lone label file, a release without `annotations.json`).
    pub fn scene_keyframes(&self, scene: &str) -> Option<Vec<SceneKeyframe>> {
        let infos = self.annotations.as_ref()?.scene_infos.get(scene)?;
        self.frames
            .iter()
            .enumerate()
            .filter(|(_, f)| f.scene == scene)
            .map(|(i, f)| {
                infos.get(&f.token).map(|record| SceneKeyframe {
                    frame: i,
                    token: f.token.clone(),
                    label: f.label.clone(),
                    ego_to_global: record.ego_pose.pose(),
                })
            })
            .collect()
    }

    /// B as the labels of the root or folder at `path`, matched to these frames by token: an
    /// error when it holds none of them.
    pub fn comparison(&self, path: &Path) -> Result<CompareWith> {
        let b = Source::open(path)?;
        let by_token: BTreeMap<String, PathBuf> =
            b.frames.into_iter().map(|f| (f.token, f.label)).collect();
        if !self.frames.iter().any(|f| by_token.contains_key(&f.token)) {
            return Err(Error::bad_file(
                path,
                "none of its frames' tokens is among the open labels' frames",
            ));
        }
        Ok(CompareWith::Labels {
            root: path.to_path_buf(),
            by_token,
        })
    }

    /// The ego -> global pose of `frame`, when the source's `annotations.json` has it.
    pub fn ego_to_global(&self, frame: &FrameRef) -> Option<Pose> {
        let infos = self.annotations.as_ref()?.scene_infos.get(&frame.scene)?;
        infos.get(&frame.token).map(|record| record.ego_pose.pose())
    }

    /// How many keyframes `scene` has when every one has an ego pose (what [`Source::scene_keyframes`]
    /// would list), without building the list: the edit panel asks on every repaint.
    pub fn scene_keyframe_count(&self, scene: &str) -> Option<usize> {
        let infos = self.annotations.as_ref()?.scene_infos.get(scene)?;
        let mut frames = self.frames.iter().filter(|f| f.scene == scene);
        frames.try_fold(0, |n, f| infos.contains_key(&f.token).then_some(n + 1))
    }

    /// Opens `path` (see the module documentation).
    pub fn open(path: &Path) -> Result<Source> {
        if !path.exists() {
            return Err(Error::bad_file(path, "no such file or folder"));
        }
        let mut source = Source {
            root: path.to_path_buf(),
            kind: SourceKind::LabelFile,
            frames: Vec::new(),
            annotations: None,
            sequences: BTreeMap::new(),
            scene_root: None,
            generation: None,
            predictions: BTreeMap::new(),
            compare: None,
        };
        let gt = match find_gt_frames(path) {
            Ok(gt) => gt,
            Err(e) if path.is_dir() => {
                let other = folder_frames(path)?;
                if other.is_empty() {
                    return Err(e);
                }
                other
            }
            Err(e) => return Err(e),
        };
        source.frames = gt
            .into_iter()
            .map(|f| FrameRef {
                label: if f.path.is_dir() {
                    f.path.join(LABEL_FILE)
                } else {
                    f.path
                },
                scene: f.scene,
                token: f.token,
            })
            .collect();
        if path.is_file() {
            return Ok(source);
        }
        source.kind = SourceKind::Release;
        let ann = ReleaseLayout::of(path).annotations();
        if ann.is_file() {
            source.annotations = Some(Annotations::load(&ann)?);
        }
        if ReleaseLayout::of(path).generation().is_file() {
            let record = GenerationRecord::load(path)?;
            let scene_root = record.source_root(path);
            let ds = open_scenes(&scene_root, record.version.as_deref())?;
            let scenes: Vec<String> = source.frames.iter().map(|f| f.scene.clone()).collect();
            for name in scenes {
                if !source.sequences.contains_key(&name) {
                    source.sequences.insert(name.clone(), ds.sequence(&name)?);
                }
            }
            source.kind = SourceKind::Generated;
            source.scene_root = Some(ds.root().to_path_buf());
            source.generation = Some(record);
        }
        source.sort_by_time();
        Ok(source)
    }

    /// Orders frames within each scene by timestamp where the metadata has one.
    fn sort_by_time(&mut self) {
        let time = |f: &FrameRef| -> Option<u64> {
            if let Some(seq) = self.sequences.get(&f.scene) {
                return seq
                    .keyframes
                    .iter()
                    .find(|k| k.token == f.token)
                    .map(|k| k.timestamp);
            }
            let ann = self.annotations.as_ref()?;
            ann.scene_infos
                .get(&f.scene)?
                .get(&f.token)
                .map(|r| r.timestamp)
        };
        let mut keyed: Vec<(String, u64, FrameRef)> = self
            .frames
            .drain(..)
            .map(|f| (f.scene.clone(), time(&f).unwrap_or(0), f))
            .collect();
        keyed.sort_by(|a, b| (&a.0, a.1, &a.2.token).cmp(&(&b.0, b.1, &b.2.token)));
        self.frames = keyed.into_iter().map(|(_, _, f)| f).collect();
    }

    /// The counts of `frame`'s stages when at least [`RULE_LABELLED_NOTICE`] of its aggregated
    /// points had no labelled neighbour and got their class from the pipeline's
    /// unlabelled-points rule, painted from 2D masks or by height (a generated root records the
    /// counts per keyframe). On data without lidarseg it is most of the static world.
    pub fn labelled_by_rule(&self, frame: &FrameRef) -> Option<&KeyframeStats> {
        let stats = self.generation.as_ref()?.keyframes.get(&frame.token)?;
        let share = stats.labelled_by_rule as f64 / stats.points.max(1) as f64;
        (share >= RULE_LABELLED_NOTICE).then_some(stats)
    }

    /// Scene names in frame order.
    pub fn scenes(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for f in &self.frames {
            if out.last() != Some(&f.scene) {
                out.push(f.scene.clone());
            }
        }
        out
    }

    /// Index of the first frame of `scene`.
    pub fn first_frame_of(&self, scene: &str) -> Option<usize> {
        self.frames.iter().position(|f| f.scene == scene)
    }

    /// Opens a folder of predictions (matched by token; see `eval`).
    pub fn open_predictions(&mut self, dir: &Path) -> Result<usize> {
        self.predictions = index_predictions(dir)?;
        Ok(self
            .frames
            .iter()
            .filter(|f| self.predictions.contains_key(&f.token))
            .count())
    }

    /// The keyframe of a generated root's frame: its sequence and index.
    pub fn keyframe(&self, frame: &FrameRef) -> Option<(&Sequence, usize)> {
        let seq = self.sequences.get(&frame.scene)?;
        let kf = seq.keyframes.iter().position(|k| k.token == frame.token)?;
        Some((seq, kf))
    }

    /// The truth label of a generated root's frame, when the scene has one.
    /// The frames as the review model lists a root's keyframes.
    pub fn gt_frames(&self) -> Vec<GtFrame> {
        self.frames
            .iter()
            .map(|f| GtFrame {
                scene: f.scene.clone(),
                token: f.token.clone(),
                path: f.label.clone(),
            })
            .collect()
    }

    /// The pixel stride the camera masks of a generated root were cast with (1 otherwise).
    pub fn camera_pixel_stride(&self) -> u32 {
        self.generation
            .as_ref()
            .map_or(1, |g| g.config.visibility.camera_pixel_stride)
    }

    pub fn truth_path(&self, frame: &FrameRef, dims: [usize; 3]) -> Result<Option<PathBuf>> {
        match &self.scene_root {
            Some(root) => truth_label_path(root, &frame.scene, &frame.token, dims),
            None => Ok(None),
        }
    }
}
