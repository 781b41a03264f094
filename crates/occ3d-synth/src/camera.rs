//! Camera images of the synthetic world by ray casting the same solids the LiDAR sees: an RGB
//! image that reads as a street (sun and sky light, per-class materials, lane markings, windows,
//! texture noise, sky gradient) and the 2D semantic mask in Occ3D ids (255 where the sky is).

use glam::DVec3;
use rayon::prelude::*;

use super::bvh::Bvh;
use super::world::class;
use occ3d_core::geometry::{PinholeCamera, Pose};
use occ3d_core::taxonomy::{OCC3D_NUSCENES, lidarseg_index_to_occ3d};

/// Mask value of pixels that see no surface (sky).
pub const NO_LABEL: u8 = 255;

/// An RGB image and its semantic mask, row-major.
pub struct Rendered {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// RGB bytes.
    pub rgb: Vec<u8>,
    /// Occ3D class id per pixel, [`NO_LABEL`] for sky.
    pub semantic: Vec<u8>,
}

/// Renders `camera` mounted on the ego at `ego_to_street` (the world posed for this instant).
pub fn render(world: &Bvh, camera: &PinholeCamera, ego_to_street: &Pose) -> Rendered {
    let cam_to_street = ego_to_street.compose(&camera.cam_to_ego);
    let m = camera.pixel_to_ray_matrix();
    let origin = cam_to_street.translation;
    let (w, h) = (camera.width as usize, camera.height as usize);
    let rows: Vec<(Vec<u8>, Vec<u8>)> = (0..h)
        .into_par_iter()
        .map(|v| {
            let mut rgb = Vec::with_capacity(w * 3);
            let mut sem = Vec::with_capacity(w);
            for u in 0..w {
                let d_ego = camera.pixel_ray_with(&m, u as f64 + 0.5, v as f64 + 0.5);
                let d = ego_to_street.transform_vector(d_ego).normalize();
                let (color, label) = shade(world, origin, d);
                rgb.extend_from_slice(&color);
                sem.push(label);
            }
            (rgb, sem)
        })
        .collect();
    let (rgb, semantic): (Vec<Vec<u8>>, Vec<Vec<u8>>) = rows.into_iter().unzip();
    Rendered {
        width: camera.width,
        height: camera.height,
        rgb: rgb.concat(),
        semantic: semantic.concat(),
    }
}

const SUN: DVec3 = DVec3::new(0.45, 0.3, 0.84);

fn shade(world: &Bvh, o: DVec3, d: DVec3) -> ([u8; 3], u8) {
    let Some(h) = world.cast(o, d, 400.0) else {
        return (sky(d), NO_LABEL);
    };
    let part = world.parts()[h.part];
    let p = o + d * h.hit.t;
    let n = h.hit.normal;
    let base = material(part.class, part.object, p, n);
    let sun = n.dot(SUN.normalize()).max(0.0);
    // A shadow ray toward the sun darkens what the buildings and cars occlude.
    let lit = if sun > 0.0 && world.cast(p + n * 1e-3, SUN.normalize(), 200.0).is_none() {
        sun
    } else {
        0.0
    };
    let light = 0.35 + 0.2 * n.z.max(0.0) + 0.6 * lit;
    let fog = (h.hit.t / 250.0).min(0.5);
    let haze = [200.0, 210.0, 225.0];
    let color = std::array::from_fn(|k| {
        let c = base[k] * light * (1.0 - fog) + haze[k] * fog;
        c.clamp(0.0, 255.0) as u8
    });
    let label = lidarseg_index_to_occ3d(part.class).unwrap_or(0);
    (color, label)
}

fn sky(d: DVec3) -> [u8; 3] {
    let t = d.z.clamp(0.0, 1.0).sqrt();
    let horizon = [214.0, 226.0, 240.0];
    let zenith = [92.0, 140.0, 212.0];
    std::array::from_fn(|k| (horizon[k] + (zenith[k] - horizon[k]) * t) as u8)
}

/// A cheap deterministic hash of a cell, in `[0, 1)`.
fn noise(p: DVec3, scale: f64, salt: u32) -> f64 {
    let q = (p * scale).floor();
    let mut h = (q.x as i64 as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)
        ^ (q.y as i64 as u64).wrapping_mul(0xc2b2_ae3d_27d4_eb4f)
        ^ (q.z as i64 as u64).wrapping_mul(0x1656_67b1_9e37_79f9)
        ^ salt as u64;
    h ^= h >> 31;
    h = h.wrapping_mul(0xbf58_476d_1ce4_e5b9);
    h ^= h >> 29;
    (h >> 11) as f64 / (1u64 << 53) as f64
}

/// Surface colour (linear-ish RGB, 0..255) by class with procedural detail.
fn material(fine: u8, object: u32, p: DVec3, n: DVec3) -> [f64; 3] {
    let grain = 0.9 + 0.2 * noise(p, 6.0, 1);
    let tint = |c: [f64; 3], k: f64| c.map(|v| v * k);
    match fine {
        class::DRIVEABLE => {
            let dash = (p.x.rem_euclid(6.0)) < 3.0;
            let centre = p.y.abs() < 0.12;
            let lane = (p.y.abs() - 3.5).abs() < 0.08 && dash;
            let edge = (p.y.abs() - 7.0).abs() < 0.08;
            if centre || lane || edge {
                [235.0, 235.0, 225.0]
            } else {
                tint([85.0, 87.0, 92.0], grain)
            }
        }
        class::SIDEWALK => {
            let joint = p.x.rem_euclid(1.5) < 0.05 || n.z < 0.5;
            tint(
                if joint {
                    [140.0, 138.0, 132.0]
                } else {
                    [175.0, 172.0, 165.0]
                },
                grain,
            )
        }
        class::TERRAIN => tint([96.0, 140.0, 60.0], 0.8 + 0.4 * noise(p, 3.0, 2)),
        class::OTHER_FLAT => tint([120.0, 96.0, 110.0], grain),
        class::VEGETATION => {
            if n.z.abs() < 0.2 && p.z < 3.0 {
                tint([95.0, 70.0, 45.0], grain)
            } else {
                tint([45.0, 120.0, 45.0], 0.7 + 0.5 * noise(p, 2.5, 3))
            }
        }
        class::MANMADE => {
            // Facades: a per-building colour and a grid of windows on vertical faces.
            let hue = noise(DVec3::splat(object as f64), 1.0, 4);
            let wall = [
                170.0 + 60.0 * hue,
                150.0 + 40.0 * hue,
                130.0 + 30.0 * (1.0 - hue),
            ];
            let along = if n.x.abs() > n.y.abs() { p.y } else { p.x };
            let window = n.z.abs() < 0.3
                && p.z > 1.0
                && along.rem_euclid(3.0) < 1.6
                && p.z.rem_euclid(3.2) > 1.2;
            if window {
                [70.0, 90.0, 115.0]
            } else {
                tint(wall, grain)
            }
        }
        class::EGO => [40.0, 40.0, 45.0],
        _ => {
            let id = lidarseg_index_to_occ3d(fine).unwrap_or(0);
            let c = OCC3D_NUSCENES.classes[id as usize].color;
            let base = c.map(|v| v as f64 * 0.8 + 30.0);
            // Cars: dark glass on the cabin; buses: a band of windows.
            let glass = match fine {
                class::CAR => p.z > 1.05,
                class::BUS => (1.5..2.6).contains(&p.z) && p.x.rem_euclid(1.8) < 1.4,
                _ => false,
            };
            if glass && n.z.abs() < 0.5 {
                [50.0, 60.0, 75.0]
            } else {
                tint(base, grain)
            }
        }
    }
}
