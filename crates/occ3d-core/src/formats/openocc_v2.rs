//! OpenOcc v2, the CVPR 2024 occupancy-and-flow set: `<scene>/<token>/labels.npz` with
//! `semantics` (200, 200, 16) of any integer dtype and `flow` (200, 200, 16, 2) float, m/s in the
//! ego frame, on Occ3D's grid, with no masks. Class ids are the file's: 0 car .. 15 vegetation,
//! 16 free (a permutation of Occ3D's without `others`). Other arrays (such as `instances`) are
//! ignored and named.

use std::path::Path;

use super::{Format, FormatLabel, class_array};
use crate::error::Result;
use crate::io::flow::{FLOW_KEY, flow_array, read_flow};
use crate::io::npy::{DType, NpyArray};
use crate::io::npz::{NpzReader, write_npz};
use crate::taxonomy::{Taxonomy, class};

/// OpenOcc v2's classes, ids as in its files.
pub const TAXONOMY: Taxonomy = Taxonomy {
    name: "OpenOcc v2",
    // No general-object class: `free` stands in, so no voxel is one.
    general_object: 16,
    classes: &[
        class(0, "car", [255, 158, 0]),
        class(1, "truck", [255, 99, 71]),
        class(2, "trailer", [255, 140, 0]),
        class(3, "bus", [255, 127, 80]),
        class(4, "construction_vehicle", [233, 150, 70]),
        class(5, "bicycle", [220, 20, 60]),
        class(6, "motorcycle", [255, 61, 99]),
        class(7, "pedestrian", [0, 0, 230]),
        class(8, "traffic_cone", [47, 79, 79]),
        class(9, "barrier", [112, 128, 144]),
        class(10, "driveable_surface", [0, 207, 191]),
        class(11, "other_flat", [175, 0, 75]),
        class(12, "sidewalk", [75, 0, 75]),
        class(13, "terrain", [112, 180, 60]),
        class(14, "manmade", [222, 184, 135]),
        class(15, "vegetation", [0, 175, 0]),
        class(16, "free", [255, 255, 255]),
    ],
};

/// The classes whose flow the 2024 challenge scores (mAVE): car, truck, trailer, bus,
/// construction_vehicle, bicycle, motorcycle, pedestrian.
pub const FLOW_CLASSES: [u8; 8] = [0, 1, 2, 3, 4, 5, 6, 7];

/// The archive name inside a token folder.
pub const LABEL_FILE: &str = "labels.npz";

/// Reads an OpenOcc v2 `labels.npz` (or the folder holding one).
pub fn read(path: &Path) -> Result<FormatLabel> {
    let file = if path.is_dir() {
        path.join(LABEL_FILE)
    } else {
        path.to_path_buf()
    };
    let mut npz = NpzReader::open(&file)?;
    let mut label = FormatLabel::empty(Format::OpenOccV2);
    let dims = label.grid.dims;
    label.semantics = class_array::read(&mut npz, "semantics", dims, &TAXONOMY)?;
    if npz.contains(FLOW_KEY) {
        label.flow = Some(read_flow(&mut npz, dims)?);
    }
    label.unused_keys = npz
        .keys()
        .into_iter()
        .filter(|k| k != "semantics" && k != FLOW_KEY)
        .collect();
    Ok(label)
}

/// Writes `label` as an OpenOcc v2 `labels.npz`: `semantics` uint8 and `flow` float32 (zero
/// where the label has none).
pub fn write(path: &Path, label: &FormatLabel) -> Result<()> {
    let dims = label.grid.dims;
    let semantics = NpyArray::new(
        DType::U8,
        dims.to_vec(),
        label.semantics.as_slice().to_vec(),
    )
    .expect("grid-sized");
    let flow = flow_array(dims, label.flow.as_deref());
    write_npz(path, &[("semantics", &semantics), (FLOW_KEY, &flow)])
}
