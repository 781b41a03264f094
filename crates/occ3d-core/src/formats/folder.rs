//! The frames of a folder holding label files of the field's other formats (SurroundOcc's
//! `*.pcd.bin.npy`, OpenOccupancy's `scene_*/occupancy/*.npy`, OpenOcc v1's rows,
//! SemanticKITTI's `sequences/*/voxels/*.bin`, npz files of any name), found by their names
//! alone: each file's format is told when it is read. Occ3D's own `gts/<scene>/<token>/` tree is
//! `release::find_gt_frames`'s.

use std::path::Path;

use super::semantickitti::PACKED_BYTES;
use crate::error::{Error, Result};
use crate::release::GtFrame;

/// Folders below the opened one that are searched at most.
const MAX_DEPTH: usize = 6;
/// Label files listed at most, so that opening the wrong folder (a whole disk) stays bounded.
pub const MAX_FILES: usize = 200_000;

/// The label files under `root`, sorted by folder and name: each frame's scene is its folder
/// relative to `root` (`08/voxels`; "" for `root` itself), its token the name without its
/// extensions (`000000`, a sample token).
pub fn folder_frames(root: &Path) -> Result<Vec<GtFrame>> {
    let mut out = Vec::new();
    let mut stack = vec![(root.to_path_buf(), 0)];
    while let Some((dir, depth)) = stack.pop() {
        let entries = std::fs::read_dir(&dir).map_err(|e| Error::io(&dir, e))?;
        for entry in entries {
            let path = entry.map_err(|e| Error::io(&dir, e))?.path();
            if path.is_dir() {
                if depth < MAX_DEPTH {
                    stack.push((path, depth + 1));
                }
                continue;
            }
            if !is_label_file(&path) {
                continue;
            }
            if out.len() == MAX_FILES {
                return Err(Error::bad_file(
                    root,
                    format!("more than {MAX_FILES} label files below; open a folder of one set"),
                ));
            }
            let scene = dir
                .strip_prefix(root)
                .unwrap_or(&dir)
                .to_string_lossy()
                .into_owned();
            out.push(GtFrame {
                scene,
                token: token_of(&path),
                path,
            });
        }
    }
    out.sort();
    Ok(out)
}

/// Whether the name (and for `.bin`, the size) says a label file: `.npz` but the copies the
/// editor keeps, `.npy`, and SemanticKITTI voxel `.bin` files of one packed grid (the sibling
/// `.label`, `.invalid` and `.occluded` files belong to the `.bin`'s frame).
fn is_label_file(path: &Path) -> bool {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
    if name.starts_with('.') || name.ends_with(".orig.npz") {
        return false;
    }
    match path.extension().and_then(|e| e.to_str()) {
        Some("npz" | "npy") => true,
        Some("bin") => std::fs::metadata(path).is_ok_and(|m| m.len() == PACKED_BYTES as u64),
        _ => false,
    }
}

/// The name without its extensions: `n008-...__LIDAR_TOP__1533.pcd.bin.npy` gives
/// `n008-...__LIDAR_TOP__1533`, `labels.npz` in a token folder gives the folder's name.
fn token_of(path: &Path) -> String {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
    if name == "labels.npz"
        && let Some(parent) = path.parent().and_then(|p| p.file_name())
    {
        return parent.to_string_lossy().into_owned();
    }
    name.split('.').next().unwrap_or(name).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_drop_every_extension() {
        assert_eq!(
            token_of(Path::new("a/x__LIDAR_TOP__1.pcd.bin.npy")),
            "x__LIDAR_TOP__1"
        );
        assert_eq!(token_of(Path::new("s/tok/labels.npz")), "tok");
        assert_eq!(token_of(Path::new("08/voxels/000010.bin")), "000010");
    }
}
