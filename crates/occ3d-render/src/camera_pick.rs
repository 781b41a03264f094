//! Picking through a camera image: the voxel drawn at a pixel of a camera's reprojection (the
//! first voxel with a display code along the pixel's ray, as the reprojection shades it), and
//! every voxel drawn first under a polygon of the image (a selection "first hit only").

use rayon::prelude::*;

use crate::view::pick_ray;
use occ3d_core::edit::selection::{in_polygon, polygon_bounds};
use occ3d_core::geometry::PinholeCamera;
use occ3d_core::grid::{Dense3, GridSpec};

/// The voxel drawn at image point `(u, v)` (pixels, `(0.5, 0.5)` the top-left pixel's centre)
/// of `camera`, over the display codes `codes`.
pub fn pick_camera(
    grid: &GridSpec,
    codes: &Dense3<u8>,
    camera: &PinholeCamera,
    u: f64,
    v: f64,
) -> Option<[usize; 3]> {
    pick_ray(grid, codes, camera.center(), camera.pixel_ray(u, v))
}

/// Flat indices, ascending, of the voxels drawn first at the centre of some pixel of `camera`
/// inside `polygon` (pixels): what the polygon covers on the image.
pub fn first_hits(
    grid: &GridSpec,
    codes: &Dense3<u8>,
    camera: &PinholeCamera,
    polygon: &[[f64; 2]],
) -> Vec<u32> {
    let Some((lo, hi)) = polygon_bounds(polygon) else {
        return Vec::new();
    };
    let clamp = |x: f64, n: u32| (x.max(0.0) as u32).min(n);
    let (u0, u1) = (
        clamp(lo[0].floor(), camera.width),
        clamp(hi[0].ceil(), camera.width),
    );
    let (v0, v1) = (
        clamp(lo[1].floor(), camera.height),
        clamp(hi[1].ceil(), camera.height),
    );
    let mut hits: Vec<u32> = (v0..v1)
        .into_par_iter()
        .flat_map_iter(|v| {
            (u0..u1).filter_map(move |u| {
                let (x, y) = (u as f64 + 0.5, v as f64 + 0.5);
                if !in_polygon(polygon, [x, y]) {
                    return None;
                }
                pick_camera(grid, codes, camera, x, y).map(|ijk| grid.flat(ijk) as u32)
            })
        })
        .collect();
    hits.sort_unstable();
    hits.dedup();
    hits
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    /// A wall of drawn voxels at x = 10..11 m in front of a camera looking along +x, and one
    /// voxel in front of it.
    fn scene() -> (GridSpec, Dense3<u8>, PinholeCamera) {
        let grid = GridSpec {
            min: [0.0, -8.0, -8.0],
            voxel_size: [1.0; 3],
            dims: [16, 16, 16],
        };
        let mut codes = Dense3::filled(grid.dims, 0u8);
        for j in 0..16 {
            for k in 0..16 {
                codes.as_mut_slice()[grid.flat([10, j, k])] = 1;
            }
        }
        codes.as_mut_slice()[grid.flat([5, 8, 8])] = 2;
        let camera = PinholeCamera::level("CAM", [64, 64], DVec3::new(0.0, 0.0, 0.0), 0.0, 32.0);
        (grid, codes, camera)
    }

    #[test]
    fn a_pixel_picks_the_first_drawn_voxel_on_its_ray() {
        let (grid, codes, camera) = scene();
        // Pixel (29.5, 29.5) looks along (1, 0.078, 0.078): through the lone voxel (x 5..6,
        // y 0..1, z 0..1) before the wall.
        assert_eq!(
            pick_camera(&grid, &codes, &camera, 29.5, 29.5),
            Some([5, 8, 8])
        );
        // Pixel (48.5, 31.5) looks along (1, -0.516, 0.016): at x = 10 it is at y = -5.16,
        // z = 0.16, voxel [10, 2, 8] of the wall.
        assert_eq!(
            pick_camera(&grid, &codes, &camera, 48.5, 31.5),
            Some([10, 2, 8])
        );
        // Looking up and away from everything: nothing.
        let up = PinholeCamera::level("UP", [64, 64], DVec3::new(0.0, 0.0, 0.0), 180.0, 32.0);
        assert_eq!(pick_camera(&grid, &codes, &up, 31.5, 31.5), None);
    }

    #[test]
    fn first_hits_are_the_picks_of_the_pixels_inside_the_polygon() {
        let (grid, codes, camera) = scene();
        let polygon = [[10.0, 12.0], [50.0, 20.0], [30.0, 55.0]];
        let got = first_hits(&grid, &codes, &camera, &polygon);
        let mut want = Vec::new();
        for v in 0..64 {
            for u in 0..64 {
                let (x, y) = (u as f64 + 0.5, v as f64 + 0.5);
                if in_polygon(&polygon, [x, y])
                    && let Some(ijk) = pick_camera(&grid, &codes, &camera, x, y)
                {
                    want.push(grid.flat(ijk) as u32);
                }
            }
        }
        want.sort_unstable();
        want.dedup();
        assert_eq!(got, want);
        assert!(got.len() > 10);
        assert!(
            got.iter()
                .all(|&f| grid.unflat(f as usize)[0] == 10 || f as usize == grid.flat([5, 8, 8]))
        );
    }
}
