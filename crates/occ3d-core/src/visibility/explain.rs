//! Why a voxel is observed or not, computed with the very rays of the visibility passes: for each
//! camera, how many pixel rays of [`super::camera_observed`] reach the voxel, or why none does
//! (its centre is out of the image, or the ray through it stops first at an occupied voxel);
//! for the LiDAR, how many rays of [`super::lidar_visibility`] end in it or pass through it.

use glam::DVec3;

use super::camera::pixel_traversal;
use super::lidar::LidarRays;
use crate::geometry::PinholeCamera;
use crate::grid::{Dense3, GridSpec};
use crate::raycast::VoxelRay;

/// What one camera makes of a voxel.
#[derive(Clone, Debug, PartialEq)]
pub enum CameraVerdict {
    /// `rays` sampled pixel rays reach it; `pixel` is the first of them in row-major order, as
    /// (row, column).
    Seen { rays: usize, pixel: (u32, u32) },
    /// No part of it projects into the image (or it lies behind the camera).
    OutOfView,
    /// In view, but the ray through its centre stops first at occupied voxel `by` (flat index).
    Occluded { by: usize },
    /// In view and unoccluded along its centre's ray, yet no sampled pixel ray passes through it
    /// (it is smaller than the sampling of the pixels there).
    Missed,
}

/// The verdict of one camera.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraExplanation {
    /// The camera's name.
    pub camera: String,
    pub verdict: CameraVerdict,
}

/// For each camera, why voxel `flat` of `grid` is observed or not, over `semantics` (occupied
/// where not `free`) with every `stride`-th pixel sampled, exactly as
/// [`super::camera_observed`] casts over the same occupancy.
pub fn explain_cameras(
    grid: &GridSpec,
    semantics: &Dense3<u8>,
    free: u8,
    cameras: &[PinholeCamera],
    stride: u32,
    flat: usize,
) -> Vec<CameraExplanation> {
    let occupied = |f: usize| semantics.as_slice()[f] != free;
    cameras
        .iter()
        .map(|cam| CameraExplanation {
            camera: cam.name.clone(),
            verdict: explain_camera(grid, &occupied, cam, stride.max(1), flat),
        })
        .collect()
}

/// The pixel rectangle `[u0, u1) x [v0, v1)` that can hold rays through the voxel: the box of its
/// corners' projections grown by a pixel (the whole image when a corner lies behind the camera);
/// `None` when it misses the image.
fn pixel_window(grid: &GridSpec, cam: &PinholeCamera, flat: usize) -> Option<[u32; 4]> {
    let ijk = grid.unflat(flat);
    let lo =
        DVec3::from(grid.min) + DVec3::from(ijk.map(|v| v as f64)) * DVec3::from(grid.voxel_size);
    let size = DVec3::from(grid.voxel_size);
    let (mut u0, mut v0, mut u1, mut v1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    let mut behind = 0;
    for corner in 0..8 {
        let offset = DVec3::new(
            (corner & 1) as f64,
            ((corner >> 1) & 1) as f64,
            ((corner >> 2) & 1) as f64,
        );
        let p = cam.project(lo + offset * size);
        if p.z <= 0.0 {
            behind += 1;
            continue;
        }
        (u0, v0, u1, v1) = (u0.min(p.x), v0.min(p.y), u1.max(p.x), v1.max(p.y));
    }
    let (w, h) = (cam.width as f64, cam.height as f64);
    if behind == 8 {
        return None;
    }
    if behind > 0 {
        return Some([0, 0, cam.width, cam.height]);
    }
    let clip = |x: f64, n: f64| x.clamp(0.0, n) as u32;
    let window = [
        clip(u0.floor() - 1.0, w),
        clip(v0.floor() - 1.0, h),
        clip(u1.ceil() + 1.0, w),
        clip(v1.ceil() + 1.0, h),
    ];
    (window[0] < window[2] && window[1] < window[3]).then_some(window)
}

fn explain_camera(
    grid: &GridSpec,
    occupied: &dyn Fn(usize) -> bool,
    cam: &PinholeCamera,
    stride: u32,
    flat: usize,
) -> CameraVerdict {
    let Some([u0, v0, u1, v1]) = pixel_window(grid, cam, flat) else {
        return CameraVerdict::OutOfView;
    };
    let origin = cam.center();
    let m = cam.pixel_to_ray_matrix();
    // The first occupied voxel a ray of direction `dir` stops at, and whether it reached `flat`.
    let cast = |dir: DVec3| {
        let (mut reached, mut stop) = (false, None);
        pixel_traversal(grid, origin, dir).for_each_flat(|f| {
            reached |= f == flat;
            let occ = occupied(f);
            if occ {
                stop = Some(f);
            }
            !reached && !occ
        });
        (reached, stop)
    };
    let (mut rays, mut first) = (0, None);
    let first_sampled = |x: u32| x.div_ceil(stride) * stride;
    for v in (first_sampled(v0)..v1).step_by(stride as usize) {
        cam.for_each_row_ray(&m, v, (first_sampled(u0), u1, stride), |u, dir| {
            if cast(dir).0 {
                rays += 1;
                first.get_or_insert((v, u));
            }
        });
    }
    if let Some(pixel) = first {
        return CameraVerdict::Seen { rays, pixel };
    }
    let centre = grid.voxel_center(grid.unflat(flat));
    let p = cam.project(centre);
    if p.z <= 0.0
        || !(0.0..cam.width as f64).contains(&p.x)
        || !(0.0..cam.height as f64).contains(&p.y)
    {
        return CameraVerdict::OutOfView;
    }
    match cast(centre - origin) {
        (false, Some(by)) => CameraVerdict::Occluded { by },
        _ => CameraVerdict::Missed,
    }
}

/// What the aggregated LiDAR rays did to a voxel.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LidarExplanation {
    /// Rays whose point lies in the voxel.
    pub hits: usize,
    /// Rays that pass through it between their point and their origin.
    pub passes: usize,
    /// Rays that would pass through it if they went on past their point: it lies behind what
    /// they hit (counted for a voxel no ray reaches).
    pub beyond: usize,
    /// Up to [`LidarExplanation::EXAMPLES`] of those rays, by index.
    pub examples: Vec<usize>,
}

