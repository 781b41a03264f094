//! Occ3D-nuScenes and Occ3D-Waymo in the common label: the release readers and writer of
//! [`crate::io`], and prediction files (`semantics`, `arr_0` or `pred` alone), which have no
//! masks.

use std::path::Path;

use super::{Format, FormatLabel};
use crate::error::{Error, Result};
use crate::grid::{Dense3, GridSpec};
use crate::io::labels::{PREDICTION_KEYS, load_prediction};
use crate::io::npz::NpzReader;
use crate::io::{load_label, save_label};
use crate::label::{Flavour, OccLabel};

/// Reads an Occ3D label (masks included) or prediction (semantics only) at `path`.
pub fn read(path: &Path, format: Format) -> Result<FormatLabel> {
    let flavour = flavour_of(format);
    if path.is_file() && is_prediction(path)? {
        let grid = GridSpec::OCC3D_NUSCENES;
        let semantics = load_prediction(path, flavour, grid.dims)?;
        return Ok(FormatLabel {
            semantics,
            ..FormatLabel::empty(format)
        });
    }
    let label = load_label(path)?;
    if label.flavour != flavour {
        return Err(Error::bad_file(
            path,
            format!("an {} file, not {format}", label.taxonomy().name),
        ));
    }
    Ok(from_occ_label(format, label))
}

/// Whether the archive at `path` holds a prediction's array and no masks.
fn is_prediction(path: &Path) -> Result<bool> {
    let npz = NpzReader::open(path)?;
    let has_masks = ["mask_camera", "mask_lidar", "origin_voxel_state"]
        .iter()
        .any(|k| npz.contains(k));
    Ok(!has_masks && PREDICTION_KEYS.iter().any(|k| npz.contains(k)))
}

/// The common label of an Occ3D label.
pub fn from_occ_label(format: Format, label: OccLabel) -> FormatLabel {
    FormatLabel {
        format,
        grid: label.grid,
        semantics: label.semantics,
        mask_lidar: Some(label.mask_lidar),
        mask_camera: Some(label.mask_camera),
        ..FormatLabel::empty(format)
    }
}

/// Writes `label` as an Occ3D `labels.npz`. Without masks, every voxel that is not ignored is
/// written as observed.
pub fn write(path: &Path, label: &FormatLabel) -> Result<()> {
    let observed = || match &label.ignored {
        Some(ignored) => ignored.map(|i| u8::from(i == 0)),
        None => Dense3::filled(label.grid.dims, 1),
    };
    let occ = OccLabel {
        grid: label.grid,
        flavour: flavour_of(label.format),
        semantics: label.semantics.clone(),
        mask_lidar: label.mask_lidar.clone().unwrap_or_else(observed),
        mask_camera: label.mask_camera.clone().unwrap_or_else(observed),
        infov: None,
        ego2global: None,
        go_instances: None,
    };
    save_label(path, &occ)
}

fn flavour_of(format: Format) -> Flavour {
    match format {
        Format::Occ3dWaymo => Flavour::Waymo,
        _ => Flavour::Nuscenes,
    }
}
