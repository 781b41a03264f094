//! Shared inputs of the benchmarks: a simple street of boxes and the 32-beam LiDAR sweeps taken
//! along it, the six nuScenes cameras, frames and predictions derived from the real sample, and a
//! street-like grid of display codes; point clouds shuffled and written as `.npy` files.

use std::path::Path;

use glam::{DMat3, DVec3, Vec3};
use occ3d_core::geometry::PinholeCamera;
use occ3d_core::io::point_array::point_array_npy;
use occ3d_core::rng::Rng;
use occ3d_core::{Dense3, GridSpec, OccLabel};
use occ3d_render::{Frame, View};

/// Axis-aligned boxes of a simple street: buildings on both sides, parked cars, a ground plane.
pub struct Street {
    boxes: Vec<(DVec3, DVec3, u8)>,
}

impl Street {
    pub fn new(seed: u64) -> Street {
        let mut r = Rng::new(seed);
        let mut boxes = Vec::new();
        let mut x = -90.0;
        while x < 90.0 {
            let w = r.range(8.0, 20.0);
            for side in [-1.0, 1.0] {
                let y0 = side * r.range(12.0, 16.0);
                let h = r.range(4.0, 15.0);
                let (lo, hi) = if side > 0.0 {
                    (y0, y0 + 10.0)
                } else {
                    (y0 - 10.0, y0)
                };
                boxes.push((DVec3::new(x, lo, 0.0), DVec3::new(x + w - 1.0, hi, h), 15));
                if r.f64() < 0.6 {
                    let cy = side * r.range(4.5, 6.0);
                    boxes.push((
                        DVec3::new(x + 1.0, cy - 0.9, 0.0),
                        DVec3::new(x + 5.5, cy + 0.9, 1.6),
                        4,
                    ));
                }
            }
            x += w;
        }
        Street { boxes }
    }

    /// Distance along unit `d` from `o` to the first surface and its class.
    pub fn hit(&self, o: DVec3, d: DVec3) -> Option<(f64, u8)> {
        let mut best = (d.z < 0.0).then(|| (-o.z / d.z, 11u8));
        for (lo, hi, class) in &self.boxes {
            let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
            for k in 0..3 {
                let (a, b) = ((lo[k] - o[k]) / d[k], (hi[k] - o[k]) / d[k]);
                t0 = t0.max(a.min(b));
                t1 = t1.min(a.max(b));
            }
            if t0 <= t1 && best.is_none_or(|(t, _)| t0 < t) {
                best = Some((t0, *class));
            }
        }
        best.filter(|(t, _)| *t < 100.0)
    }
}

/// `n` points of 32-beam sweeps (+10 to -30 degrees) taken along a 40 m drive, in the ego frame
/// of the middle sweep, each with its sensor origin.
pub fn aggregated_cloud(n: usize) -> (Vec<Vec3>, Vec<Vec3>, Vec<u8>) {
    let street = Street::new(1);
    let mut r = Rng::new(2);
    let (mut points, mut origins, mut labels) = (Vec::new(), Vec::new(), Vec::new());
    let mut sweep = 0;
    while points.len() < n {
        let origin = DVec3::new(-20.0 + (sweep % 80) as f64 * 0.5, 0.0, 1.84);
        for beam in 0..32 {
            let el = (10.0 - 40.0 * beam as f64 / 31.0).to_radians();
            let mut az = r.range(0.0, 0.4);
            while az < 360.0 && points.len() < n {
                let a = az.to_radians();
                let d = DVec3::new(el.cos() * a.cos(), el.cos() * a.sin(), el.sin());
                if let Some((t, class)) = street.hit(origin, d)
                    && r.f64() > 0.05
                {
                    let p = origin + d * (t + r.normal() * 0.02);
                    points.push(p.as_vec3());
                    origins.push(origin.as_vec3());
                    labels.push(class);
                }
                az += 0.4;
            }
        }
        sweep += 1;
    }
    (points, origins, labels)
}

/// The cloud `(points, origins, labels)` in a random order (seeded), as a user's file may hold it.
pub fn shuffled_cloud(
    cloud: &(Vec<Vec3>, Vec<Vec3>, Vec<u8>),
    seed: u64,
) -> (Vec<Vec3>, Vec<Vec3>, Vec<u8>) {
    let mut order: Vec<usize> = (0..cloud.0.len()).collect();
    Rng::new(seed).shuffle(&mut order);
    let pick = |v: &[Vec3]| order.iter().map(|&i| v[i]).collect::<Vec<_>>();
    (
        pick(&cloud.0),
        pick(&cloud.1),
        order.iter().map(|&i| cloud.2[i]).collect(),
    )
}

/// Writes `values` as an N x 3 float32 `.npy` file `dir/name`.
pub fn write_points(dir: &Path, name: &str, values: &[Vec3]) -> std::path::PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, point_array_npy(values).to_npy_bytes()).unwrap();
    path
}