impl LidarExplanation {
    /// How many example rays are kept.
    pub const EXAMPLES: usize = 16;
}

/// The rays of `rays` that observe voxel `flat` of `grid`, cast as [`super::lidar_visibility`]
/// casts them (from the point back to its origin; with `rays_of_points_outside_grid` false, rays
/// of points outside the grid are not cast), and when none does, those it lies beyond.
pub fn explain_lidar(
    grid: &GridSpec,
    rays: LidarRays<'_>,
    rays_of_points_outside_grid: bool,
    flat: usize,
) -> LidarExplanation {
    let mut out = LidarExplanation::default();
    // Cast rays that neither end in the voxel nor cross it, and whose line past their point
    // comes near it: the point and the end of that line just past the voxel.
    let mut beyond: Vec<(DVec3, DVec3)> = Vec::new();
    let centre = grid.voxel_center(grid.unflat(flat));
    for i in 0..rays.points.len() {
        let p = rays.points[i].as_dvec3();
        let hit = grid.voxel_of(p).map(|ijk| grid.flat(ijk));
        if hit.is_none() && !rays_of_points_outside_grid {
            continue;
        }
        let mut passes = false;
        VoxelRay::new(grid, p, rays.origins[i].as_dvec3()).for_each_flat(|f| {
            passes |= f == flat;
            !passes
        });
        let hits = hit == Some(flat);
        out.hits += usize::from(hits);
        out.passes += usize::from(passes && !hits);
        if (hits || passes) && out.examples.len() < LidarExplanation::EXAMPLES {
            out.examples.push(i);
        }
        // Candidates only matter while no ray has reached the voxel.
        if out.hits + out.passes == 0 {
            let end = past_voxel(grid, p, p - rays.origins[i].as_dvec3(), centre);
            beyond.extend(end.map(|end| (p, end)));
        }
    }
    if out.hits + out.passes == 0 {
        out.beyond = beyond
            .into_iter()
            .filter(|&(p, end)| {
                let mut found = false;
                VoxelRay::new(grid, p, end).for_each_flat(|f| {
                    found |= f == flat;
                    !found
                });
                found
            })
            .count();
    }
    out
}

