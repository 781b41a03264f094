//! Occ3D label files: `labels.npz` of Occ3D-nuScenes, the older three-file form (`semantics.npz`,
//! `mask_lidar.npz`, `mask_camera.npz`, each under `arr_0`), Occ3D-Waymo npz on both grids, and
//! prediction files (`semantics`, `arr_0` or `pred`). Arrays are read one at a time, so callers
//! that need only some of them (evaluation) inflate only those.

use std::path::{Path, PathBuf};

use rayon::prelude::*;

use super::flow::{FLOW_KEY, flow_array, read_flow};
use super::npy::{DType, NpyArray, element_i64, shape_str};
use super::npz::{NpzReader, write_npz};
use crate::error::{Error, Result};
use crate::grid::{Dense3, GridSpec};
use crate::label::{Flavour, OccLabel, check_binary, check_class_ids};
use crate::release::layout::LABEL_FILE;
use crate::taxonomy::WAYMO_FREE_STORED;

/// The per-voxel arrays of a label file, by meaning.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layer {
    /// Class ids.
    Semantics,
    /// LiDAR visibility mask.
    MaskLidar,
    /// Camera visibility mask.
    MaskCamera,
    /// Waymo camera field-of-view mask.
    Infov,
}

impl Layer {
    /// The key this layer has in a file of `flavour`.
    pub fn key(self, flavour: Flavour) -> &'static str {
        match (flavour, self) {
            (Flavour::Nuscenes, Layer::Semantics) => "semantics",
            (Flavour::Nuscenes, Layer::MaskLidar) => "mask_lidar",
            (Flavour::Nuscenes, Layer::MaskCamera) => "mask_camera",
            (Flavour::Nuscenes, Layer::Infov) => "infov",
            (Flavour::Waymo, Layer::Semantics) => "voxel_label",
            (Flavour::Waymo, Layer::MaskLidar) => "origin_voxel_state",
            (Flavour::Waymo, Layer::MaskCamera) => "final_voxel_state",
            (Flavour::Waymo, Layer::Infov) => "infov",
        }
    }
}

/// Optional keys we add to files whose grid is not the release's: they let any range and voxel
/// size round-trip, and numpy reads them as ordinary arrays.
const GRID_RANGE_KEY: &str = "grid_range";
const VOXEL_SIZE_KEY: &str = "voxel_size";
const GO_KEY: &str = "go_instances";
const SPLIT_FILES: [&str; 3] = ["semantics.npz", "mask_lidar.npz", "mask_camera.npz"];

#[derive(Clone)]
enum Source {
    Npz(NpzReader),
    /// The older release: one npz per array, each under `arr_0`.
    Split(PathBuf),
}

/// An opened label file whose arrays are read on demand.
#[derive(Clone)]
pub struct LabelFile {
    path: PathBuf,
    flavour: Flavour,
    source: Source,
    dims: Option<[usize; 3]>,
}

impl LabelFile {
    /// Opens a `labels.npz`, a Waymo npz, a folder holding either, or a folder (or one file) of
    /// the older three-file form.
    pub fn open(path: impl AsRef<Path>) -> Result<LabelFile> {
        let path = path.as_ref();
        if path.is_dir() {
            if path.join(LABEL_FILE).is_file() {
                return LabelFile::open(path.join(LABEL_FILE));
            }
            if SPLIT_FILES.iter().all(|f| path.join(f).is_file()) {
                return Ok(LabelFile::split(path));
            }
            return Err(Error::bad_file(
                path,
                "folder holds neither labels.npz nor semantics.npz, mask_lidar.npz and mask_camera.npz",
            ));
        }
        LabelFile::from_npz(path, NpzReader::open(path)?)
    }

    /// A label file over an opened archive (`path` names it in messages and locates the other
    /// files of the three-file form).
    pub fn from_npz(path: &Path, npz: NpzReader) -> Result<LabelFile> {
        let flavour = if npz.contains("semantics") {
            Flavour::Nuscenes
        } else if npz.contains("voxel_label") {
            Flavour::Waymo
        } else if npz.contains("arr_0") && is_split_member(path) {
            return Ok(LabelFile::split(path.parent().unwrap_or(Path::new("."))));
        } else {
            return Err(npz.error(format!(
                "not an Occ3D label file: no 'semantics' (nuScenes) or 'voxel_label' (Waymo) \
                 array; the archive holds: {}",
                npz.keys().join(", ")
            )));
        };
        Ok(LabelFile {
            path: path.to_path_buf(),
            flavour,
            source: Source::Npz(npz),
            dims: None,
        })
    }

