//! A dataset root as a set of named scenes, whatever its layout: a nuScenes v1.0 dataroot, or
//! Waymo Open Dataset segments (a `.tfrecord` file or a folder of them, one scene each).

use std::path::{Path, PathBuf};

use super::nuscenes::NuScenes;
use super::waymo::sequence::{read_segment, scene_name, segment_files};
use crate::error::{Error, Result};
use crate::label::Flavour;
use crate::scene::Sequence;

/// The scenes of a dataset root.
pub trait SceneSource: Sync {
    /// The root as opened.
    fn root(&self) -> &Path;
    /// The dataset, and so the label set generated labels are made in.
    fn flavour(&self) -> Flavour;
    /// Scene names in the dataset's order.
    fn scene_names(&self) -> Vec<String>;
    /// Reads scene `name`.
    fn sequence(&self, name: &str) -> Result<Sequence>;
    /// What the reader noticed about the root as a whole, one line each.
    fn warnings(&self) -> Vec<String>;
}

impl SceneSource for NuScenes {
    fn root(&self) -> &Path {
        NuScenes::root(self)
    }
    fn flavour(&self) -> Flavour {
        Flavour::Nuscenes
    }
    fn scene_names(&self) -> Vec<String> {
        NuScenes::scene_names(self)
            .into_iter()
            .map(str::to_string)
            .collect()
    }
    fn sequence(&self, name: &str) -> Result<Sequence> {
        NuScenes::sequence(self, name)
    }
    fn warnings(&self) -> Vec<String> {
        NuScenes::warnings(self).to_vec()
    }
}

/// Waymo segments, each a scene named after its file.
pub struct WaymoSegments {
    root: PathBuf,
    files: Vec<PathBuf>,
}

impl SceneSource for WaymoSegments {
    fn root(&self) -> &Path {
        &self.root
    }
    fn flavour(&self) -> Flavour {
        Flavour::Waymo
    }
    fn scene_names(&self) -> Vec<String> {
        self.files.iter().map(|f| scene_name(f)).collect()
    }
    fn sequence(&self, name: &str) -> Result<Sequence> {
        let file = self
            .files
            .iter()
            .find(|f| scene_name(f) == name)
            .ok_or_else(|| {
                Error::Invalid(format!("no segment {name} in {}", self.root.display()))
            })?;
        read_segment(file)
    }
    fn warnings(&self) -> Vec<String> {
        Vec::new()
    }
}

/// Opens `root`: Waymo segments when it is a `.tfrecord` or a folder holding some, a nuScenes
/// dataroot (with table folder `version` when it has several) otherwise.
pub fn open_scenes(root: &Path, version: Option<&str>) -> Result<Box<dyn SceneSource>> {
    if let Some(files) = segment_files(root)? {
        if version.is_some() {
            return Err(Error::Invalid(format!(
                "{}: --version names a nuScenes table folder, and this root holds Waymo segments",
                root.display()
            )));
        }
        let root = if root.is_file() {
            root.parent().unwrap_or(Path::new(".")).to_path_buf()
        } else {
            root.to_path_buf()
        };
        return Ok(Box::new(WaymoSegments { root, files }));
    }
    Ok(Box::new(NuScenes::open(root, version)?))
}

/// The sequence and index of the keyframe whose `sample` token is `token`.
pub fn find_keyframe(ds: &dyn SceneSource, token: &str) -> Result<(Sequence, usize)> {
    for name in ds.scene_names() {
        let seq = ds.sequence(&name)?;
        if let Some(kf) = seq.keyframes.iter().position(|k| k.token == token) {
            return Ok((seq, kf));
        }
    }
    Err(Error::bad_file(
        ds.root(),
        format!("no keyframe with sample token {token}"),
    ))
}
