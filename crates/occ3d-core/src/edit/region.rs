//! The "refine region" tool: reruns image-guided refinement (stage 7, with adjustable
//! parameters) and camera visibility on the current label with the scene's cameras and 2D
//! masks, and keeps the result inside a box of voxels, or only at a selection's voxels, as one
//! `ReplaceRegion` command. The LiDAR
//! mask is kept: refinement only frees voxels the LiDAR observed, so what it observed is
//! unchanged.

use super::command::EditCommand;
use super::voxel_box::VoxelBox;
use crate::error::{Error, Result};
use crate::geometry::PinholeCamera;
use crate::label::OccLabel;
use crate::pipeline::config::RefineConfig;
use crate::pipeline::refine::{MaskedCamera, refine};
use crate::visibility::{CameraVisibilityOptions, camera_mask, camera_observed};

/// The refined box `min..=max` of `label` as a command (not applied).
pub fn refine_region(
    label: &OccLabel,
    masked: &[MaskedCamera],
    cameras: &[PinholeCamera],
    config: &RefineConfig,
    min: [usize; 3],
    max: [usize; 3],
) -> Result<EditCommand> {
    let dims = label.grid.dims;
    let region = VoxelBox { min, max };
    if !region.fits(dims) {
        return Err(Error::Invalid(format!(
            "refine region: {min:?}..{max:?} is not a box inside the grid {dims:?}"
        )));
    }
    if masked.is_empty() {
        return Err(Error::Invalid(
            "refine region: this frame has no camera with a 2D semantic mask".into(),
        ));
    }
    let tax = label.taxonomy();
    let mut refined = label.semantics.clone();
    refine(&label.grid, tax, &mut refined, masked, config, None)?;
    let mut semantics = label.semantics.clone();
    let flats = region.flats(&label.grid);
    for &f in &flats {
        semantics.as_mut_slice()[f] = refined.as_slice()[f];
    }
    let free = tax.free_id();
    let occupied = semantics.map(|s| u8::from(s != free));
    let observed = camera_observed(
        &label.grid,
        &occupied,
        cameras,
        CameraVisibilityOptions::default(),
    )?;
    let mask_camera = camera_mask(&observed, &label.mask_lidar)?;
    let pick = |a: &[u8]| flats.iter().map(|&f| a[f]).collect();
    Ok(EditCommand::ReplaceRegion {
        min,
        max,
        semantics: pick(semantics.as_slice()),
        mask_lidar: pick(label.mask_lidar.as_slice()),
        mask_camera: pick(mask_camera.as_slice()),
    })
}

/// The refined selection `voxels` (flat, ascending, not empty) of `label` as a command (not
/// applied): [`refine_region`] over the box around them, with every other voxel of the box as
/// it was.
pub fn refine_selection(
    label: &OccLabel,
    masked: &[MaskedCamera],
    cameras: &[PinholeCamera],
    config: &RefineConfig,
    voxels: &[u32],
) -> Result<EditCommand> {
    let grid = &label.grid;
    let Some(&first) = voxels.first() else {
        return Err(Error::Invalid(
            "refine selection: nothing is selected".into(),
        ));
    };
    let mut region = VoxelBox {
        min: grid.unflat(first as usize),
        max: grid.unflat(first as usize),
    };
    for &v in voxels {
        let ijk = grid.unflat(v as usize);
        region.min = std::array::from_fn(|a| region.min[a].min(ijk[a]));
        region.max = std::array::from_fn(|a| region.max[a].max(ijk[a]));
    }
    let mut command = refine_region(label, masked, cameras, config, region.min, region.max)?;
    if let EditCommand::ReplaceRegion {
        semantics,
        mask_lidar,
        mask_camera,
        ..
    } = &mut command
    {
        for (n, f) in region.flats(grid).into_iter().enumerate() {
            if voxels.binary_search(&(f as u32)).is_err() {
                semantics[n] = label.semantics.as_slice()[f];
                mask_lidar[n] = label.mask_lidar.as_slice()[f];
                mask_camera[n] = label.mask_camera.as_slice()[f];
            }
        }
    }
    Ok(command)
}
