//! SemanticKITTI semantic scene completion (and SSCBench-KITTI-360's same layout): one frame is
//! `NNNNNN.bin` (input occupancy), `.label` (raw uint16 label id per voxel), `.invalid` and
//! `.occluded`, on 256 x 256 x 32 voxels of 0.2 m over x [0, 51.2], y [-25.6, 25.6],
//! z [-2, 4.4] m in the scan's LiDAR frame, C order [x, y, z]. `.bin`, `.invalid` and
//! `.occluded` are bit-packed, most significant bit first (numpy's `unpackbits`). The MonoScene
//! form `NNNNNN_1_1.npy` is uint8 learning ids with 255 for invalid. SSCBench-KITTI-360's
//! `.invalid` may be one byte per voxel, unpacked, as its loader reads it; its `.label` ids go
//! through SemanticKITTI's `learning_map` here, not KITTI-360's own 19-class map.
//!
//! In memory the 19 learning classes (`learning_map` of `semantic-kitti.yaml`: 1 car .. 19
//! traffic-sign) are ids 0-18, `occupied` (19) holds the voxels of a `.bin` read without a
//! `.label`, and `empty` (20) is free. Raw ids that the learning map sends to 0, other than 0
//! itself, are ignored by the benchmark, as `.invalid` voxels are: both go to `ignored`.

use std::path::{Path, PathBuf};

use super::{Format, FormatLabel};
use crate::error::{Error, Result};
use crate::grid::{Dense3, GridSpec, unflat};
use crate::io::npy::{DType, NpyArray, shape_str};
use crate::io::npz::write_atomic;
use crate::taxonomy::{Taxonomy, class};

/// The SSC grid (LiDAR frame of the scan).
pub const GRID: GridSpec = GridSpec {
    min: [0.0, -25.6, -2.0],
    voxel_size: [0.2, 0.2, 0.2],
    dims: [256, 256, 32],
};

/// The in-memory id of a `.bin` voxel whose class is not known.
pub const OCCUPIED: u8 = 19;
/// The in-memory id of empty space.
pub const EMPTY: u8 = 20;

/// SemanticKITTI's learning classes in memory (see the module documentation), with the colours
/// of `semantic-kitti.yaml` (given there as BGR).
pub const TAXONOMY: Taxonomy = Taxonomy {
    name: "SemanticKITTI",
    general_object: EMPTY,
    classes: &[
        class(0, "car", [100, 150, 245]),
        class(1, "bicycle", [100, 230, 245]),
        class(2, "motorcycle", [30, 60, 150]),
        class(3, "truck", [80, 30, 180]),
        class(4, "other-vehicle", [0, 0, 255]),
        class(5, "person", [255, 30, 30]),
        class(6, "bicyclist", [255, 40, 200]),
        class(7, "motorcyclist", [150, 30, 90]),
        class(8, "road", [255, 0, 255]),
        class(9, "parking", [255, 150, 255]),
        class(10, "sidewalk", [75, 0, 75]),
        class(11, "other-ground", [175, 0, 75]),
        class(12, "building", [255, 200, 0]),
        class(13, "fence", [255, 120, 50]),
        class(14, "vegetation", [0, 175, 0]),
        class(15, "trunk", [135, 60, 0]),
        class(16, "terrain", [150, 240, 80]),
        class(17, "pole", [255, 240, 150]),
        class(18, "traffic-sign", [255, 0, 0]),
        class(OCCUPIED, "occupied", [128, 128, 128]),
        class(EMPTY, "empty", [255, 255, 255]),
    ],
};

/// `learning_map` of `semantic-kitti.yaml`: raw label id -> learning id (0 = unlabelled).
const LEARNING_MAP: [(u16, u8); 34] = [
    (0, 0),
    (1, 0),
    (10, 1),
    (11, 2),
    (13, 5),
    (15, 3),
    (16, 5),
    (18, 4),
    (20, 5),
    (30, 6),
    (31, 7),
    (32, 8),
    (40, 9),
    (44, 10),
    (48, 11),
    (49, 12),
    (50, 13),
    (51, 14),
    (52, 0),
    (60, 9),
    (70, 15),
    (71, 16),
    (72, 17),
    (80, 18),
    (81, 19),
    (99, 0),
    (252, 1),
    (253, 7),
    (254, 6),
    (255, 8),
    (256, 5),
    (257, 5),
    (258, 4),
    (259, 5),
];

/// [`LEARNING_MAP`] indexed by raw id, [`NOT_A_RAW_ID`] for ids the table does not have.
const LEARNING_OF_RAW: [u8; 260] = {
    let mut lut = [NOT_A_RAW_ID; 260];
    let mut i = 0;
    while i < LEARNING_MAP.len() {
        lut[LEARNING_MAP[i].0 as usize] = LEARNING_MAP[i].1;
        i += 1;
    }
    lut
};