/// The six nuScenes cameras (yaw 0, -55, 55, -110, 110, 180 degrees) at 1600x900.
pub fn nuscenes_cameras() -> Vec<PinholeCamera> {
    let names = [
        "CAM_FRONT",
        "CAM_FRONT_RIGHT",
        "CAM_FRONT_LEFT",
        "CAM_BACK_RIGHT",
        "CAM_BACK_LEFT",
        "CAM_BACK",
    ];
    let yaws = [0.0f64, -55.0, 55.0, -110.0, 110.0, 180.0];
    names
        .iter()
        .zip(yaws)
        .map(|(name, yaw)| {
            let at = DMat3::from_rotation_z(yaw.to_radians()) * DVec3::new(1.0, 0.0, 0.0);
            let position = DVec3::new(1.0, 0.0, 1.6) + at * 0.5;
            PinholeCamera::level(name, [1600, 900], position, yaw, 1266.0)
        })
        .collect()
}

/// A frame derived from the real one: rolled in x/y, optionally mirrored, so that the content
/// and its compressibility stay realistic.
pub fn derived(label: &OccLabel, f: usize) -> OccLabel {
    let (dx, dy, flip) = (f % 37, (f * 7) % 41, f % 2 == 1);
    let shift = |a: &Dense3<u8>| {
        let mut out = a.clone();
        for i in 0..200 {
            for j in 0..200 {
                let sj = if flip { 199 - j } else { j };
                for k in 0..16 {
                    out.set([i, j, k], a.get([(i + dx) % 200, (sj + dy) % 200, k]));
                }
            }
        }
        out
    };
    OccLabel {
        semantics: shift(&label.semantics),
        mask_lidar: shift(&label.mask_lidar),
        mask_camera: shift(&label.mask_camera),
        ..label.clone()
    }
}

/// A plausible prediction: the truth with voxels blurred along x and a share relabelled.
pub fn prediction(truth: &Dense3<u8>, seed: u64) -> Dense3<u8> {
    let mut r = Rng::new(seed);
    let mut out = truth.clone();
    for i in 1..200 {
        for j in 0..200 {
            for k in 0..16 {
                if r.f64() < 0.1 {
                    out.set([i, j, k], truth.get([i - 1, j, k]));
                }
            }
        }
    }
    out
}

pub fn walk_size(dir: &Path) -> u64 {
    std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| {
            let p = e.path();
            if p.is_dir() {
                walk_size(&p)
            } else {
                p.metadata().map(|m| m.len()).unwrap_or(0)
            }
        })
        .sum()
}

/// An Occ3D-Waymo fine label (1600x1600x64) of the street-like grid: ground as road, blocks as
/// vehicles, buildings and vegetation; observed where occupied and in the air of the lower half.
pub fn waymo_fine_street_label() -> OccLabel {
    let grid = GridSpec::OCC3D_WAYMO_FINE;
    let street = street_codes(&grid);
    let mut label = OccLabel::empty(grid, occ3d_core::label::Flavour::Waymo);
    // Street codes to Waymo classes: ground -> road, blocks -> vehicle, building, vegetation.
    let class_of = |c: u8| match c {
        14 => Some(13u8),
        2 => Some(1),
        11 => Some(10),
        12 => Some(11),
        _ => None,
    };
    let nz = grid.dims[2];
    for (i, &c) in street.as_slice().iter().enumerate() {
        if let Some(class) = class_of(c) {
            label.semantics.as_mut_slice()[i] = class;
        }
        // Observed: the occupied voxels and the air of the lower half.
        let observed = u8::from(class_of(c).is_some() || i % nz < nz / 2);
        label.mask_lidar.as_mut_slice()[i] = observed;
        label.mask_camera.as_mut_slice()[i] = observed;
    }
    label
}

/// Display codes of a dense street-like grid: ground everywhere, blocks of buildings and cars
/// (as many per square metre as on the 1600 grid).
pub fn street_codes(grid: &GridSpec) -> Dense3<u8> {
    let mut codes = Dense3::filled(grid.dims, 0u8);
    let mut r = Rng::new(5);
    let [nx, ny, nz] = grid.dims;
    let c = codes.as_mut_slice();
    for col in c.chunks_mut(nz) {
        col[..4].fill(14);
    }
    let blocks = 1500 * (nx * ny) / (1600 * 1600);
    for _ in 0..blocks {
        let (x0, y0) = (
            r.below(nx as u64 - 80) as usize,
            r.below(ny as u64 - 80) as usize,
        );
        let (w, d, h) = (
            20 + r.below(60) as usize,
            20 + r.below(60) as usize,
            8 + r.below(56) as usize,
        );
        let code = [2u8, 11, 12][r.below(3) as usize];
        for i in x0..x0 + w {
            for j in y0..y0 + d {
                let col = (i * ny + j) * nz;
                c[col + 4..col + (4 + h).min(nz)].fill(code);
            }
        }
    }
    codes
}

/// A 1280x720 frame of `view` on white, with the ego car drawn, as the render benches time.
pub fn hd_frame(view: &View) -> Frame<'_> {
    Frame {
        view,
        width: 1280,
        height: 720,
        background: [255; 4],
        ego: true,
        overlay: None,
        ids: false,
    }
}
