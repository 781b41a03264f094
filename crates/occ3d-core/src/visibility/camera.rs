//! Camera visibility (Algorithm 3): one ray per pixel from the camera centre to a virtual point
//! `DEPTH_MAX` metres deep, traversed until the first occupied voxel. Every voxel the ray passes
//! through up to and including that first occupied voxel is observed; voxels behind it are not.
//! `mask_camera` is the observed set intersected with the LiDAR-observed set.
//!
//! Worked example (one row of voxels along a pixel ray, camera in voxel 0):
//! occupancy `[free, free, car, free, wall]`, LiDAR mask `[1, 1, 1, 0, 1]`. The ray observes
//! voxels 0, 1 and 2 (the car stops it); 3 and 4 are hidden. `mask_camera` = observed AND LiDAR =
//! `[1, 1, 1, 0, 0]`: the wall is LiDAR-observed but occluded from this camera.
//!
//! The pass gives exactly that union while casting a small part of the rays: a first pass of
//! every eighth ray each way observes the space near the cameras; the rays of a small image tile
//! that can only pass through voxels it marked are then left out, and every other ray skips the
//! free, already observed space its tile can only pass through ([`camera_skip`]).

use glam::DVec3;

use super::settled::settled_depths;
use super::{MarksPass, RayMarks, SafeDepths, VoxelMarks, blocks_with_marks, with_voxel_marks};
use crate::error::{Error, Result};
use crate::geometry::PinholeCamera;
use crate::grid::{Dense3, GridSpec};
use crate::raycast::{VoxelPoint, VoxelRay};

/// Depth of the virtual point each pixel ray is cast to (the paper's `DEPTH_MAX`), metres.
pub const DEPTH_MAX: f64 = 1e3;

/// Options of [`camera_observed`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct CameraVisibilityOptions {
    /// Cast one ray every `pixel_stride` pixels in each image direction (1 = every pixel). The
    /// ray goes through the centre of the sampled pixel.
    pub pixel_stride: u32,
}

impl Default for CameraVisibilityOptions {
    fn default() -> Self {
        CameraVisibilityOptions { pixel_stride: 1 }
    }
}

/// The voxels observed by `cameras` (1 = observed): rays through each sampled pixel centre stop
/// at the first voxel where `occupied` is non-zero, which is itself observed.
pub fn camera_observed(
    grid: &GridSpec,
    occupied: &Dense3<u8>,
    cameras: &[PinholeCamera],
    options: CameraVisibilityOptions,
) -> Result<Dense3<u8>> {
    check_camera_inputs(grid, occupied, cameras, options)?;
    let pass = CameraPass {
        grid,
        occ: occupied.as_slice(),
        cameras,
        stride: options.pixel_stride,
    };
    let observed = with_voxel_marks(grid.len(), pass);
    Ok(Dense3::from_vec(grid.dims, observed).expect("grid-sized map"))
}

/// Casts the pixel rays of camera visibility. Every implementation gives, voxel for voxel, what
/// [`camera_observed`] gives: the CPU ([`CpuCameraCaster`]) or a GPU compute pass (crate
/// `occ3d-render`).
pub trait CameraCaster: Sync {
    /// The voxels `cameras` observe over `occupied`, as [`camera_observed`].
    fn observed(
        &self,
        grid: &GridSpec,
        occupied: &Dense3<u8>,
        cameras: &[PinholeCamera],
        options: CameraVisibilityOptions,
    ) -> Result<Dense3<u8>>;
}

/// [`camera_observed`] on the CPU's threads.
#[derive(Clone, Copy, Debug, Default)]
pub struct CpuCameraCaster;

impl CameraCaster for CpuCameraCaster {
    fn observed(
        &self,
        grid: &GridSpec,
        occupied: &Dense3<u8>,
        cameras: &[PinholeCamera],
        options: CameraVisibilityOptions,
    ) -> Result<Dense3<u8>> {
        camera_observed(grid, occupied, cameras, options)
    }
}

/// The input checks of [`camera_observed`], for every [`CameraCaster`]: occupancy of the grid's
/// shape, a stride of at least 1, valid cameras.
pub fn check_camera_inputs(
    grid: &GridSpec,
    occupied: &Dense3<u8>,
    cameras: &[PinholeCamera],
    options: CameraVisibilityOptions,
) -> Result<()> {
    if occupied.dims() != grid.dims {
        return Err(Error::Invalid(format!(
            "camera visibility: occupancy is {:?}, the grid is {:?}",
            occupied.dims(),
            grid.dims
        )));
    }
    if options.pixel_stride == 0 {
        return Err(Error::Invalid(
            "camera visibility: pixel stride must be at least 1".into(),
        ));
    }
    for cam in cameras {
        cam.validate().map_err(Error::Invalid)?;
    }
    Ok(())
}