/// The mark of [`LEARNING_OF_RAW`] for a raw id outside SemanticKITTI's label table.
const NOT_A_RAW_ID: u8 = u8::MAX;

/// `learning_map_inv`: the raw id written for learning ids 1-19.
const LEARNING_MAP_INV: [u16; 19] = [
    10, 11, 15, 18, 20, 30, 31, 32, 40, 44, 48, 49, 50, 51, 70, 71, 72, 80, 81,
];

/// Bytes of one bit-packed voxel file.
pub(super) const PACKED_BYTES: usize = 256 * 256 * 32 / 8;

/// The files of one frame, from any of them (or their common stem).
#[derive(Clone, Debug, PartialEq)]
pub struct FrameFiles {
    /// The path without extension.
    pub stem: PathBuf,
}

impl FrameFiles {
    /// The frame `path` belongs to.
    pub fn of(path: &Path) -> FrameFiles {
        let ext = path.extension().and_then(|e| e.to_str());
        let stem = match ext {
            Some("bin" | "label" | "invalid" | "occluded") => path.with_extension(""),
            _ => path.to_path_buf(),
        };
        FrameFiles { stem }
    }

    /// The frame's file with extension `ext`.
    pub fn file(&self, ext: &str) -> PathBuf {
        let mut name = self.stem.as_os_str().to_owned();
        name.push(".");
        name.push(ext);
        PathBuf::from(name)
    }
}

/// Reads a SemanticKITTI frame from any of its files, or a MonoScene `_1_1.npy`.
pub fn read(path: &Path) -> Result<FormatLabel> {
    if path.extension().and_then(|e| e.to_str()) == Some("npy") {
        return read_monoscene(path);
    }
    let files = FrameFiles::of(path);
    let mut label = FormatLabel::empty(Format::SemanticKitti);
    let (label_file, bin_file) = (files.file("label"), files.file("bin"));
    let mut ignored = match existing(&files.file("invalid")) {
        Some(f) => read_invalid(&f)?,
        None => vec![0; GRID.len()],
    };
    if let Some(f) = existing(&label_file) {
        label.semantics = read_raw_labels(&f, &mut ignored)?;
    } else if let Some(f) = existing(&bin_file) {
        let occupied = unpack(&f)?;
        label.semantics = Dense3::from_vec(
            GRID.dims,
            occupied
                .iter()
                .map(|&o| if o == 1 { OCCUPIED } else { EMPTY })
                .collect(),
        )
        .expect("grid-sized");
    } else {
        return Err(Error::bad_file(
            path,
            "no SemanticKITTI frame here: neither a .label nor a .bin file beside it",
        ));
    }
    if let Some(f) = existing(&files.file("occluded")) {
        unpack(&f)?;
        label.unused_keys.push("occluded".into());
    }
    label.ignored = Some(Dense3::from_vec(GRID.dims, ignored).expect("grid-sized"));
    Ok(label)
}

fn existing(path: &Path) -> Option<PathBuf> {
    path.is_file().then(|| path.to_path_buf())
}

/// An `.invalid` file: bit-packed (SemanticKITTI), or one byte per voxel (SSCBench-KITTI-360's
/// loader reads it so), 0 or 1.
fn read_invalid(path: &Path) -> Result<Vec<u8>> {
    let len = std::fs::metadata(path)
        .map_err(|e| Error::io(path, e))?
        .len();
    if len != GRID.len() as u64 {
        return unpack(path);
    }
    let bytes = read_exact_size(path, GRID.len(), "one byte per voxel of 256 x 256 x 32")?;
    if let Some(pos) = bytes.iter().position(|&b| b > 1) {
        return Err(Error::bad_file(
            path,
            format!(
                "holds {} at voxel {:?}; an unpacked .invalid holds 0 or 1",
                bytes[pos],
                unflat(GRID.dims, pos)
            ),
        ));
    }
    Ok(bytes)
}

/// The bits of a bit-packed voxel file, one byte (0 or 1) per voxel.
fn unpack(path: &Path) -> Result<Vec<u8>> {
    let bytes = read_exact_size(path, PACKED_BYTES, "one bit per voxel of 256 x 256 x 32")?;
    Ok(bytes
        .iter()
        .flat_map(|&b| (0..8).rev().map(move |bit| (b >> bit) & 1))
        .collect())
}

