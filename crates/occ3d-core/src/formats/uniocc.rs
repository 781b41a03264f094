//! UniOcc (read only): `<dataset>/scene_XXX/<t>.npz` with `occ_label` (200, 200, 16) of unified
//! ids (0 undefined, 1 car, 2 bicycle, 3 motorcycle, 4 pedestrian, 5 traffic_cone, 6 vegetation,
//! 7 road, 8 terrain, 9 building, 10 free) and `occ_mask_camera`, at 0.4 m. Its viewer draws the
//! grid over `[-40, -40, -1, 40, 40, 5.4]` m (taken here) while its `OccFrameToEgoFrame` puts
//! voxel 0 at z = -2.2 m, so heights may be off by up to a voxel. Its flow arrays are in voxels
//! per frame at the source dataset's rate, which the file does not state: they are named, not
//! read. UniOcc states no mapping to Occ3D's classes, so none is guessed.

use std::path::Path;

use super::{Format, FormatLabel, class_array};
use crate::error::{Error, Result};
use crate::grid::Dense3;
use crate::io::npy::shape_str;
use crate::io::npz::NpzReader;
use crate::taxonomy::{Taxonomy, class};

/// UniOcc's unified classes, ids as in its files.
pub const TAXONOMY: Taxonomy = Taxonomy {
    name: "UniOcc",
    general_object: 0,
    classes: &[
        class(0, "undefined", [0, 0, 0]),
        class(1, "car", [255, 158, 0]),
        class(2, "bicycle", [220, 20, 60]),
        class(3, "motorcycle", [255, 61, 99]),
        class(4, "pedestrian", [0, 0, 230]),
        class(5, "traffic_cone", [47, 79, 79]),
        class(6, "vegetation", [0, 175, 0]),
        class(7, "road", [0, 207, 191]),
        class(8, "terrain", [112, 180, 60]),
        class(9, "building", [222, 184, 135]),
        class(10, "free", [255, 255, 255]),
    ],
};

/// Reads a UniOcc frame.
pub fn read(path: &Path) -> Result<FormatLabel> {
    let mut npz = NpzReader::open(path)?;
    let mut label = FormatLabel::empty(Format::UniOcc);
    let dims = label.grid.dims;
    label.semantics = class_array::read(&mut npz, "occ_label", dims, &TAXONOMY)?;
    if let Some(mask) = npz.read_optional("occ_mask_camera")? {
        if mask.shape != dims || mask.dtype.size() != 1 || mask.data().iter().any(|&v| v > 1) {
            return Err(npz.error(format!(
                "'occ_mask_camera' is {} of shape {}, expected 0/1 of shape {}",
                mask.dtype.numpy_name(),
                shape_str(&mask.shape),
                shape_str(&dims)
            )));
        }
        label.mask_camera = Some(Dense3::from_vec(dims, mask.into_data()).expect("checked"));
    }
    label.unused_keys = npz
        .keys()
        .into_iter()
        .filter(|k| k != "occ_label" && k != "occ_mask_camera")
        .collect();
    Ok(label)
}

/// UniOcc is read only.
pub fn write(path: &Path, _label: &FormatLabel) -> Result<()> {
    Err(Error::Invalid(format!(
        "{}: UniOcc is read only here (its flow units and frame are not stated)",
        path.display()
    )))
}