    fn split(dir: &Path) -> LabelFile {
        LabelFile {
            path: dir.to_path_buf(),
            flavour: Flavour::Nuscenes,
            source: Source::Split(dir.to_path_buf()),
            dims: None,
        }
    }

    /// The file (or folder) opened.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Shape of the arrays read so far.
    pub fn dims(&self) -> Option<[usize; 3]> {
        self.dims
    }

    /// The grid shape of the semantics, from the array's header alone where the file is one
    /// archive (the three-file form reads the semantics).
    pub fn peek_dims(&mut self) -> Result<[usize; 3]> {
        let shape = match &mut self.source {
            Source::Npz(npz) => npz.shape(Layer::Semantics.key(self.flavour))?,
            Source::Split(_) => return Ok(self.read(Layer::Semantics)?.dims()),
        };
        shape.as_slice().try_into().map_err(|_| {
            Error::bad_file(
                &self.path,
                format!("semantics have shape {shape:?}, expected 3 dimensions"),
            )
        })
    }

    /// The release flavour detected from the keys.
    pub fn flavour(&self) -> Flavour {
        self.flavour
    }

    fn raw(&mut self, layer: Layer, buffer: Vec<u8>) -> Result<(PathBuf, NpyArray)> {
        match &mut self.source {
            Source::Npz(npz) => Ok((
                npz.path().to_path_buf(),
                npz.read_reusing(layer.key(self.flavour), buffer)?,
            )),
            Source::Split(dir) => {
                let file = dir.join(format!("{}.npz", layer.key(Flavour::Nuscenes)));
                let mut npz = NpzReader::open(&file)?;
                Ok((file, npz.read_reusing("arr_0", buffer)?))
            }
        }
    }

    fn has(&self, layer: Layer) -> bool {
        match &self.source {
            Source::Npz(npz) => npz.contains(layer.key(self.flavour)),
            Source::Split(dir) => {
                layer != Layer::Infov
                    && dir
                        .join(format!("{}.npz", layer.key(Flavour::Nuscenes)))
                        .is_file()
            }
        }
    }

    /// Reads one layer as 0/1 masks or class ids (Waymo free 23 becomes 15), validating dtype,
    /// shape and values.
    pub fn read(&mut self, layer: Layer) -> Result<Dense3<u8>> {
        let array = self.read_array(layer, Vec::new())?;
        let dims = shape3(&array.shape).expect("validated");
        Ok(Dense3::from_vec(dims, array.into_data()).expect("validated"))
    }

    /// [`LabelFile::read`] as a validated `uint8` array inflated into `buffer`'s allocation;
    /// evaluation loops use it to read thousands of frames without allocating.
    pub fn read_array(&mut self, layer: Layer, buffer: Vec<u8>) -> Result<NpyArray> {
        let (file, array) = self.raw(layer, buffer)?;
        let key = layer.key(self.flavour);
        let dims = shape3(&array.shape).ok_or_else(|| {
            Error::bad_file(
                &file,
                format!(
                    "'{key}' has shape {}, expected 3 dimensions [x, y, z]",
                    shape_str(&array.shape)
                ),
            )
        })?;
        self.same_shape(&file, key, dims)?;
        let bad = |m: String| Error::bad_file(&file, m);
        match layer {
            Layer::Semantics => {
                if array.dtype != DType::U8 {
                    return Err(bad(format!(
                        "'{key}' has dtype {}, expected uint8",
                        array.dtype.numpy_name()
                    )));
                }
                let mut array = array;
                if self.flavour == Flavour::Waymo {
                    let free = self.flavour.taxonomy().free_id();
                    for v in array.data_mut() {
                        if *v == WAYMO_FREE_STORED {
                            *v = free;
                        } else if *v == free {
                            *v = u8::MAX;
                        }
                    }
                }
                check_class_ids(array.data(), dims, self.flavour.taxonomy(), key).map_err(|m| {
                    if self.flavour == Flavour::Waymo {
                        bad(format!("{m} (free stored as {WAYMO_FREE_STORED})"))
                    } else {
                        bad(m)
                    }
                })?;
                Ok(array)
            }
            _ => mask_from(array, self.flavour, key).map_err(bad),
        }
    }

    /// Records `dims` as the arrays' shape, failing when an earlier array had another.
    fn same_shape(&mut self, file: &Path, key: &str, dims: [usize; 3]) -> Result<()> {
        if let Some(expected) = self.dims
            && expected != dims
        {
            return Err(Error::bad_file(
                file,
                format!(
                    "'{key}' has shape {}, other arrays of this label have {}",
                    shape_str(&dims),
                    shape_str(&expected)
                ),
            ));
        }
        self.dims = Some(dims);
        Ok(())
    }

