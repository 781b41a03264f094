//! Which format a path holds, from its name and, where names are shared (`labels.npz`,
//! `.npy`), from the arrays' names, dtypes and shapes: an npz's entries are not inflated beyond
//! their headers, an npy is read no further than its header.

use std::io::Read;
use std::path::Path;

use super::Format;
use crate::error::{Error, Result};
use crate::io::npy::{DType, Header, shape_str};
use crate::io::npz::NpzReader;

/// The format of `path`: a file, or a folder holding a `labels.npz`.
pub fn detect(path: &Path) -> Result<Format> {
    if path.is_dir() {
        let inner = path.join("labels.npz");
        return match inner.is_file() {
            true => detect(&inner),
            // The older three-file Occ3D form.
            false => Ok(Format::Occ3d),
        };
    }
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    match ext {
        "bin" | "label" | "invalid" | "occluded" => Ok(Format::SemanticKitti),
        "npz" => detect_npz(path),
        "npy" => detect_npy(path, name),
        _ => Err(Error::bad_file(
            path,
            "cannot tell the format from the name (.npz, .npy, or SemanticKITTI's .bin, .label, \
             .invalid, .occluded); give --format",
        )),
    }
}

/// An npz: Occ3D-Waymo by its `voxel_label`; UniOcc by its `occ_label`; OpenOcc v2 by `flow`
/// or `semantics` in a dtype other than uint8, without masks; Occ3D otherwise (an Occ3D label
/// with a `flow` array too stays Occ3D).
fn detect_npz(path: &Path) -> Result<Format> {
    let mut npz = NpzReader::open(path)?;
    if npz.contains("voxel_label") {
        return Ok(Format::Occ3dWaymo);
    }
    if npz.contains("occ_label") {
        return Ok(Format::UniOcc);
    }
    let has_masks = npz.contains("mask_camera");
    if npz.contains("flow") && !has_masks {
        return Ok(Format::OpenOccV2);
    }
    if npz.contains("semantics") && !has_masks {
        let header = npz.header("semantics")?;
        if header.dtype != DType::U8 {
            return Ok(Format::OpenOccV2);
        }
    }
    Ok(Format::Occ3d)
}

/// An npy: rows of a sparse format (OpenOcc v1's (n, 2); OpenOccupancy's (N, 7), or (N, 4) in
/// an `occupancy` folder; SurroundOcc's (N, 4) named `*.pcd.bin.npy`, or metric float rows), or
/// SemanticKITTI's MonoScene (256, 256, 32).
fn detect_npy(path: &Path, name: &str) -> Result<Format> {
    let header = npy_header(path)?;
    let in_occupancy_folder = path
        .parent()
        .and_then(|p| p.file_name())
        .is_some_and(|n| n == "occupancy");
    let float = !header.dtype.is_integer();
    match header.shape.as_slice() {
        [_, 2] => Ok(Format::OpenOccV1),
        [_, 7] => Ok(Format::OpenOccupancy),
        [_, 4] if in_occupancy_folder => Ok(Format::OpenOccupancy),
        [_, 4] if name.ends_with(".pcd.bin.npy") || float || name == "pred.npy" => {
            Ok(Format::SurroundOcc)
        }
        [256, 256, 32] => Ok(Format::SemanticKitti),
        shape => Err(Error::bad_file(
            path,
            format!(
                "{} array of shape {} in {name}: {}; give --format",
                header.dtype.numpy_name(),
                shape_str(&header.shape),
                match shape {
                    [_, 4] =>
                        "integer (N, 4) rows are SurroundOcc's (named *.pcd.bin.npy) or \
                               OpenOccupancy's (in an occupancy folder)",
                    _ =>
                        "not the rows of OpenOcc v1, SurroundOcc or OpenOccupancy, nor a \
                          SemanticKITTI (256, 256, 32) grid",
                }
            ),
        )),
    }
}

/// The header of the `.npy` file at `path`, reading at most its first 64 KiB.
fn npy_header(path: &Path) -> Result<Header> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut head = Vec::new();
    file.take(1 << 16)
        .read_to_end(&mut head)
        .map_err(|e| Error::io(path, e))?;
    // Row files may be stored in Fortran order, which their readers accept.
    Header::parse_in_any_order(&head)
        .map_err(|m| Error::bad_file(path, m))?
        .map(|(header, _)| header)
        .ok_or_else(|| Error::bad_file(path, "truncated .npy header"))
}
