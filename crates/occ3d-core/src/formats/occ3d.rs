//! Occ3D-nuScenes and Occ3D-Waymo in the common label: the release readers and writer of
//! [`crate::io`], and prediction files (`semantics`, `arr_0` or `pred` alone), which have no
//! masks.

use std::path::Path;

use super::{Format, FormatLabel};
use crate::error::{Error, Result};
use crate::grid::{Dense3, GridSpec};
use crate::io::labels::{LabelFile, PREDICTION_KEYS, read_prediction_from};
use crate::io::npz::NpzReader;
use crate::io::{load_label, save_label};
use crate::label::OccLabel;

/// An Occ3D file as read: a whole label (masks, general objects, pose, flow) or a prediction
/// (semantics alone, no masks).
pub enum Occ3dFile {
    /// A label, through the release reader.
    Label(OccLabel),
    /// A prediction's semantics, on the release grid.
    Prediction(FormatLabel),
}

/// Reads an Occ3D label or prediction at `path` in `format` (Occ3D-nuScenes or -Waymo); the
/// archive is opened once, and a file of the other flavour is refused.
pub fn read_file(path: &Path, format: Format) -> Result<Occ3dFile> {
    let flavour = format.flavour().expect("an Occ3D format");
    let label = match path.is_file() {
        true => {
            let mut npz = NpzReader::open(path)?;
            if is_prediction(&npz) {
                let dims = GridSpec::OCC3D_NUSCENES.dims;
                let array = read_prediction_from(&mut npz, flavour, dims, Vec::new())?;
                let semantics = Dense3::from_vec(dims, array.into_data()).expect("validated");
                return Ok(Occ3dFile::Prediction(FormatLabel {
                    semantics,
                    ..FormatLabel::empty(format)
                }));
            }
            LabelFile::from_npz(path, npz)?.load()?
        }
        false => load_label(path)?,
    };
    if label.flavour != flavour {
        return Err(Error::bad_file(
            path,
            format!("an {} file, not {format}", label.taxonomy().name),
        ));
    }
    Ok(Occ3dFile::Label(label))
}

/// Reads an Occ3D label (masks included) or prediction (semantics only) at `path` as the
/// common label.
pub fn read(path: &Path, format: Format) -> Result<FormatLabel> {
    Ok(match read_file(path, format)? {
        Occ3dFile::Label(label) => from_occ_label(format, label),
        Occ3dFile::Prediction(prediction) => prediction,
    })
}

/// Whether the archive holds a prediction's array and no masks.
fn is_prediction(npz: &NpzReader) -> bool {
    let has_masks = ["mask_camera", "mask_lidar", "origin_voxel_state"]
        .iter()
        .any(|k| npz.contains(k));
    !has_masks && PREDICTION_KEYS.iter().any(|k| npz.contains(k))
}

/// The common label of an Occ3D label.
pub fn from_occ_label(format: Format, label: OccLabel) -> FormatLabel {
    FormatLabel {
        format,
        grid: label.grid,
        semantics: label.semantics,
        mask_lidar: Some(label.mask_lidar),
        mask_camera: Some(label.mask_camera),
        ignored: None,
        flow: label.flow,
        unused_keys: Vec::new(),
    }
}

/// Writes `label` as an Occ3D `labels.npz`. Without masks, every voxel that is not ignored is
/// written as observed.
pub fn write(path: &Path, label: &FormatLabel) -> Result<()> {
    save_label(path, &label.to_occ_label())
}
