//! 3D-2D consistency (paper Section 4.1 and Appendix): the 2D region of interest of an image is
//! every pixel at or below the highest projected single-frame LiDAR point of its column; each ROI
//! pixel with a 2D label queries one 3D label, the first occupied voxel along its pixel ray (or,
//! for labels that are still points, the nearest point projected into that pixel), and the
//! pairs go into a confusion matrix `hist[2D][3D]`. A pixel whose ray meets nothing counts as
//! predicted free, a miss. IoU, recall and precision per class follow from the matrix.

use glam::{DVec3, Vec3};
use rayon::prelude::*;

use crate::geometry::PinholeCamera;
use crate::grid::{Dense3, GridSpec};
use crate::metrics::ConfusionMatrix;
use crate::raycast::VoxelRay;
use crate::taxonomy::Taxonomy;
use crate::visibility::DEPTH_MAX;

/// Label of a 2D mask pixel that has none (sky).
pub const NO_LABEL: u8 = 255;

/// The 3D labels a consistency check queries.
#[derive(Clone, Copy, Debug)]
pub enum Labels3d<'a> {
    /// A voxel grid: the first non-free voxel along the pixel ray.
    Voxels {
        /// The grid.
        grid: &'a GridSpec,
        /// Class per voxel.
        semantics: &'a Dense3<u8>,
    },
    /// Labelled points: the nearest one projected into the pixel.
    Points {
        /// Positions (label frame).
        points: &'a [Vec3],
        /// Classes.
        labels: &'a [u8],
    },
}

/// Per image column, the top row of the ROI (`u32::MAX` where no point projects).
pub fn roi_tops(camera: &PinholeCamera, single_frame: &[Vec3]) -> Vec<u32> {
    let mut top = vec![u32::MAX; camera.width as usize];
    for p in single_frame {
        if let Some((u, v, _)) = pixel_of(camera, p.as_dvec3()) {
            top[u as usize] = top[u as usize].min(v);
        }
    }
    top
}

fn pixel_of(camera: &PinholeCamera, p: DVec3) -> Option<(u32, u32, f64)> {
    let uvd = camera.project(p);
    if !(uvd.z > 0.0 && uvd.x >= 0.0 && uvd.y >= 0.0) {
        return None;
    }
    let (u, v) = (uvd.x as u32, uvd.y as u32);
    (u < camera.width && v < camera.height).then_some((u, v, uvd.z))
}

/// The confusion matrix `hist[2D label][3D label]` over the ROI pixels of one image whose 2D
/// label is a class of `taxonomy`.
pub fn image_consistency(
    taxonomy: &Taxonomy,
    camera: &PinholeCamera,
    mask: &[u8],
    tops: &[u32],
    labels: Labels3d<'_>,
) -> ConfusionMatrix {
    let free = taxonomy.free_id();
    let n = taxonomy.num_classes();
    let (w, h) = (camera.width as usize, camera.height as usize);
    let splat = match labels {
        Labels3d::Points { points, labels } => Some(point_splat(camera, points, labels, free)),
        Labels3d::Voxels { .. } => None,
    };
    let m = camera.pixel_to_ray_matrix();
    let origin = camera.center();
    (0..h)
        .into_par_iter()
        .fold(
            || ConfusionMatrix::new(n),
            |mut acc, v| {
                let mut gt = Vec::with_capacity(w);
                let mut pred = Vec::with_capacity(w);
                for u in 0..w {
                    let want = mask[v * w + u];
                    if (v as u32) < tops[u] || want == NO_LABEL || want as usize >= n {
                        continue;
                    }
                    let got = match (&splat, labels) {
                        (Some(s), _) => s[v * w + u],
                        (None, Labels3d::Voxels { grid, semantics }) => {
                            let dir = camera.pixel_ray_with(&m, u as f64 + 0.5, v as f64 + 0.5);
                            first_occupied(grid, semantics.as_slice(), origin, dir, free)
                        }
                        (None, Labels3d::Points { .. }) => unreachable!("points are splatted"),
                    };
                    gt.push(want);
                    pred.push(got);
                }
                acc.add(&gt, &pred, None);
                acc
            },
        )
        .reduce(
            || ConfusionMatrix::new(n),
            |mut a, b| {
                a.merge(&b);
                a
            },
        )
}

