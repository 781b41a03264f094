//! Stage 4c, ground surfaces: TSDF fails on the ground (rays graze it), so the ground classes are
//! fitted instead. A uniform virtual xy grid (`ground.cell_size`) covers the target range; each
//! cell fits a plane `z = a + b x + c y` by least squares to the ground points within
//! `ground.radius` of its centre, rejects fits with too few points or an RMS residual above
//! `ground.max_rms`, and samples the plane over its own square at `mesh.sample_spacing`.

use glam::{DMat3, DVec3, Vec3};
use rayon::prelude::*;

use super::config::GroundConfig;
use super::knn::LabelIndex;
use crate::taxonomy::{FLAT_CLASSES, Taxonomy};

/// Which class ids of a taxonomy are ground (its [`FLAT_CLASSES`]: driveable surface, other
/// flat, sidewalk and terrain in Occ3D-nuScenes; road and walkable in Occ3D-Waymo).
#[derive(Clone, Copy, Debug)]
pub struct GroundClasses([bool; 256]);

impl GroundClasses {
    /// The ground classes of `taxonomy`.
    pub fn of(taxonomy: &Taxonomy) -> GroundClasses {
        let mut set = [false; 256];
        for id in FLAT_CLASSES.iter().filter_map(|n| taxonomy.id_of(n)) {
            set[id as usize] = true;
        }
        GroundClasses(set)
    }

    /// Whether `class` is a ground class.
    pub fn contains(&self, class: u8) -> bool {
        self.0[class as usize]
    }
}

/// A least-squares plane `z = a + b (x - cx) + c (y - cy)` through `points` around `(cx, cy)`,
/// with its RMS residual; `None` when the points do not fix a plane.
pub fn fit_plane(points: &[Vec3], cx: f64, cy: f64) -> Option<([f64; 3], f64)> {
    if points.len() < 3 {
        return None;
    }
    let mut ata = DMat3::ZERO;
    let mut atb = DVec3::ZERO;
    for p in points {
        let r = DVec3::new(1.0, p.x as f64 - cx, p.y as f64 - cy);
        ata += DMat3::from_cols(r * r.x, r * r.y, r * r.z);
        atb += r * p.z as f64;
    }
    if ata.determinant().abs() < 1e-9 * (points.len() as f64).powi(3) {
        return None;
    }
    let coef = ata.inverse() * atb;
    let sse: f64 = points
        .iter()
        .map(|p| {
            let z = coef.x + coef.y * (p.x as f64 - cx) + coef.z * (p.y as f64 - cy);
            (p.z as f64 - z).powi(2)
        })
        .sum();
    Some((coef.to_array(), (sse / points.len() as f64).sqrt()))
}

/// Samples of fitted ground planes over `[xmin, ymin, xmax, ymax]`. `flat_index` holds the
/// ground points projected to z = 0 with a cap of `config.radius`, in the order of `ground`.
pub fn fit_ground(
    ground: &[Vec3],
    flat_index: &LabelIndex<'_>,
    area: [f64; 4],
    config: &GroundConfig,
    spacing: f64,
) -> Vec<Vec3> {
    let cell = config.cell_size;
    let nx = ((area[2] - area[0]) / cell).round().max(0.0) as usize;
    let ny = ((area[3] - area[1]) / cell).round().max(0.0) as usize;
    let per = ((cell / spacing).ceil() as usize).max(1);
    (0..nx * ny)
        .into_par_iter()
        .map_init(Vec::new, |near, c| {
            let (cx, cy) = (
                area[0] + (c / ny) as f64 * cell + cell / 2.0,
                area[1] + (c % ny) as f64 * cell + cell / 2.0,
            );
            flat_index.within(Vec3::new(cx as f32, cy as f32, 0.0), near);
            if near.len() < config.min_points {
                return Vec::new();
            }
            let points: Vec<Vec3> = near.iter().map(|&i| ground[i as usize]).collect();
            let Some((coef, rms)) = fit_plane(&points, cx, cy) else {
                return Vec::new();
            };
            if rms > config.max_rms {
                return Vec::new();
            }
            let mut out = Vec::with_capacity(per * per);
            for i in 0..per {
                for j in 0..per {
                    let dx = (i as f64 + 0.5) / per as f64 * cell - cell / 2.0;
                    let dy = (j as f64 + 0.5) / per as f64 * cell - cell / 2.0;
                    let z = coef[0] + coef[1] * dx + coef[2] * dy;
                    out.push(DVec3::new(cx + dx, cy + dy, z).as_vec3());
                }
            }
            out
        })
        .flatten()
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tilted_plane_is_recovered_exactly() {
        let points: Vec<Vec3> = (0..50)
            .map(|i| {
                let (x, y) = ((i % 7) as f32 * 0.1, (i / 7) as f32 * 0.1);
                Vec3::new(x, y, 0.2 + 0.05 * x - 0.1 * y)
            })
            .collect();
        let (coef, rms) = fit_plane(&points, 0.0, 0.0).unwrap();
        assert!((coef[0] - 0.2).abs() < 1e-6 && (coef[1] - 0.05).abs() < 1e-6);
        assert!((coef[2] + 0.1).abs() < 1e-6 && rms < 1e-6);
        let line: Vec<Vec3> = (0..5).map(|i| Vec3::new(i as f32, 0.0, 0.0)).collect();
        assert!(
            fit_plane(&line, 0.0, 0.0).is_none(),
            "collinear points fix no plane"
        );
    }
}
