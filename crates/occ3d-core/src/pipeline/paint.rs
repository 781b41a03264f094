//! Stage 3b's `paint` rule: a static point without a lidarseg label or a labelled neighbour
//! takes the class of the 2D semantic mask pixel it projects to, in the keyframe camera that
//! sees it from nearest. A camera sees a point when it projects inside the image, in front, and
//! no nearer than the keyframe's depth there allows: the depth is the nearest point of the whole
//! aggregated cloud (movers at their keyframe places included) over each 2x2-pixel cell, and a
//! point may lie behind it by `DEPTH_SLACK_M` plus `DEPTH_SLACK_REL` of its depth (a surface
//! seen at a grazing angle changes depth fast across a cell). Mask pixels without a class (255,
//! sky), with free or an unknown id, or with a box-annotated class paint nothing: a static point
//! lies outside every box, so a vehicle or person pixel under it means the point is misplaced (a
//! pose error, the edge of the mask), not that it belongs to one. Points no camera paints are
//! left for the height rule.

use glam::Vec3;
use rayon::prelude::*;

use super::refine::MaskedCamera;
use super::split::UNLABELLED;
use crate::taxonomy::Taxonomy;

/// Depth-buffer cells are this many pixels on a side.
const CELL_PX: u32 = 2;
/// A point may lie this far behind its cell's nearest point, metres...
const DEPTH_SLACK_M: f32 = 0.3;
/// ...plus this share of its depth.
const DEPTH_SLACK_REL: f32 = 0.05;

/// One camera's projection of the cloud: the nearest depth per cell.
struct DepthCells {
    cols: u32,
    depth: Vec<f32>,
}

/// Pixel `(u, v)` and depth of `p` in `camera`, when it lies in front and inside the image.
fn pixel_of(m: &MaskedCamera, p: Vec3) -> Option<(u32, u32, f32)> {
    let q = m.camera.project(p.as_dvec3());
    let inside = q.z > 0.1
        && q.x >= 0.0
        && q.y >= 0.0
        && q.x < f64::from(m.camera.width)
        && q.y < f64::from(m.camera.height);
    inside.then_some((q.x as u32, q.y as u32, q.z as f32))
}

impl DepthCells {
    fn of(m: &MaskedCamera, cloud: &[Vec3]) -> DepthCells {
        let cols = m.camera.width.div_ceil(CELL_PX);
        let rows = m.camera.height.div_ceil(CELL_PX);
        let mut depth = vec![f32::INFINITY; (cols * rows) as usize];
        for &p in cloud {
            if let Some((u, v, d)) = pixel_of(m, p) {
                let cell = &mut depth[((v / CELL_PX) * cols + u / CELL_PX) as usize];
                *cell = cell.min(d);
            }
        }
        DepthCells { cols, depth }
    }

    fn sees(&self, u: u32, v: u32, d: f32) -> bool {
        let nearest = self.depth[((v / CELL_PX) * self.cols + u / CELL_PX) as usize];
        d <= nearest + DEPTH_SLACK_M + DEPTH_SLACK_REL * d
    }
}

/// Paints every [`UNLABELLED`] entry of `labels` (the first `labels.len()` points of `cloud`,
/// all in the keyframe's ego frame, as `cameras` are) that some camera sees with a pixel of a
/// static class of `taxonomy` ([`Taxonomy::is_unboxed_static`], free aside). Returns how many it
/// painted. Each point is painted on its own, so the threads cannot change the result.
pub fn paint_unlabelled(
    cloud: &[Vec3],
    labels: &mut [u8],
    cameras: &[MaskedCamera],
    taxonomy: &Taxonomy,
) -> usize {
    if cameras.is_empty() || !labels.contains(&UNLABELLED) {
        return 0;
    }
    let depth: Vec<DepthCells> = cameras
        .par_iter()
        .map(|m| DepthCells::of(m, cloud))
        .collect();
    let free = taxonomy.free_id();
    let static_class = taxonomy.unboxed_static_table();
    let n = labels.len();
    labels
        .par_iter_mut()
        .zip(&cloud[..n])
        .filter(|(label, _)| **label == UNLABELLED)
        .map(|(label, &p)| {
            let mut best: Option<(f32, u8)> = None;
            for (m, cells) in cameras.iter().zip(&depth) {
                let Some((u, v, d)) = pixel_of(m, p) else {
                    continue;
                };
                let class = m.mask[(v * m.camera.width + u) as usize];
                let paints = class < free && static_class[class as usize];
                if !paints || !cells.sees(u, v, d) || best.is_some_and(|(b, _)| b <= d) {
                    continue;
                }
                best = Some((d, class));
            }
            best.map_or(0, |(_, class)| {
                *label = class;
                1
            })
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::PinholeCamera;
    use crate::taxonomy::OCC3D_NUSCENES;
    use glam::DVec3;

    /// A camera at the origin looking along +x, 64x48: the top row sky (255), the bottom eight
    /// rows car (4), the rest manmade (15) on the left half and vegetation (16) on the right.
    fn camera() -> MaskedCamera {
        let camera = PinholeCamera::level("CAM", [64, 48], DVec3::ZERO, 0.0, 40.0);
        let mask = (0..48u32)
            .flat_map(|v| (0..64u32).map(move |u| (u, v)))
            .map(|(u, v)| match (v, u < 32) {
                (0, _) => 255,
                (40.., _) => 4,
                (_, true) => 15,
                _ => 16,
            })
            .collect();
        MaskedCamera { camera, mask }
    }

    #[test]
    fn a_point_takes_the_class_its_pixel_shows_unless_something_nearer_hides_it() {
        let cams = [camera()];
        // Pixel column u = x_img: the camera's y axis points to -y of the ego, so +y is left.
        let left = Vec3::new(10.0, 2.0, 0.0);
        let right = Vec3::new(10.0, -2.0, 0.0);
        let hidden = Vec3::new(20.0, 4.0, 0.0); // behind `left`'s cell
        let labelled = Vec3::new(10.0, -1.0, 0.0);
        let behind_camera = Vec3::new(-5.0, 0.0, 0.0);
        let up_in_sky = Vec3::new(10.0, 0.0, 5.999);
        let on_a_car_pixel = Vec3::new(10.0, 0.5, -5.0); // pixel row 44
        let cloud = [
            left,
            right,
            hidden,
            labelled,
            behind_camera,
            up_in_sky,
            on_a_car_pixel,
        ];
        let mut labels = [
            UNLABELLED, UNLABELLED, UNLABELLED, 4, UNLABELLED, UNLABELLED, UNLABELLED,
        ];
        let n = paint_unlabelled(&cloud, &mut labels, &cams, &OCC3D_NUSCENES);
        assert_eq!(labels[0], 15, "left half");
        assert_eq!(labels[1], 16, "right half");
        assert_eq!(
            labels[2], UNLABELLED,
            "hidden behind a nearer point in its cell"
        );
        assert_eq!(labels[3], 4, "labelled points keep their class");
        assert_eq!(labels[4], UNLABELLED, "behind the camera");
        assert_eq!(labels[5], UNLABELLED, "a sky pixel paints nothing");
        assert_eq!(
            labels[6], UNLABELLED,
            "a box-annotated class paints nothing on a static point"
        );
        assert_eq!(n, 2);
        // Without the occluder the far point is seen.
        let mut labels = [UNLABELLED];
        assert_eq!(
            paint_unlabelled(&[hidden], &mut labels, &cams, &OCC3D_NUSCENES),
            1
        );
        assert_eq!(labels[0], 15);
    }
}
