//! The paths of an Occ3D release root, spelled in this one place for every reader and writer:
//! `gts/<scene>/<token>/labels.npz`, `annotations.json`, our `generation.json`, the scene
//! records of a sharded run under `scenes/`, and the review's `review.json` and its cache; and
//! where the synthetic scenes keep their exact truth.

use std::path::{Path, PathBuf};

/// The label file of a keyframe (and of a folder holding one label).
pub const LABEL_FILE: &str = "labels.npz";

/// The folder of the labels.
const GTS: &str = "gts";

/// The paths of the release root `root`.
#[derive(Clone, Copy, Debug)]
pub struct ReleaseLayout<'a> {
    root: &'a Path,
}

impl<'a> ReleaseLayout<'a> {
    /// The layout of `root`.
    pub fn of(root: &'a Path) -> ReleaseLayout<'a> {
        ReleaseLayout { root }
    }

    /// `gts/`, every scene's labels.
    pub fn gts(&self) -> PathBuf {
        self.root.join(GTS)
    }

    /// `gts/<scene>/`, the labels of one scene.
    pub fn scene_labels(&self, scene: &str) -> PathBuf {
        self.gts().join(scene)
    }

    /// `gts/<scene>/<token>/labels.npz`.
    pub fn label(&self, scene: &str, token: &str) -> PathBuf {
        self.scene_labels(scene).join(token).join(LABEL_FILE)
    }

    /// `annotations.json`.
    pub fn annotations(&self) -> PathBuf {
        self.root.join("annotations.json")
    }

    /// `generation.json`, what generated the labels.
    pub fn generation(&self) -> PathBuf {
        self.root.join("generation.json")
    }

    /// `scenes/`, the records each scene of a (sharded) run leaves.
    pub fn scene_records(&self) -> PathBuf {
        self.root.join("scenes")
    }

    /// `review.json`, the review statuses and notes.
    pub fn review(&self) -> PathBuf {
        self.root.join("review.json")
    }

    /// `review-cache.json`, the review queue's measures.
    pub fn review_cache(&self) -> PathBuf {
        self.root.join("review-cache.json")
    }
}

/// The finer grid's truth file beside [`LABEL_FILE`] (`synth --fine-truth-voxel`).
pub const FINE_TRUTH_FILE: &str = "labels_fine.npz";

/// Where `synth` writes a keyframe's exact truth beside its scene:
/// `<scene root>/truth/<scene>/<token>/`, holding [`LABEL_FILE`] and perhaps
/// [`FINE_TRUTH_FILE`].
pub fn truth_dir(scene_root: &Path, scene: &str, token: &str) -> PathBuf {
    scene_root.join("truth").join(scene).join(token)
}

/// A keyframe's label path as `annotations.json` records it, relative to the root.
pub fn recorded_label_path(scene: &str, token: &str) -> String {
    format!("{GTS}/{scene}/{token}/{LABEL_FILE}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_recorded_path_is_the_label_path_below_the_root() {
        let root = Path::new("/data/occ3d");
        let layout = ReleaseLayout::of(root);
        assert_eq!(
            layout.label("scene-0001", "abc"),
            root.join(recorded_label_path("scene-0001", "abc"))
        );
        assert_eq!(
            layout.label("s", "t"),
            Path::new("/data/occ3d/gts/s/t/labels.npz")
        );
        assert_eq!(layout.review(), Path::new("/data/occ3d/review.json"));
    }
}