    /// A layer read on another reader, checked against the shape of those read here.
    fn matching(&mut self, layer: Layer, read: Result<Dense3<u8>>) -> Result<Dense3<u8>> {
        let array = read?;
        self.same_shape(&self.file_of(layer), layer.key(self.flavour), array.dims())?;
        Ok(array)
    }

    /// The file a layer is read from (messages).
    fn file_of(&self, layer: Layer) -> PathBuf {
        match &self.source {
            Source::Npz(npz) => npz.path().to_path_buf(),
            Source::Split(dir) => dir.join(format!("{}.npz", layer.key(Flavour::Nuscenes))),
        }
    }

    /// The grid: from the optional `grid_range`/`voxel_size` keys, else the release grid that
    /// matches the array shape.
    pub fn grid(&mut self, dims: [usize; 3]) -> Result<GridSpec> {
        let explicit = match &mut self.source {
            Source::Npz(npz) => match (
                npz.read_optional(GRID_RANGE_KEY)?,
                npz.read_optional(VOXEL_SIZE_KEY)?,
            ) {
                (Some(r), Some(v)) => Some((npz.path().to_path_buf(), r, v)),
                _ => None,
            },
            Source::Split(_) => None,
        };
        if let Some((file, r, v)) = explicit {
            let (r, v) = (r.to_f64_vec(), v.to_f64_vec());
            if r.len() != 6 || v.len() != 3 || r.iter().chain(&v).any(|x| !x.is_finite()) {
                return Err(Error::bad_file(
                    &file,
                    "'grid_range' must hold 6 and 'voxel_size' 3 finite numbers",
                ));
            }
            let grid = GridSpec::from_range(r.try_into().unwrap(), v.try_into().unwrap())
                .map_err(|m| Error::bad_file(&file, m))?;
            if grid.dims != dims {
                return Err(Error::bad_file(
                    &file,
                    format!(
                        "grid_range/voxel_size give {:?} voxels but the arrays are {dims:?}",
                        grid.dims
                    ),
                ));
            }
            return Ok(grid);
        }
        GridSpec::release_for(dims).ok_or_else(|| {
            Error::bad_file(
                &self.path,
                format!(
                    "arrays of shape {} match no release grid (200x200x16 or 1600x1600x64) and \
                         the file has no 'grid_range'/'voxel_size'",
                    shape_str(&dims)
                ),
            )
        })
    }

    /// Reads every array into an [`OccLabel`].
    /// The arrays (semantics, both masks, and Waymo's `infov` and the general-object ids where
    /// present) inflate side by side, each through its own clone of the reader (they share the
    /// file's bytes); their results are then taken in file order, so that the first error
    /// reported is the first array's.
    pub fn load(mut self) -> Result<OccLabel> {
        let (mut lidar_file, mut camera_file) = (self.clone(), self.clone());
        let (mut infov_file, mut go_file) = (self.clone(), self.clone());
        let has_infov = self.has(Layer::Infov);
        let ((semantics, mask_lidar), (mask_camera, (infov, go))) = rayon::join(
            || {
                rayon::join(
                    || self.read(Layer::Semantics),
                    || lidar_file.read(Layer::MaskLidar),
                )
            },
            || {
                rayon::join(
                    || camera_file.read(Layer::MaskCamera),
                    || {
                        rayon::join(
                            || has_infov.then(|| infov_file.read(Layer::Infov)),
                            || match &mut go_file.source {
                                Source::Npz(npz) => npz.read_optional(GO_KEY),
                                Source::Split(_) => Ok(None),
                            },
                        )
                    },
                )
            },
        );
        let semantics = semantics?;
        let mask_lidar = self.matching(Layer::MaskLidar, mask_lidar)?;
        let mask_camera = self.matching(Layer::MaskCamera, mask_camera)?;
        let infov = infov.transpose()?;
        let grid = self.grid(semantics.dims())?;
        let (ego2global, go_instances, flow) = match &mut self.source {
            Source::Npz(npz) => (
                read_pose(npz)?,
                go_ids(npz, go?, semantics.dims())?,
                match npz.contains(FLOW_KEY) {
                    true => Some(read_flow(npz, semantics.dims())?),
                    false => None,
                },
            ),
            Source::Split(_) => (None, None, None),
        };
        Ok(OccLabel {
            grid,
            flavour: self.flavour,
            taxonomy: self.flavour.taxonomy(),
            semantics,
            mask_lidar,
            mask_camera,
            infov,
            ego2global,
            go_instances,
            flow,
        })
    }
}