/// The traversal of one pixel ray: from the camera centre `origin` along `direction` (unit depth
/// along the optical axis) to [`DEPTH_MAX`].
pub fn pixel_traversal(grid: &GridSpec, origin: DVec3, direction: DVec3) -> VoxelRay {
    VoxelRay::new(grid, origin, pixel_ray_end(origin, direction))
}

/// The virtual point a pixel ray is cast to, [`DEPTH_MAX`] deep.
fn pixel_ray_end(origin: DVec3, direction: DVec3) -> DVec3 {
    origin + direction * DEPTH_MAX
}

/// The pixel rays of [`camera_observed`], on whichever mark map fits.
struct CameraPass<'a> {
    grid: &'a GridSpec,
    occ: &'a [u8],
    cameras: &'a [PinholeCamera],
    stride: u32,
}

impl MarksPass<Vec<u8>> for CameraPass<'_> {
    /// Every ray, skipping where [`camera_skip`] allows, plus the skip's own first pass.
    fn run<M: VoxelMarks>(self) -> Vec<u8> {
        let (grid, occ, cameras) = (self.grid, self.occ, self.cameras);
        let skip: CameraSkip<M> = camera_skip(grid, occ, cameras, self.stride);
        let mut seen: M = observe(grid, occ, cameras, self.stride, Some(&skip.depths));
        seen.merge(std::slice::from_ref(&skip.sparse));
        seen.into_bytes(1)
    }
}

/// The voxels the pixel rays of `cameras` observe over `occ`, every `stride`-th ray, each ray
/// skipping the voxels before its tile's depth in `skip`.
fn observe<M: VoxelMarks>(
    grid: &GridSpec,
    occ: &[u8],
    cameras: &[PinholeCamera],
    stride: u32,
    skip: Option<&[SafeDepths]>,
) -> M {
    let cast = |c: usize, u: u32, v: u32| match skip {
        Some(skip) => skip[c].cast(u, v),
        None => in_full(c, u, v),
    };
    for_each_pixel_ray(grid, cameras, stride, cast, |_, traversal, seen: &mut M| {
        traversal.for_each_flat(|f| {
            seen.mark(f);
            occ[f] == 0
        });
    })
}

/// Empty-space skipping for a camera pass: what every `SPARSE_STRIDE`-th ray observes when
/// walked in full, and per small image tile the depth up to which every voxel a ray can pass
/// through is observed by those rays and free ([`safe_depths`](super::safe_depths)), or
/// infinity where every voxel its rays can reach before they stop is observed by those rays
/// (the settled tiles of `visibility/settled.rs`). A pass
/// that casts the rays of finite depth, skipping the voxels before it
/// ([`VoxelRay::skip_before`]), and adds `sparse` to what they mark gives the observed set of
/// every ray walked in full: the skipped voxels and those of the rays left out are in `sparse`,
/// and a ray cannot stop in a free voxel.
pub struct CameraSkip<M> {
    /// The voxels the sparse rays observe.
    pub sparse: M,
    /// Per camera, where each small tile's rays are cast from ([`SafeDepths::cast`]).
    pub depths: Vec<SafeDepths>,
}

/// The [`CameraSkip`] of `cameras` over `occ` (one byte per voxel, non-zero = occupied) for a
/// pass of every `stride`-th ray.
pub fn camera_skip<M: VoxelMarks>(
    grid: &GridSpec,
    occ: &[u8],
    cameras: &[PinholeCamera],
    stride: u32,
) -> CameraSkip<M> {
    let sparse: M = observe(
        grid,
        occ,
        cameras,
        stride.saturating_mul(SPARSE_STRIDE),
        None,
    );
    let depths = settled_depths(grid, cameras, &|f| sparse.is_marked(f), &|f| occ[f] != 0);
    CameraSkip { sparse, depths }
}

/// The first pass of [`camera_skip`] casts every this many rays in each image direction: few
/// enough to cost little (a 64th), enough to observe the space near the cameras in full.
const SPARSE_STRIDE: u32 = 8;

/// One pixel ray of a camera pass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelRay {
    /// Index of the camera.
    pub camera: usize,
    /// Pixel column.
    pub u: u32,
    /// Pixel row.
    pub v: u32,
    /// The camera centre.
    pub origin: DVec3,
    /// The ray's direction, of unit depth along the optical axis.
    pub direction: DVec3,
}

