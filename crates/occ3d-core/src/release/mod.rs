//! The Occ3D release: its paths ([`layout`]), `annotations.json` (scene infos with ego poses,
//! camera intrinsics/extrinsics, image paths, prev/next), finding the ground-truth frames of a
//! root, and the lookup of prediction files by sample token.

pub mod layout;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::geometry::{Distortion, Pose};
use crate::metrics::rayiou::origins::KeyframeLidar;
use layout::{LABEL_FILE, ReleaseLayout};

/// A translation + `[w, x, y, z]` rotation as the release writes it.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PoseRecord {
    /// Metres.
    pub translation: [f64; 3],
    /// Quaternion `[w, x, y, z]`.
    pub rotation: [f64; 4],
}

impl PoseRecord {
    /// As a [`Pose`].
    pub fn pose(&self) -> Pose {
        Pose::from_nuscenes(self.translation, self.rotation)
    }
}

/// One camera of a frame in `annotations.json`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CameraRecord {
    /// Image path relative to the release root.
    pub img_path: String,
    /// 3x3 intrinsics.
    pub intrinsic: [[f64; 3]; 3],
    /// Lens distortion (OpenCV k1, k2, p1, p2, k3), for cameras that have one (Waymo's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distortion: Option<Distortion>,
    /// Camera -> ego.
    pub extrinsic: PoseRecord,
    /// Ego -> global at the image timestamp.
    pub ego_pose: PoseRecord,
}

/// One keyframe in `annotations.json`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FrameRecord {
    /// Microseconds.
    pub timestamp: u64,
    /// Ego -> global.
    pub ego_pose: PoseRecord,
    /// `gts/<scene>/<token>/labels.npz`.
    pub gt_path: String,
    /// Previous sample token ("" for none).
    #[serde(default)]
    pub prev: String,
    /// Next sample token ("" for none).
    #[serde(default)]
    pub next: String,
    /// Cameras by sample-data token.
    #[serde(default)]
    pub camera_sensor: BTreeMap<String, CameraRecord>,
    /// The keyframe's calibrated LIDAR_TOP -> ego, when the writer knew it (this project writes
    /// it; the official release does not carry it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lidar_extrinsic: Option<PoseRecord>,
}

/// `annotations.json`.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Annotations {
    /// Training scene names.
    #[serde(default)]
    pub train_split: Vec<String>,
    /// Validation scene names.
    #[serde(default)]
    pub val_split: Vec<String>,
    /// `scene_infos[scene][token]`.
    pub scene_infos: BTreeMap<String, BTreeMap<String, FrameRecord>>,
}

impl Annotations {
    /// Reads `annotations.json`.
    pub fn load(path: impl AsRef<Path>) -> Result<Annotations> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        serde_json::from_str(&text)
            .map_err(|e| Error::bad_file(path, format!("not a valid Occ3D annotations.json: {e}")))
    }

    /// The scene holding `token`.
    pub fn scene_of(&self, token: &str) -> Option<&str> {
        self.scene_infos
            .iter()
            .find(|(_, frames)| frames.contains_key(token))
            .map(|(s, _)| s.as_str())
    }

    /// The poses of every keyframe of `token`'s scene, in time order, and the index of `token`
    /// among them: what RayIoU's origins are computed from. Each keyframe's LiDAR is its own
    /// `lidar_extrinsic` when recorded, else `default_lidar`.
    pub fn scene_lidars(
        &self,
        token: &str,
        default_lidar: Pose,
    ) -> Option<(Vec<KeyframeLidar>, usize)> {
        let scene = self.scene_infos.get(self.scene_of(token)?)?;
        let mut frames: Vec<(&String, &FrameRecord)> = scene.iter().collect();
        frames.sort_by_key(|(_, f)| f.timestamp);
        let current = frames.iter().position(|(t, _)| *t == token)?;
        let lidars = frames
            .iter()
            .map(|(t, f)| KeyframeLidar {
                token: t.to_string(),
                ego_pose: f.ego_pose.pose(),
                lidar: f.lidar_extrinsic.map_or(default_lidar, |e| e.pose()),
            })
            .collect();
        Some((lidars, current))
    }
}

/// The exact truth that `synth` wrote beside a scene root for keyframe `token` of `scene`, on the
/// grid of `dims`: `truth/<scene>/<token>/labels.npz`, or `labels_fine.npz` (the finer grid);
/// `None` when neither is on that grid.
pub fn truth_label_path(
    scene_root: &Path,
    scene: &str,
    token: &str,
    dims: [usize; 3],
) -> Result<Option<PathBuf>> {
    let dir = layout::truth_dir(scene_root, scene, token);
    for name in [LABEL_FILE, layout::FINE_TRUTH_FILE] {
        let path = dir.join(name);
        if path.is_file() && crate::io::labels::LabelFile::open(&path)?.peek_dims()? == dims {
            return Ok(Some(path));
        }
    }
    Ok(None)
}

/// One ground-truth frame found on disk.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct GtFrame {
    /// Scene name ("" for a lone file).
    pub scene: String,
    /// Sample token.
    pub token: String,
    /// The label file or folder.
    pub path: PathBuf,
}