fn is_split_member(path: &Path) -> bool {
    path.file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| SPLIT_FILES.contains(&n))
}

fn shape3(shape: &[usize]) -> Option<[usize; 3]> {
    <[usize; 3]>::try_from(shape).ok()
}

/// A mask as 0/1 bytes. nuScenes masks must be uint8 or bool holding 0/1; Waymo masks (dtypes
/// unverified in the release) may be any integer type, non-zero meaning observed.
fn mask_from(array: NpyArray, flavour: Flavour, key: &str) -> Result<NpyArray, String> {
    let dims = shape3(&array.shape).expect("checked by caller");
    match (flavour, array.dtype) {
        (Flavour::Nuscenes, DType::U8 | DType::Bool) => {
            check_binary(array.data(), dims, key)?;
            Ok(array)
        }
        (Flavour::Waymo, t) if t.is_integer() => {
            Ok(array.into_u8_with(|b| u8::from(b.iter().any(|&x| x != 0))))
        }
        (_, t) => Err(format!(
            "'{key}' has dtype {}, expected uint8 or bool",
            t.numpy_name()
        )),
    }
}

fn read_pose(npz: &mut NpzReader) -> Result<Option<[[f64; 4]; 4]>> {
    let Some(a) = npz.read_optional("ego2global")? else {
        return Ok(None);
    };
    let v = a.to_f64_vec();
    if a.shape != [4, 4] {
        return Err(npz.error(format!(
            "'ego2global' has shape {}, expected (4, 4)",
            shape_str(&a.shape)
        )));
    }
    if v.iter().any(|x| !x.is_finite()) {
        return Err(npz.error("'ego2global' holds non-finite numbers"));
    }
    Ok(Some(std::array::from_fn(|r| {
        std::array::from_fn(|c| v[r * 4 + c])
    })))
}

/// The general-object ids of `npz` as read (`GO_KEY`, when present), checked against `dims`.
fn go_ids(
    npz: &NpzReader,
    read: Option<NpyArray>,
    dims: [usize; 3],
) -> Result<Option<Dense3<u16>>> {
    let Some(a) = read else {
        return Ok(None);
    };
    if a.dtype != DType::U16 || shape3(&a.shape) != Some(dims) {
        return Err(npz.error(format!(
            "'{GO_KEY}' must be uint16 of shape {}, found {} {}",
            shape_str(&dims),
            a.dtype.numpy_name(),
            shape_str(&a.shape)
        )));
    }
    let data = a
        .data()
        .par_chunks_exact(2)
        .map(|c| u16::from_le_bytes([c[0], c[1]]))
        .collect();
    Ok(Some(
        Dense3::from_vec(dims, data).map_err(|m| npz.error(m))?,
    ))
}

/// Loads a label file of any supported flavour (see [`LabelFile::open`]).
pub fn load_label(path: impl AsRef<Path>) -> Result<OccLabel> {
    LabelFile::open(path)?.load()
}

/// Prediction keys, in the order they are tried: Occ3D eval, challenge `format_results`,
/// SparseOcc, and Waymo-style files.
pub const PREDICTION_KEYS: [&str; 4] = ["semantics", "arr_0", "pred", "voxel_label"];

/// Loads a prediction: the first of [`PREDICTION_KEYS`] present, any integer dtype (argmax
/// output is often int64), values checked against the taxonomy of `flavour`, shape `dims`.
pub fn load_prediction(
    path: impl AsRef<Path>,
    flavour: Flavour,
    dims: [usize; 3],
) -> Result<Dense3<u8>> {
    let array = read_prediction(path, flavour, dims, Vec::new())?;
    Ok(Dense3::from_vec(dims, array.into_data()).expect("validated shape"))
}

/// [`load_prediction`] as a validated `uint8` array inflated into `buffer`'s allocation.
pub fn read_prediction(
    path: impl AsRef<Path>,
    flavour: Flavour,
    dims: [usize; 3],
    buffer: Vec<u8>,
) -> Result<NpyArray> {
    read_prediction_from(&mut NpzReader::open(path)?, flavour, dims, buffer)
}

