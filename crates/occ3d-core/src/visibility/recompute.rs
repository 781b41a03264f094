//! Recomputing the masks of an existing label, as users ask to reproduce the masks of their own
//! labels: the LiDAR mask from a point set with per-point sensor origins (Algorithm 2), and the
//! camera mask from cameras (Algorithm 3) over the label's own occupancy. Without cameras the
//! camera mask keeps the file's camera observation, limited to what the new LiDAR mask observes
//! (the camera mask is a subset of the LiDAR mask by definition).

use glam::Vec3;

use super::{
    CameraCaster, CameraVisibilityOptions, LidarRays, LidarVisibility, LidarVisibilityOptions,
    camera_mask, lidar_visibility,
};
use crate::error::{Error, Result};
use crate::geometry::PinholeCamera;
use crate::grid::{Dense3, GridSpec};
use crate::label::OccLabel;
use crate::taxonomy::Taxonomy;

/// The cameras of [`recompute_masks`], how their rays are sampled and who casts them.
#[derive(Clone, Copy)]
pub struct CameraInputs<'a> {
    /// The cameras, in the label's ego frame.
    pub cameras: &'a [PinholeCamera],
    /// The pixel stride.
    pub options: CameraVisibilityOptions,
    /// The CPU pass or a GPU one; they give the same voxels.
    pub cast_by: &'a dyn CameraCaster,
}

/// What the rays `origins[i] -> points[i]` observe of `grid` (Algorithm 2; the points' classes
/// play no part in the masks).
pub fn lidar_of_rays(
    grid: &GridSpec,
    taxonomy: &Taxonomy,
    points: &[Vec3],
    origins: &[Vec3],
) -> Result<LidarVisibility> {
    if points.len() != origins.len() {
        return Err(Error::Invalid(format!(
            "{} points but {} origins: each point needs the position of the sensor that measured it",
            points.len(),
            origins.len()
        )));
    }
    // The masks do not depend on the points' classes: any object class will do.
    let classes = vec![0u8; points.len()];
    let rays = LidarRays {
        points,
        origins,
        labels: &classes,
    };
    lidar_visibility(grid, taxonomy, rays, LidarVisibilityOptions::default())
}

/// The voxels `cameras` observe of the occupancy of `semantics` (Algorithm 3).
pub fn observed_by_cameras(
    grid: &GridSpec,
    taxonomy: &Taxonomy,
    semantics: &Dense3<u8>,
    cameras: CameraInputs<'_>,
) -> Result<Dense3<u8>> {
    let free = taxonomy.free_id();
    let occupied = semantics.map(|s| u8::from(s != free));
    cameras
        .cast_by
        .observed(grid, &occupied, cameras.cameras, cameras.options)
}

/// Replaces `label`'s `mask_lidar` by the voxels the rays `origins[i] -> points[i]` observe and,
/// with `cameras`, its `mask_camera` by what they see of its occupancy.
pub fn recompute_masks(
    label: &mut OccLabel,
    points: &[Vec3],
    origins: &[Vec3],
    cameras: Option<CameraInputs<'_>>,
) -> Result<()> {
    let taxonomy = label.taxonomy();
    let mask_lidar = lidar_of_rays(&label.grid, taxonomy, points, origins)?.mask();
    let observed = match cameras {
        Some(c) => observed_by_cameras(&label.grid, taxonomy, &label.semantics, c)?,
        None => label.mask_camera.clone(),
    };
    label.mask_camera = camera_mask(&observed, &mask_lidar)?;
    label.mask_lidar = mask_lidar;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::GridSpec;
    use crate::label::Flavour;

    #[test]
    fn one_ray_observes_its_path_and_the_camera_mask_stays_inside_it() {
        // A row of ten 1 m voxels; a wall at x = 6..7.
        let grid = GridSpec::from_range([0.0, 0.0, 0.0, 10.0, 1.0, 1.0], [1.0; 3]).unwrap();
        let mut label = OccLabel::empty(grid, Flavour::Nuscenes);
        label.semantics.set([6, 0, 0], 15);
        label.mask_camera = crate::grid::Dense3::filled(grid.dims, 1);
        let (o, p) = (Vec3::new(0.5, 0.5, 0.5), Vec3::new(6.5, 0.5, 0.5));
        recompute_masks(&mut label, &[p], &[o], None).unwrap();
        let lidar: Vec<u8> = (0..10).map(|i| label.mask_lidar.get([i, 0, 0])).collect();
        assert_eq!(lidar, vec![1, 1, 1, 1, 1, 1, 1, 0, 0, 0]);
        assert_eq!(
            label.mask_camera, label.mask_lidar,
            "the old all-ones camera mask, cut"
        );
        let e = recompute_masks(&mut label, &[p], &[], None).unwrap_err();
        assert!(e.to_string().contains("1 points but 0 origins"), "{e}");
    }
}
