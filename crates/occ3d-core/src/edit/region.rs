//! The "refine region" tool: reruns image-guided refinement (stage 7, with adjustable
//! parameters) and camera visibility on the current label with the scene's cameras and 2D
//! masks, and keeps the result inside a box of voxels as one `ReplaceRegion` command. The LiDAR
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
