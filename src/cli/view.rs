//! `occ3d-studio view`: open the inspector window.

use std::path::PathBuf;

use occ3d_core::error::Result;

/// Open the inspector on a label file, an Occ3D release root or a generated root.
///
/// A generated root (written by `generate`) shows the camera images with the voxels reprojected,
/// the 2D masks' consistency figures and the truth diff of synthetic scenes. With no path, the
/// bundled sample scene's generated labels open. Needs a display; for images without one, use
/// `render`.
#[derive(clap::Args, Debug)]
pub struct ViewArgs {
    /// labels.npz, a release root (gts/ + annotations.json) or a generated root.
    pub path: Option<PathBuf>,
}

pub fn run(args: ViewArgs) -> Result<()> {
    let path = match args.path {
        Some(p) => p,
        None => occ3d_inspector::bundled_sample()?,
    };
    occ3d_inspector::run(path)
}
