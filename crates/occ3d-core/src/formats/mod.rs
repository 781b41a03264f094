//! Occupancy formats of the field beside Occ3D's own: one module per format, each reading and
//! writing its own files in its own grid, frame and classes, a common label ([`FormatLabel`]),
//! detection by name and content, and conversion between them through a documented class
//! mapping and resampling by voxel centre ([`convert`]).
//!
//! Formats today: Occ3D-nuScenes and Occ3D-Waymo (through [`crate::io`]), OpenOcc v1 and v2 (the
//! CVPR 2024 occupancy-and-flow set), SurroundOcc, OpenOccupancy, SemanticKITTI SSC and UniOcc
//! (read only). The layouts are those of
//! each format's own loader, as `reference/OTHER-FORMATS.md` records them.

mod class_array;
pub mod convert;
mod detect;
pub mod folder;
pub mod label;
pub mod mapping;
pub mod occ3d;
pub mod openocc_v1;
pub mod openocc_v2;
pub mod openoccupancy;
pub mod semantickitti;
mod sparse_rows;
pub mod surroundocc;
pub mod uniocc;

use std::path::Path;

use crate::error::{Error, Result};
use crate::grid::GridSpec;
use crate::label::{Flavour, OccLabel};
use crate::taxonomy::Taxonomy;

pub use convert::{ConvertReport, LidarExtrinsic, Losses, convert, resample};
pub use detect::detect;
pub use label::FormatLabel;

/// A file format of occupancy labels (or predictions in the same layout).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Format {
    /// Occ3D-nuScenes `labels.npz` (and predictions as `semantics`, `arr_0` or `pred`).
    Occ3d,
    /// Occ3D-Waymo npz (`voxel_label`, free stored as 23).
    Occ3dWaymo,
    /// OpenOcc v1: (n, 2) rows `[flat index, class]`, LiDAR frame.
    OpenOccV1,
    /// OpenOcc v2: `semantics` of any integer dtype and `flow` (X, Y, Z, 2), no masks.
    OpenOccV2,
    /// SurroundOcc: int64 (N, 4) rows `[x, y, z, class]` of occupied voxels, LiDAR frame.
    SurroundOcc,
    /// OpenOccupancy: (N, 4) rows `[z, y, x, class]` (or with velocity), LiDAR frame.
    OpenOccupancy,
    /// SemanticKITTI SSC: `.bin` / `.label` / `.invalid` / `.occluded` of one frame, or the
    /// MonoScene `_1_1.npy` form.
    SemanticKitti,
    /// UniOcc's npz (`occ_label`, `occ_mask_camera`), read only.
    UniOcc,
}

/// The frame a format's grid is laid in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Frame {
    /// The ego (vehicle) frame, as Occ3D.
    Ego,
    /// The top LiDAR's frame (SurroundOcc, SemanticKITTI).
    Lidar,
}

impl Format {
    /// Every format, in the order `--format` and `--to` list them.
    pub const ALL: [Format; 8] = [
        Format::Occ3d,
        Format::Occ3dWaymo,
        Format::OpenOccV1,
        Format::OpenOccV2,
        Format::SurroundOcc,
        Format::OpenOccupancy,
        Format::SemanticKitti,
        Format::UniOcc,
    ];

    /// The name on the command line (`openocc-v2`).
    pub fn name(self) -> &'static str {
        match self {
            Format::Occ3d => "occ3d",
            Format::Occ3dWaymo => "occ3d-waymo",
            Format::OpenOccV1 => "openocc-v1",
            Format::OpenOccV2 => "openocc-v2",
            Format::SurroundOcc => "surroundocc",
            Format::OpenOccupancy => "openoccupancy",
            Format::SemanticKitti => "semantickitti",
            Format::UniOcc => "uniocc",
        }
    }

    /// The format named `name` ([`Format::name`]).
    pub fn parse(name: &str) -> Result<Format, String> {
        Format::ALL
            .into_iter()
            .find(|f| f.name() == name)
            .ok_or_else(|| {
                let names: Vec<_> = Format::ALL.iter().map(|f| f.name()).collect();
                format!("unknown format '{name}'; formats: {}", names.join(", "))
            })
    }

    /// The classes of the format, as they are held in memory (see each module for how they
    /// relate to the ids in its files).
    pub fn taxonomy(self) -> &'static Taxonomy {
        match self {
            Format::Occ3d => &crate::taxonomy::OCC3D_NUSCENES,
            Format::Occ3dWaymo => &crate::taxonomy::OCC3D_WAYMO,
            Format::OpenOccV1 => &openocc_v1::TAXONOMY,
            Format::OpenOccV2 => &openocc_v2::TAXONOMY,
            Format::SurroundOcc => &surroundocc::TAXONOMY,
            Format::OpenOccupancy => &openoccupancy::TAXONOMY,
            Format::SemanticKitti => &semantickitti::TAXONOMY,
            Format::UniOcc => &uniocc::TAXONOMY,
        }
    }

    /// The grid the format's files are laid on.
    pub fn grid(self) -> GridSpec {
        match self {
            Format::Occ3d | Format::Occ3dWaymo | Format::OpenOccV2 | Format::UniOcc => {
                GridSpec::OCC3D_NUSCENES
            }
            Format::OpenOccV1 => openocc_v1::GRID,
            Format::SurroundOcc => surroundocc::GRID,
            Format::OpenOccupancy => openoccupancy::GRID,
            Format::SemanticKitti => semantickitti::GRID,
        }
    }

    /// The Occ3D release flavour of an Occ3D format, `None` for the others.
    pub fn flavour(self) -> Option<Flavour> {
        match self {
            Format::Occ3d => Some(Flavour::Nuscenes),
            Format::Occ3dWaymo => Some(Flavour::Waymo),
            _ => None,
        }
    }

    /// The Occ3D format of release flavour `flavour`.
    pub fn of_flavour(flavour: Flavour) -> Format {
        match flavour {
            Flavour::Nuscenes => Format::Occ3d,
            Flavour::Waymo => Format::Occ3dWaymo,
        }
    }

    /// The frame of the format's grid.
    pub fn frame(self) -> Frame {
        match self {
            Format::Occ3d | Format::Occ3dWaymo | Format::OpenOccV2 | Format::UniOcc => Frame::Ego,
            Format::OpenOccV1
            | Format::SurroundOcc
            | Format::OpenOccupancy
            | Format::SemanticKitti => Frame::Lidar,
        }
    }
}

