//! Occ3D-Waymo's `infov` mask: a voxel is in the field of view when its centre lies in front of
//! some camera and projects inside that camera's image, occlusion aside (that is the camera
//! mask's job).

use glam::{DMat3, DVec3};
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::geometry::PinholeCamera;
use crate::grid::{Dense3, GridSpec};

/// 1 for each voxel of `grid` whose centre some camera of `cameras` (ego frame) sees.
pub fn field_of_view(grid: &GridSpec, cameras: &[PinholeCamera]) -> Result<Dense3<u8>> {
    for cam in cameras {
        cam.validate().map_err(Error::Invalid)?;
    }
    let projections: Vec<Projection> = cameras.iter().map(Projection::of).collect();
    let [_, ny, nz] = grid.dims;
    let mut data = vec![0u8; grid.len()];
    data.par_chunks_mut(ny * nz)
        .enumerate()
        .for_each(|(i, slab)| {
            for j in 0..ny {
                for k in 0..nz {
                    let c = grid.voxel_center([i, j, k]);
                    slab[j * nz + k] = u8::from(projections.iter().any(|p| p.sees(c)));
                }
            }
        });
    Ok(Dense3::from_vec(grid.dims, data).expect("grid-sized"))
}

/// A camera's projection with its inverse pose taken once: `[u w, v w, w] = K (R^T p - R^T t)`.
struct Projection {
    matrix: DMat3,
    offset: DVec3,
    size: [f64; 2],
}

impl Projection {
    fn of(cam: &PinholeCamera) -> Projection {
        let to_camera = cam.cam_to_ego.inverse();
        let k = DMat3::from_cols_array_2d(&cam.intrinsics).transpose();
        Projection {
            matrix: k * DMat3::from_quat(to_camera.rotation),
            offset: k * to_camera.translation,
            size: [cam.width as f64, cam.height as f64],
        }
    }

    fn sees(&self, p: DVec3) -> bool {
        let uvw = self.matrix * p + self.offset;
        uvw.z > 0.0
            && (0.0..self.size[0]).contains(&(uvw.x / uvw.z))
            && (0.0..self.size[1]).contains(&(uvw.y / uvw.z))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_forward_camera_sees_the_wedge_ahead_and_nothing_behind() {
        let grid = GridSpec {
            min: [-10.0, -10.0, -1.0],
            voxel_size: [1.0; 3],
            dims: [20, 20, 2],
        };
        // Looking along +x from the origin, 90 degree horizontal field of view.
        let cam = PinholeCamera::level("FRONT", [200, 200], DVec3::ZERO, 0.0, 100.0);
        let fov = field_of_view(&grid, std::slice::from_ref(&cam)).unwrap();
        for f in 0..grid.len() {
            let c = grid.voxel_center(grid.unflat(f));
            // In view: ahead, with -y / x and -z / x in [-1, 1) (the image edges at 45 degrees;
            // the left and top edges are inside the image, the right and bottom ones outside).
            let inside = |t: f64| (-1.0..1.0).contains(&(-t / c.x));
            let want = c.x > 0.0 && inside(c.y) && inside(c.z);
            assert_eq!(fov.as_slice()[f] == 1, want, "{c:?}");
            // As the camera's own projection says.
            let p = cam.project(c);
            let projected = p.z > 0.0 && (0.0..200.0).contains(&p.x) && (0.0..200.0).contains(&p.y);
            assert_eq!(projected, want, "{c:?}");
        }
    }
}
