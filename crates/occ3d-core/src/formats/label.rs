//! [`FormatLabel`]: one frame of occupancy in any format, on that format's grid and in its
//! classes, with whatever masks, ignore set and flow the format carries.

use super::Format;
use crate::grid::{Dense3, GridSpec};
use crate::label::{Flavour, OccLabel, check_binary, check_class_ids, check_flow, histogram};
use crate::taxonomy::Taxonomy;

/// One frame of occupancy as a format holds it. Class ids are the format's in-memory ids
/// ([`Format::taxonomy`]); `taxonomy().free_id()` is free space.
#[derive(Clone, Debug, PartialEq)]
pub struct FormatLabel {
    /// The format (decides classes, grid and frame).
    pub format: Format,
    /// The grid the arrays live on, in the format's frame.
    pub grid: GridSpec,
    /// Class id per voxel.
    pub semantics: Dense3<u8>,
    /// 1 where LiDAR observed the voxel, where the format has such a mask (Occ3D).
    pub mask_lidar: Option<Dense3<u8>>,
    /// 1 where the cameras observe the voxel, where the format has such a mask (Occ3D).
    pub mask_camera: Option<Dense3<u8>>,
    /// 1 where the format's benchmark ignores the voxel (SemanticKITTI `.invalid` and ids
    /// mapped to 255), where it has such a set.
    pub ignored: Option<Dense3<u8>>,
    /// Per-voxel flow `[vx, vy]`, m/s in the format's frame, C order (OpenOcc v2).
    pub flow: Option<Vec<[f32; 2]>>,
    /// Arrays of the file that no reader here uses (named by `info`).
    pub unused_keys: Vec<String>,
}

impl FormatLabel {
    /// An all-free label of `format` on its grid, with no masks.
    pub fn empty(format: Format) -> FormatLabel {
        let grid = format.grid();
        FormatLabel {
            format,
            grid,
            semantics: Dense3::filled(grid.dims, format.taxonomy().free_id()),
            mask_lidar: None,
            mask_camera: None,
            ignored: None,
            flow: None,
            unused_keys: Vec::new(),
        }
    }

    /// The label as an [`OccLabel`] in the format's own classes, for what shows or scores any
    /// label (the inspector, the renderer). Masks the format lacks are every voxel that is not
    /// ignored, i.e. observed; the flavour is the format's, or nuScenes' for the field's other
    /// formats, whose classes an Occ3D file cannot hold ([`OccLabel::has_release_classes`]).
    pub fn to_occ_label(&self) -> OccLabel {
        let observed = || match &self.ignored {
            Some(ignored) => ignored.map(|i| u8::from(i == 0)),
            None => Dense3::filled(self.grid.dims, 1),
        };
        OccLabel {
            grid: self.grid,
            flavour: self.format.flavour().unwrap_or(Flavour::Nuscenes),
            taxonomy: self.taxonomy(),
            semantics: self.semantics.clone(),
            mask_lidar: self.mask_lidar.clone().unwrap_or_else(observed),
            mask_camera: self.mask_camera.clone().unwrap_or_else(observed),
            infov: None,
            ego2global: None,
            go_instances: None,
            flow: self.flow.clone(),
        }
    }

    /// The classes.
    pub fn taxonomy(&self) -> &'static Taxonomy {
        self.format.taxonomy()
    }

    /// Voxel count per class id.
    pub fn class_histogram(&self) -> Vec<u64> {
        histogram(self.semantics.as_slice(), self.taxonomy().num_classes())
    }

    /// Voxels that are not free.
    pub fn occupied(&self) -> u64 {
        let free = self.taxonomy().free_id();
        self.semantics
            .as_slice()
            .iter()
            .filter(|&&s| s != free)
            .count() as u64
    }

    /// Checks shapes against the grid, class ids against the taxonomy, masks 0/1, flow finite.
    pub fn validate(&self) -> Result<(), String> {
        let dims = self.grid.dims;
        if self.semantics.dims() != dims {
            return Err(format!(
                "semantics have shape {:?}, the grid is {dims:?}",
                self.semantics.dims()
            ));
        }
        check_class_ids(
            self.semantics.as_slice(),
            dims,
            self.taxonomy(),
            "semantics",
        )?;
        let masks = [
            ("mask_lidar", &self.mask_lidar),
            ("mask_camera", &self.mask_camera),
            ("ignored", &self.ignored),
        ];
        for (name, mask) in masks {
            if let Some(mask) = mask {
                if mask.dims() != dims {
                    return Err(format!(
                        "{name} has shape {:?}, the grid is {dims:?}",
                        mask.dims()
                    ));
                }
                check_binary(mask.as_slice(), dims, name)?;
            }
        }
        if let Some(flow) = &self.flow {
            check_flow(flow, dims)?;
        }
        Ok(())
    }
}