fn first_occupied(grid: &GridSpec, sem: &[u8], origin: DVec3, dir: DVec3, free: u8) -> u8 {
    let mut hit = free;
    VoxelRay::new(grid, origin, origin + dir * DEPTH_MAX).for_each_flat(|f| {
        hit = sem[f];
        hit == free
    });
    hit
}

/// Per pixel, the label of the nearest point projecting into it (`free` where none does).
fn point_splat(camera: &PinholeCamera, points: &[Vec3], labels: &[u8], free: u8) -> Vec<u8> {
    let (w, h) = (camera.width as usize, camera.height as usize);
    let mut depth = vec![f64::INFINITY; w * h];
    let mut out = vec![free; w * h];
    for (p, &l) in points.iter().zip(labels) {
        if let Some((u, v, d)) = pixel_of(camera, p.as_dvec3()) {
            let at = v as usize * w + u as usize;
            if d < depth[at] {
                depth[at] = d;
                out[at] = l;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::taxonomy::OCC3D_NUSCENES;

    /// A 4x4 camera at the origin looking along +x (image x = -y, image y = -z), 90 degree FOV.
    fn camera() -> PinholeCamera {
        PinholeCamera::level("CAM", [4, 4], DVec3::ZERO, 0.0, 2.0)
    }

    #[test]
    fn hand_computed_image() {
        let cam = camera();
        // A wall of cars at x in [4, 4.4) across the whole view; top-left quadrant (image
        // u < 2, v < 2 = ego y > 0, z > 0) is a wall (manmade) in the grid.
        let grid = GridSpec::from_range([-1.0, -8.0, -8.0, 8.6, 8.0, 8.0], [0.4; 3]).unwrap();
        let mut sem = Dense3::filled(grid.dims, 17u8);
        for j in 0..grid.dims[1] {
            for k in 0..grid.dims[2] {
                let c = grid.voxel_center([12, j, k]);
                let class = if c.y > 0.0 && c.z > 0.0 { 15 } else { 4 };
                sem.set([12, j, k], class);
            }
        }
        // 2D mask: all car except pixel (0, 0) sky and pixel (3, 3) pedestrian.
        let mut mask = vec![4u8; 16];
        mask[0] = NO_LABEL;
        mask[15] = 7;
        // ROI: one LiDAR point projecting into row 1 of column 0 and row 2 of column 1; no
        // points in columns 2 and 3 except row 0 of column 3.
        let pts = [
            Vec3::new(4.0, 1.5, 1.0), // u = 2 - 2*1.5/4 = 1.25 -> 1, v = 2 - 2*1/4 = 1.5 -> 1
            Vec3::new(4.0, 3.5, 0.5), // u = 0.25 -> 0, v = 1.75 -> 1
            Vec3::new(4.0, -3.5, 3.5), // u = 3.75 -> 3, v = 0.25 -> 0
        ];
        let tops = roi_tops(&cam, &pts);
        assert_eq!(tops, vec![1, 1, u32::MAX, 0]);
        let hist = image_consistency(
            &OCC3D_NUSCENES,
            &cam,
            &mask,
            &tops,
            Labels3d::Voxels {
                grid: &grid,
                semantics: &sem,
            },
        );
        // ROI pixels: column 0 rows 1-3, column 1 rows 1-3, column 3 rows 0-3 = 10 pixels,
        // all 2D-labelled (the sky pixel is row 0 of column 0, outside the ROI).
        assert_eq!(hist.total(), 10);
        // Wall pixels in the ROI: (0,1), (1,1) (u < 2, v < 2). Pixel (3,3) is pedestrian vs car.
        assert_eq!(hist.get(4, 15), 2);
        assert_eq!(hist.get(7, 4), 1);
        assert_eq!(hist.get(4, 4), 7);
        let iou = hist.iou();
        assert!((iou[4].unwrap() - 7.0 / 10.0).abs() < 1e-12);
        assert_eq!(hist.recall()[4], Some(7.0 / 9.0));
        assert_eq!(hist.precision()[4], Some(7.0 / 8.0));
        // Points mode: only the three points exist; pixel (1,1) gets the first point's label.
        let labels = [4u8, 4, 4];
        let hist = image_consistency(
            &OCC3D_NUSCENES,
            &cam,
            &mask,
            &tops,
            Labels3d::Points {
                points: &pts,
                labels: &labels,
            },
        );
        assert_eq!(hist.get(4, 4), 3);
        assert_eq!(
            hist.get(4, 17),
            6,
            "ROI car pixels without a point are misses"
        );
        assert_eq!(hist.get(7, 17), 1);
    }
}