/// Where the half-line from `p` along `direction` is just past the voxel centred at `centre`,
/// when it comes within half a voxel's diagonal of that centre (so that it may pass through the
/// voxel); `None` otherwise.
fn past_voxel(grid: &GridSpec, p: DVec3, direction: DVec3, centre: DVec3) -> Option<DVec3> {
    let d = direction.try_normalize()?;
    let reach = 0.5 * DVec3::from_array(grid.voxel_size).length();
    let along = (centre - p).dot(d);
    let near = along >= 0.0 && (centre - p).length_squared() - along * along <= reach * reach;
    near.then(|| p + d * (along + reach))
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::rng::Rng;
    use crate::visibility::{
        CameraVisibilityOptions, LidarVisibilityOptions, VoxelState, camera_observed,
        lidar_visibility,
    };
    use glam::Vec3;

    fn grid() -> GridSpec {
        GridSpec {
            min: [-8.0, -8.0, -1.0],
            voxel_size: [0.5; 3],
            dims: [32, 32, 8],
        }
    }

    fn camera(name: &str, yaw_deg: f64) -> PinholeCamera {
        PinholeCamera::level(name, [64, 40], DVec3::new(0.3, 0.1, 0.7), yaw_deg, 40.0)
    }

    #[test]
    fn a_voxel_is_seen_by_a_camera_exactly_when_the_camera_pass_observes_it() {
        let g = grid();
        let mut r = Rng::new(4);
        let occ: Vec<u8> = (0..g.len()).map(|_| u8::from(r.f64() < 0.04)).collect();
        let occ = Dense3::from_vec(g.dims, occ).unwrap();
        let cams = [camera("FRONT", 0.0), camera("LEFT", 91.7)];
        for stride in [1, 3] {
            let options = CameraVisibilityOptions {
                pixel_stride: stride,
            };
            let observed: Vec<Dense3<u8>> = cams
                .iter()
                .map(|c| camera_observed(&g, &occ, std::slice::from_ref(c), options).unwrap())
                .collect();
            let (mut seen, mut occluded, mut out_of_view) = (0, 0, 0);
            for flat in (0..g.len()).step_by(7) {
                let explained = explain_cameras(&g, &occ, 0, &cams, stride, flat);
                for (c, e) in explained.iter().enumerate() {
                    let is_seen = matches!(e.verdict, CameraVerdict::Seen { .. });
                    assert_eq!(is_seen, observed[c].as_slice()[flat] == 1, "{flat} {e:?}");
                    match e.verdict {
                        CameraVerdict::Seen { .. } => seen += 1,
                        CameraVerdict::Occluded { by } => {
                            occluded += 1;
                            assert_eq!(occ.as_slice()[by], 1);
                        }
                        CameraVerdict::OutOfView => out_of_view += 1,
                        CameraVerdict::Missed => {}
                    }
                }
            }
            assert!(
                seen > 50 && occluded > 50 && out_of_view > 50,
                "{seen} {occluded} {out_of_view}"
            );
        }
    }

    #[test]
    fn a_voxel_behind_the_returns_is_said_to_lie_beyond_them() {
        let g = grid();
        // Rays from the origin to a wall at x = 3 m, fanned over y.
        let points: Vec<Vec3> = (0..9)
            .map(|k| Vec3::new(3.1, -1.0 + 0.25 * k as f32, 0.6))
            .collect();
        let origins = vec![Vec3::new(0.1, 0.0, 0.6); points.len()];
        let labels = vec![3u8; points.len()];
        let rays = LidarRays {
            points: &points,
            origins: &origins,
            labels: &labels,
        };
        let at = |x: f64, y: f64, z: f64| g.flat(g.voxel_of(DVec3::new(x, y, z)).unwrap());
        // Behind the wall on the rays' lines: no ray reaches it, several would.
        let behind = explain_lidar(&g, rays, false, at(6.1, 0.1, 0.6));
        assert_eq!((behind.hits, behind.passes), (0, 0));
        assert!(behind.beyond > 0, "{behind:?}");
        // Off every line: none.
        let aside = explain_lidar(&g, rays, false, at(-6.0, 6.0, 2.5));
        assert_eq!((aside.hits, aside.passes, aside.beyond), (0, 0, 0));
        // In front of the wall, crossed: beyond is not counted.
        let crossed = explain_lidar(&g, rays, false, at(1.6, 0.1, 0.6));
        assert!(crossed.passes > 0 && crossed.beyond == 0, "{crossed:?}");
    }

    #[test]
    fn lidar_counts_agree_with_the_lidar_pass() {
        let g = grid();
        let mut r = Rng::new(9);
        let n = 3000;
        let points: Vec<Vec3> = (0..n)
            .map(|_| {
                Vec3::new(
                    r.range(-9.0, 9.0) as f32,
                    r.range(-9.0, 9.0) as f32,
                    r.range(-1.5, 3.5) as f32,
                )
            })
            .collect();
        let origins = vec![Vec3::new(0.2, -0.1, 1.0); n];
        let labels = vec![3u8; n];
        let rays = LidarRays {
            points: &points,
            origins: &origins,
            labels: &labels,
        };
        let options = LidarVisibilityOptions {
            rays_of_points_outside_grid: false,
        };
        let vis = lidar_visibility(&g, &crate::taxonomy::OCC3D_NUSCENES, rays, options).unwrap();
        for flat in (0..g.len()).step_by(11) {
            let e = explain_lidar(&g, rays, false, flat);
            let state = vis.state.as_slice()[flat];
            assert_eq!(e.hits > 0, state == VoxelState::Occupied as u8, "{flat}");
            assert_eq!(
                e.hits + e.passes > 0,
                state != VoxelState::Unobserved as u8,
                "{flat}"
            );
            assert!(e.examples.len() <= LidarExplanation::EXAMPLES);
        }
    }
}