/// Calls `ray(pixel, traversal, marks)` for every `stride`-th pixel centre of every camera that
/// `cast(camera, u, v)` casts, with the pixel ray's [`pixel_traversal`] (see
/// [`for_each_row_traversal`]), rows split across threads, each with its own zeroed map of the
/// grid, and returns the merged maps.
pub fn for_each_pixel_ray<M: RayMarks>(
    grid: &GridSpec,
    cameras: &[PinholeCamera],
    stride: u32,
    cast: impl Fn(usize, u32, u32) -> Option<f64> + Sync,
    ray: impl Fn(PixelRay, &VoxelRay, &mut M) + Sync,
) -> M {
    let stride = stride.max(1);
    let rows = pixel_rows(cameras, stride);
    let (marks, _) = blocks_with_marks(rows.len(), grid.len(), |range, marks: &mut M| {
        for &(camera, v) in &rows[range] {
            let origin = cameras[camera].center();
            for_each_row_traversal(
                grid,
                &cameras[camera],
                v,
                stride,
                |u| cast(camera, u, v),
                |u, direction, traversal| {
                    let pixel = PixelRay {
                        camera,
                        u,
                        v,
                        origin,
                        direction,
                    };
                    ray(pixel, traversal, marks)
                },
            );
        }
    });
    marks
}

/// A `cast` of [`for_each_pixel_ray`] that casts every ray in full.
pub fn in_full(_camera: usize, _u: u32, _v: u32) -> Option<f64> {
    Some(f64::NEG_INFINITY)
}

/// Calls `ray(u, direction, traversal)` for every `stride`-th pixel of row `v` of `camera` for
/// which `cast(u)` is some parameter `t`, with [`pixel_traversal`]'s traversal past the voxels it
/// leaves before `t` ([`VoxelRay::skip_before`]), set up in batches ([`VoxelRay::set_up_each`]).
/// Pixels whose `cast` is `None` are left out before any set-up.
pub fn for_each_row_traversal(
    grid: &GridSpec,
    camera: &PinholeCamera,
    v: u32,
    stride: u32,
    cast: impl Fn(u32) -> Option<f64>,
    mut ray: impl FnMut(u32, DVec3, &VoxelRay),
) {
    const BATCH: usize = 256;
    let origin = camera.center();
    let m = camera.pixel_to_ray_matrix();
    let mut pixels: Vec<(u32, DVec3, f64)> =
        Vec::with_capacity(camera.width.div_ceil(stride) as usize);
    camera.for_each_row_ray(&m, v, (0, camera.width, stride), |u, dir| {
        if let Some(t) = cast(u) {
            pixels.push((u, dir, t))
        }
    });
    let start = VoxelPoint::of(grid, origin);
    let end = |dir| VoxelPoint::of(grid, pixel_ray_end(origin, dir));
    let mut segments = Vec::with_capacity(BATCH);
    let mut set_up = vec![VoxelRay::EMPTY; BATCH];
    for batch in pixels.chunks(BATCH) {
        segments.clear();
        segments.extend(batch.iter().map(|&(_, dir, _)| (start, end(dir))));
        VoxelRay::set_up_each(grid, &segments, &mut set_up);
        for (&(u, dir, t), traversal) in batch.iter().zip(&mut set_up) {
            traversal.skip_before(t);
            ray(u, dir, traversal);
        }
    }
}

/// The work items of the pixel passes: `(camera, row)` for every `stride`-th row of every camera.
pub fn pixel_rows(cameras: &[PinholeCamera], stride: u32) -> Vec<(usize, u32)> {
    let stride = stride.max(1) as usize;
    cameras
        .iter()
        .enumerate()
        .flat_map(|(c, cam)| (0..cam.height).step_by(stride).map(move |v| (c, v)))
        .collect()
}

/// `mask_camera` = observed AND `mask_lidar`.
pub fn camera_mask(observed: &Dense3<u8>, mask_lidar: &Dense3<u8>) -> Result<Dense3<u8>> {
    if observed.dims() != mask_lidar.dims() {
        return Err(Error::Invalid(format!(
            "camera mask: observed set is {:?}, LiDAR mask is {:?}",
            observed.dims(),
            mask_lidar.dims()
        )));
    }
    let data = observed
        .as_slice()
        .iter()
        .zip(mask_lidar.as_slice())
        .map(|(&o, &l)| u8::from(o != 0 && l != 0))
        .collect();
    Ok(Dense3::from_vec(observed.dims(), data).expect("same dims"))
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::grid::bits::VoxelBits;

    #[test]
    fn bit_and_byte_mark_maps_give_the_same_voxels() {
        let grid = GridSpec::OCC3D_NUSCENES;
        let mut occ = vec![0u8; grid.len()];
        for (f, o) in occ.iter_mut().enumerate() {
            *o = u8::from(f % 16 < 3 || f % 977 == 0);
        }
        let camera = PinholeCamera::level(
            "CAM_FRONT",
            [160, 90],
            DVec3::new(1.5, 0.1, 1.6),
            0.0,
            120.0,
        );
        let pass = || CameraPass {
            grid: &grid,
            occ: &occ,
            cameras: std::slice::from_ref(&camera),
            stride: 1,
        };
        let bytes = pass().run::<Vec<u8>>();
        let bits = pass().run::<VoxelBits>();
        assert!(bytes == bits, "observed voxels differ");
        assert!(bytes.iter().filter(|&&b| b == 1).count() > 1_000);
    }
}