impl serde::Serialize for Format {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl std::fmt::Display for Format {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Reads `path` in `format`, or in the format [`detect`] finds when `None`.
pub fn read(path: &Path, format: Option<Format>) -> Result<FormatLabel> {
    let format = match format {
        Some(f) => f,
        None => detect(path)?,
    };
    match format {
        Format::Occ3d | Format::Occ3dWaymo => occ3d::read(path, format),
        Format::OpenOccV1 => openocc_v1::read(path),
        Format::OpenOccV2 => openocc_v2::read(path),
        Format::SurroundOcc => surroundocc::read(path),
        Format::OpenOccupancy => openoccupancy::read(path),
        Format::SemanticKitti => semantickitti::read(path),
        Format::UniOcc => uniocc::read(path),
    }
}

/// Reads `path` (in `format`, or the detected one) and brings it to format `to`: its grid and
/// classes ([`resample`]). A change of frame needs the rig's LiDAR `extrinsic`; without one,
/// only formats in the same frame convert.
pub fn read_as(
    path: &Path,
    format: Option<Format>,
    to: Format,
    extrinsic: Option<&LidarExtrinsic>,
) -> Result<FormatLabel> {
    let label = read(path, format)?;
    if label.format == to {
        return Ok(label);
    }
    let extrinsic = match extrinsic {
        Some(e) => e,
        None if label.format.frame() == to.frame() => &LidarExtrinsic::nuscenes_default(),
        None => {
            return Err(Error::bad_file(
                path,
                format!(
                    "{} files are in the {:?} frame and {to} in the {:?} frame; convert it first \
                     with `occ3d-studio convert --lidar-extrinsic ...`",
                    label.format,
                    label.format.frame(),
                    to.frame()
                ),
            ));
        }
    };
    let (label, _) =
        resample(&label, to, extrinsic).map_err(|e| Error::bad_file(path, e.to_string()))?;
    Ok(label)
}

/// The semantics of [`read_as`], which must be shaped `dims` (the labels they go with).
pub fn read_semantics_as(
    path: &Path,
    format: Option<Format>,
    to: Format,
    extrinsic: Option<&LidarExtrinsic>,
    dims: [usize; 3],
) -> Result<crate::grid::Dense3<u8>> {
    let label = read_as(path, format, to, extrinsic)?;
    if label.grid.dims != dims {
        return Err(Error::bad_file(
            path,
            format!(
                "in {to} it is {:?} voxels, the labels {dims:?}",
                label.grid.dims
            ),
        ));
    }
    Ok(label.semantics)
}

/// A label file of any format as the inspector and `render` show it.
pub struct ShownLabel {
    /// The file's format.
    pub format: Format,
    /// The label in the format's own classes: Occ3D whole through the release reader (general
    /// objects, pose, flow), the others through [`FormatLabel::to_occ_label`].
    pub label: OccLabel,
    /// Whether the masks are the file's, rather than every voxel that is not ignored.
    pub masks_from_file: bool,
}

/// Reads `path` in `format`, or in the detected one, for showing ([`ShownLabel`]).
pub fn read_shown(path: &Path, format: Option<Format>) -> Result<ShownLabel> {
    let format = match format {
        Some(f) => f,
        None => detect(path)?,
    };
    if format.flavour().is_some() {
        return Ok(match occ3d::read_file(path, format)? {
            occ3d::Occ3dFile::Label(label) => ShownLabel {
                format,
                label,
                masks_from_file: true,
            },
            // A prediction (`semantics` alone) is shown as a label without masks.
            occ3d::Occ3dFile::Prediction(prediction) => ShownLabel {
                format,
                label: prediction.to_occ_label(),
                masks_from_file: false,
            },
        });
    }
    let read = read(path, Some(format))?;
    Ok(ShownLabel {
        format,
        masks_from_file: read.mask_camera.is_some(),
        label: read.to_occ_label(),
    })
}

/// Writes `label` at `path` in its own format, atomically. The label must be on its format's
/// grid ([`convert`] brings it there); Occ3D's files also carry other grids.
pub fn write(path: &Path, label: &FormatLabel) -> Result<()> {
    label
        .validate()
        .map_err(|m| Error::Invalid(format!("{}: refusing to write: {m}", path.display())))?;
    if label.format.flavour().is_none() && label.grid != label.format.grid() {
        return Err(Error::Invalid(format!(
            "{}: {} files are on {}, this label is on {}",
            path.display(),
            label.taxonomy().name,
            label.format.grid(),
            label.grid
        )));
    }
    match label.format {
        Format::Occ3d | Format::Occ3dWaymo => occ3d::write(path, label),
        Format::OpenOccV1 => openocc_v1::write(path, label),
        Format::OpenOccV2 => openocc_v2::write(path, label),
        Format::SurroundOcc => surroundocc::write(path, label),
        Format::OpenOccupancy => openoccupancy::write(path, label),
        Format::SemanticKitti => semantickitti::write(path, label),
        Format::UniOcc => uniocc::write(path, label),
    }
}