/// [`read_prediction`] of an archive already open.
pub fn read_prediction_from(
    npz: &mut NpzReader,
    flavour: Flavour,
    dims: [usize; 3],
    buffer: Vec<u8>,
) -> Result<NpyArray> {
    let key = PREDICTION_KEYS
        .into_iter()
        .find(|k| npz.contains(k))
        .ok_or_else(|| {
            npz.error(format!(
                "no prediction array (looked for {}); the archive holds: {}",
                PREDICTION_KEYS.join(", "),
                npz.keys().join(", ")
            ))
        })?;
    let array = npz.read_reusing(key, buffer)?;
    if shape3(&array.shape) != Some(dims) {
        return Err(npz.error(format!(
            "prediction '{key}' has shape {}, the ground truth is {}",
            shape_str(&array.shape),
            shape_str(&dims)
        )));
    }
    let taxonomy = flavour.taxonomy();
    let free = taxonomy.free_id();
    let stored_free = match flavour {
        Flavour::Waymo => WAYMO_FREE_STORED as i64,
        Flavour::Nuscenes => free as i64,
    };
    let n = taxonomy.num_classes() as i64;
    let dtype = array.dtype;
    if !dtype.is_integer() {
        return Err(npz.error(format!(
            "prediction '{key}' has dtype {}, expected an integer class id array",
            dtype.numpy_name()
        )));
    }
    // Out-of-range ids become 255 and are reported by the check below.
    // Waymo predictions may hold free as stored (23) or as loaded (15).
    let convert = |v: i64| match v {
        v if v == stored_free => free,
        v if (0..n).contains(&v) => v as u8,
        _ => u8::MAX,
    };
    let mut array = array;
    if dtype == DType::U8 {
        if flavour == Flavour::Waymo {
            for v in array.data_mut() {
                *v = convert(*v as i64);
            }
        }
    } else {
        array = array.into_u8_with(|b| convert(element_i64(dtype, b)));
    }
    check_class_ids(array.data(), dims, taxonomy, &format!("prediction '{key}'"))
        .map_err(|m| npz.error(m))?;
    Ok(array)
}

/// Writes `label` atomically in its flavour's layout. Non-release grids get `grid_range` and
/// `voxel_size` keys; GO instances are written as `go_instances` when present.
pub fn save_label(path: impl AsRef<Path>, label: &OccLabel) -> Result<()> {
    let path = path.as_ref();
    label
        .validate()
        .map_err(|m| Error::Invalid(format!("{}: refusing to write: {m}", path.display())))?;
    if !label.has_release_classes() {
        return Err(Error::Invalid(format!(
            "{}: refusing to write: the label holds {} classes, which an {} file cannot; \
             write it in its own format with `occ3d-studio convert`",
            path.display(),
            label.taxonomy().name,
            label.flavour.taxonomy().name
        )));
    }
    let dims = label.grid.dims.to_vec();
    let u8_array = |d: &Dense3<u8>| {
        NpyArray::new(DType::U8, dims.clone(), d.as_slice().to_vec()).expect("validated shape")
    };
    let semantics = match label.flavour {
        Flavour::Nuscenes => u8_array(&label.semantics),
        Flavour::Waymo => {
            let free = label.taxonomy().free_id();
            u8_array(
                &label
                    .semantics
                    .map(|v| if v == free { WAYMO_FREE_STORED } else { v }),
            )
        }
    };
    let mut arrays = vec![
        (Layer::Semantics.key(label.flavour), semantics),
        (
            Layer::MaskLidar.key(label.flavour),
            u8_array(&label.mask_lidar),
        ),
        (
            Layer::MaskCamera.key(label.flavour),
            u8_array(&label.mask_camera),
        ),
    ];
    if let Some(infov) = &label.infov {
        arrays.push(("infov", u8_array(infov)));
    }
    if let Some(pose) = &label.ego2global {
        let bytes = pose
            .iter()
            .flatten()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        arrays.push((
            "ego2global",
            NpyArray::new(DType::F64, vec![4, 4], bytes).expect("16 f64"),
        ));
    }
    if let Some(go) = &label.go_instances {
        let bytes = go.as_slice().iter().flat_map(|v| v.to_le_bytes()).collect();
        arrays.push((
            GO_KEY,
            NpyArray::new(DType::U16, dims.clone(), bytes).expect("validated shape"),
        ));
    }
    if let Some(flow) = &label.flow {
        arrays.push((FLOW_KEY, flow_array(label.grid.dims, Some(flow))));
    }
    if !GridSpec::RELEASE.contains(&label.grid) {
        let f64s = |v: &[f64]| {
            NpyArray::new(
                DType::F64,
                vec![v.len()],
                v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            )
            .expect("f64 vector")
        };
        arrays.push((GRID_RANGE_KEY, f64s(&label.grid.range())));
        arrays.push((VOXEL_SIZE_KEY, f64s(&label.grid.voxel_size)));
    }
    let refs: Vec<(&str, &NpyArray)> = arrays.iter().map(|(k, a)| (*k, a)).collect();
    write_npz(path, &refs)
}