/// Ground-truth frames under `root`: a single label file (or a folder holding `labels.npz`), a
/// folder holding `gts/`, or a `gts` folder itself, laid out as `<scene>/<token>/labels.npz` (or the three-file form). Sorted.
pub fn find_gt_frames(root: &Path) -> Result<Vec<GtFrame>> {
    if root.is_file() {
        let token = root
            .parent()
            .and_then(|p| p.file_name())
            .filter(|_| root.file_name().is_some_and(|n| n == LABEL_FILE))
            .or_else(|| root.file_stem())
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        return Ok(vec![GtFrame {
            scene: String::new(),
            token,
            path: root.to_path_buf(),
        }]);
    }
    if root.join(LABEL_FILE).is_file() {
        return find_gt_frames(&root.join(LABEL_FILE));
    }
    let gts = if ReleaseLayout::of(root).gts().is_dir() {
        ReleaseLayout::of(root).gts()
    } else {
        root.to_path_buf()
    };
    let mut frames = Vec::new();
    for scene in sorted_dirs(&gts)? {
        for frame in sorted_dirs(&scene)? {
            if frame.join(LABEL_FILE).is_file() || frame.join("semantics.npz").is_file() {
                frames.push(GtFrame {
                    scene: file_name(&scene),
                    token: file_name(&frame),
                    path: frame.clone(),
                });
            }
        }
    }
    if frames.is_empty() {
        return Err(Error::bad_file(
            root,
            "no ground truth found: expected gts/<scene>/<token>/labels.npz or a labels.npz file",
        ));
    }
    frames.sort();
    Ok(frames)
}

/// Prediction files under `root` by token: `<token>.npz` anywhere below, or
/// `<token>/labels.npz` (the release's own tree layout). Fails on a token found twice.
pub fn index_predictions(root: &Path) -> Result<BTreeMap<String, PathBuf>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        let entries = std::fs::read_dir(&dir).map_err(|e| Error::io(&dir, e))?;
        for entry in entries {
            let path = entry.map_err(|e| Error::io(&dir, e))?.path();
            if path.is_dir() {
                stack.push(path);
                continue;
            }
            if path.extension().is_none_or(|e| e != "npz") {
                continue;
            }
            let token = if path.file_name().is_some_and(|n| n == LABEL_FILE) {
                file_name(path.parent().unwrap_or(root))
            } else {
                path.file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default()
            };
            if let Some(previous) = out.insert(token.clone(), path.clone()) {
                return Err(Error::bad_file(
                    &path,
                    format!(
                        "prediction for token {token} also found at {}",
                        previous.display()
                    ),
                ));
            }
        }
    }
    Ok(out)
}

fn sorted_dirs(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| Error::io(dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    Ok(dirs)
}

fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_truth_on_the_labels_grid_is_found_by_its_header() {
        use crate::grid::GridSpec;
        use crate::label::{Flavour, OccLabel};
        let dir = tempfile::tempdir().unwrap();
        let frame = dir.path().join("truth/scene-1/tok");
        std::fs::create_dir_all(&frame).unwrap();
        let coarse = OccLabel::empty(GridSpec::OCC3D_NUSCENES, Flavour::Nuscenes);
        let fine_grid = GridSpec::from_range(GridSpec::OCC3D_NUSCENES.range(), [0.8; 3]).unwrap();
        let fine = OccLabel::empty(fine_grid, Flavour::Nuscenes);
        crate::io::save_label(frame.join("labels.npz"), &coarse).unwrap();
        crate::io::save_label(frame.join("labels_fine.npz"), &fine).unwrap();
        let find = |dims| truth_label_path(dir.path(), "scene-1", "tok", dims).unwrap();
        assert_eq!(find(coarse.grid.dims), Some(frame.join("labels.npz")));
        assert_eq!(find(fine_grid.dims), Some(frame.join("labels_fine.npz")));
        assert_eq!(find([7, 7, 7]), None);
        assert_eq!(
            truth_label_path(dir.path(), "scene-1", "other", [7, 7, 7]).unwrap(),
            None
        );
    }

    #[test]
    fn scene_lidars_in_time_order_with_the_current_index() {
        // Two keyframes listed out of time order; b records its own LiDAR.
        let json = r#"{"scene_infos": {"scene-0001": {
            "b": {"timestamp": 2, "ego_pose": {"translation": [100, 10, 0], "rotation": [0.7071067811865476, 0, 0, 0.7071067811865476]}, "gt_path": "gts/scene-0001/b/labels.npz", "prev": "a", "next": "",
                  "lidar_extrinsic": {"translation": [0.5, 0.2, 2.0], "rotation": [1, 0, 0, 0]}},
            "a": {"timestamp": 1, "ego_pose": {"translation": [100, 0, 0], "rotation": [0.7071067811865476, 0, 0, 0.7071067811865476]}, "gt_path": "gts/scene-0001/a/labels.npz", "prev": "", "next": "b"}
        }}}"#;
        let ann: Annotations = serde_json::from_str(json).unwrap();
        assert_eq!(ann.scene_of("b"), Some("scene-0001"));
        let fallback = Pose {
            translation: glam::DVec3::new(1.0, 0.0, 1.8),
            ..Pose::IDENTITY
        };
        let (lidars, current) = ann.scene_lidars("b", fallback).unwrap();
        assert_eq!(current, 1);
        let tokens: Vec<&str> = lidars.iter().map(|l| l.token.as_str()).collect();
        assert_eq!(tokens, ["a", "b"]);
        assert_eq!(lidars[0].lidar, fallback);
        assert_eq!(lidars[1].lidar.translation, glam::DVec3::new(0.5, 0.2, 2.0));
        assert_eq!(
            lidars[1].ego_pose.translation,
            glam::DVec3::new(100.0, 10.0, 0.0)
        );
        assert!(ann.scene_lidars("zzz", fallback).is_none());
        let round_trip: Annotations =
            serde_json::from_str(&serde_json::to_string(&ann).unwrap()).unwrap();
        assert_eq!(round_trip, ann);
    }
}