/// The file's bytes, refused unless it holds exactly `size` bytes (read no further).
fn read_exact_size(path: &Path, size: usize, what: &str) -> Result<Vec<u8>> {
    let len = std::fs::metadata(path)
        .map_err(|e| Error::io(path, e))?
        .len();
    if len != size as u64 {
        return Err(Error::bad_file(
            path,
            format!("{len} bytes, expected {size} ({what})"),
        ));
    }
    std::fs::read(path).map_err(|e| Error::io(path, e))
}

/// Learning classes of a raw `.label`, in memory ids; ignored raw ids are marked in `ignored`.
fn read_raw_labels(path: &Path, ignored: &mut [u8]) -> Result<Dense3<u8>> {
    let bytes = read_exact_size(
        path,
        GRID.len() * 2,
        "one uint16 per voxel of 256 x 256 x 32",
    )?;
    let mut semantics = vec![EMPTY; GRID.len()];
    for (f, raw) in bytes.chunks_exact(2).enumerate() {
        let raw = u16::from_le_bytes([raw[0], raw[1]]);
        let learning = LEARNING_OF_RAW
            .get(raw as usize)
            .copied()
            .filter(|&l| l != NOT_A_RAW_ID)
            .ok_or_else(|| {
                Error::bad_file(
                    path,
                    format!(
                        "raw label id {raw} at voxel {:?} is not in SemanticKITTI's label table",
                        unflat(GRID.dims, f)
                    ),
                )
            })?;
        match (raw, learning) {
            (0, _) => {}
            (_, 0) => ignored[f] = 1,
            (_, l) => semantics[f] = l - 1,
        }
    }
    Ok(Dense3::from_vec(GRID.dims, semantics).expect("grid-sized"))
}

/// A MonoScene / VoxFormer `_1_1.npy`: uint8 learning ids, 255 invalid.
fn read_monoscene(path: &Path) -> Result<FormatLabel> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let array = NpyArray::parse(bytes).map_err(|m| Error::bad_file(path, m))?;
    if array.dtype != DType::U8 || array.shape != GRID.dims {
        return Err(Error::bad_file(
            path,
            format!(
                "{} array of shape {}, expected uint8 of shape {}",
                array.dtype.numpy_name(),
                shape_str(&array.shape),
                shape_str(&GRID.dims)
            ),
        ));
    }
    let data = array.data();
    if let Some(pos) = data.iter().position(|&v| v > 19 && v != 255) {
        return Err(Error::bad_file(
            path,
            format!(
                "class id {} at voxel {:?}; learning ids are 0..19, 255 invalid",
                data[pos],
                unflat(GRID.dims, pos)
            ),
        ));
    }
    let mut label = FormatLabel::empty(Format::SemanticKitti);
    let semantics = data
        .iter()
        .map(|&v| match v {
            0 | 255 => EMPTY,
            l => l - 1,
        })
        .collect();
    label.semantics = Dense3::from_vec(GRID.dims, semantics).expect("grid-sized");
    label.ignored = Some(
        Dense3::from_vec(
            GRID.dims,
            data.iter().map(|&v| u8::from(v == 255)).collect(),
        )
        .expect("grid-sized"),
    );
    Ok(label)
}

/// Writes `label` as a frame at `path`'s stem: `.bin` (the voxels that are not empty),
/// `.invalid` (the ignored voxels) and `.label` (raw ids through `learning_map_inv`). A `.bin`
/// read without its `.label` has no classes to write, and is refused before anything is written.
pub fn write(path: &Path, label: &FormatLabel) -> Result<()> {
    let semantics = label.semantics.as_slice();
    if semantics.contains(&OCCUPIED) {
        return Err(Error::Invalid(format!(
            "{}: the input has occupied voxels without a class: nothing to write as .label",
            path.display()
        )));
    }
    let files = FrameFiles::of(path);
    write_atomic(
        &files.file("bin"),
        &pack(semantics.iter().map(|&s| s != EMPTY)),
    )?;
    let ignored = label.ignored.as_ref().map(|i| i.as_slice());
    let invalid = (0..GRID.len()).map(|f| ignored.is_some_and(|i| i[f] != 0));
    write_atomic(&files.file("invalid"), &pack(invalid))?;
    let raw: Vec<u8> = semantics
        .iter()
        .flat_map(|&s| {
            match s {
                EMPTY => 0u16,
                l => LEARNING_MAP_INV[l as usize],
            }
            .to_le_bytes()
        })
        .collect();
    write_atomic(&files.file("label"), &raw)
}

/// Bit-packs voxel flags, most significant bit first.
fn pack(bits: impl Iterator<Item = bool>) -> Vec<u8> {
    let mut out = vec![0u8; PACKED_BYTES];
    for (f, bit) in bits.enumerate() {
        if bit {
            out[f / 8] |= 0x80 >> (f % 8);
        }
    }
    out
}
