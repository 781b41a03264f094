//! Spinning LiDARs scanning the synthetic world: a firing pattern ([`ScanPattern`]; the nuScenes
//! HDL-32E, [`Hdl32`]: beams from +10.67 to -30.67 degrees at 1.33 degree spacing, 1084 columns
//! per turn, returns up to 100 m) scanned with range noise and dropout from a sensor pose that
//! may move during the sweep.

use glam::DVec3;

use super::bvh::Bvh;
use occ3d_core::geometry::Pose;
use occ3d_core::rng::Rng;
use occ3d_core::scene::points::LidarPoint;

/// Beam count.
pub const BEAMS: usize = 32;
/// Columns (firings) per revolution.
pub const COLUMNS: usize = 1084;
/// Maximum range, m.
pub const MAX_RANGE: f64 = 100.0;

/// Elevation of beam `b` in radians (beam 0 highest).
pub fn elevation(b: usize) -> f64 {
    (10.67 - 1.33 * b as f64).to_radians()
}

/// Sensor-frame unit direction of beam `b` at column `c` (column 0 looks along sensor +x).
pub fn direction(b: usize, c: usize) -> DVec3 {
    let el = elevation(b);
    let az = std::f64::consts::TAU * c as f64 / COLUMNS as f64;
    DVec3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin())
}

/// Where a spinning LiDAR fires: `columns` firings per turn of `beams` rays each.
pub trait ScanPattern: Sync {
    /// Firings per revolution.
    fn columns(&self) -> usize;
    /// Rays per firing.
    fn beams(&self) -> usize;
    /// Sensor-frame unit direction of beam `b` at column `c`.
    fn direction(&self, b: usize, c: usize) -> DVec3;
    /// Maximum range, m.
    fn max_range(&self) -> f64;

    /// Every direction of one turn, column by column.
    fn directions(&self) -> Vec<DVec3> {
        (0..self.columns())
            .flat_map(|c| (0..self.beams()).map(move |b| self.direction(b, c)))
            .collect()
    }
}

/// The nuScenes LIDAR_TOP, an HDL-32E.
pub struct Hdl32;

impl ScanPattern for Hdl32 {
    fn columns(&self) -> usize {
        COLUMNS
    }
    fn beams(&self) -> usize {
        BEAMS
    }
    fn direction(&self, b: usize, c: usize) -> DVec3 {
        direction(b, c)
    }
    fn max_range(&self) -> f64 {
        MAX_RANGE
    }
}

/// Noise model of a scan.
#[derive(Clone, Copy, Debug)]
pub struct Noise {
    /// Standard deviation of the range, m.
    pub range_sigma: f64,
    /// Probability that a return is lost.
    pub dropout: f64,
    /// The extra noise of dark or glassy surfaces, when the scene has them.
    pub dark: Option<DarkNoise>,
}

/// What a dark or glassy surface adds to [`Noise`].
#[derive(Clone, Copy, Debug)]
pub struct DarkNoise {
    /// Extra range standard deviation, m.
    pub range_sigma: f64,
    /// Probability that a return is lost (after the general dropout).
    pub dropout: f64,
}

/// One return: the point in the sensor frame, its lidarseg class and the object it hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Return {
    /// The point (sensor frame), intensity and ring (the beam).
    pub point: LidarPoint,
    /// The column it was fired at.
    pub column: u32,
    /// Lidarseg class of the surface hit.
    pub class: u8,
    /// Index of the object hit.
    pub object: u32,
}

/// Scans `world` (posed for this sweep) with `pattern` from `sensor_at(fraction)`, the sensor ->
/// street pose at each fraction `[0, 1)` of the revolution; with `noise` None the scan is ideal
/// (no noise, no dropout). Rays that hit nothing give no return.
pub fn scan(
    world: &Bvh,
    pattern: &dyn ScanPattern,
    sensor_at: &dyn Fn(f64) -> Pose,
    noise: Option<(Noise, &mut Rng)>,
) -> Vec<Return> {
    let mut noise = noise;
    let (columns, beams) = (pattern.columns(), pattern.beams());
    let mut out = Vec::with_capacity(beams * columns);
    for c in 0..columns {
        let pose = sensor_at(c as f64 / columns as f64);
        for b in 0..beams {
            let d_sensor = pattern.direction(b, c);
            let d = pose.transform_vector(d_sensor);
            let Some(h) = world.cast(pose.translation, d, pattern.max_range()) else {
                continue;
            };
            let mut range = h.hit.t;
            let part = world.parts()[h.part];
            if let Some((n, rng)) = noise.as_mut() {
                if rng.f64() < n.dropout {
                    continue;
                }
                range += rng.normal() * n.range_sigma;
                if let Some(dark) = n.dark.filter(|_| part.dark) {
                    if rng.f64() < dark.dropout {
                        continue;
                    }
                    range += rng.normal() * dark.range_sigma;
                }
            }
            let p = d_sensor * range;
            let incidence = h.hit.normal.dot(-d).clamp(0.0, 1.0);
            let intensity = (reflectivity(part.class) * (0.3 + 0.7 * incidence) * 255.0).round();
            out.push(Return {
                point: LidarPoint {
                    xyz: [p.x as f32, p.y as f32, p.z as f32],
                    intensity: intensity as f32,
                    ring: b as f32,
                },
                column: c as u32,
                class: part.class,
                object: part.object,
            });
        }
    }
    out
}

/// Relative reflectivity by lidarseg class (road markings aside, asphalt is dark, signs bright).
fn reflectivity(class: u8) -> f64 {
    use super::world::class::*;
    match class {
        DRIVEABLE => 0.08,
        SIDEWALK | OTHER_FLAT => 0.15,
        TERRAIN | VEGETATION => 0.2,
        CAR | TRUCK | BUS | TRAILER | CONSTRUCTION | MOTORCYCLE | BICYCLE => 0.35,
        BARRIER | TRAFFIC_CONE => 0.6,
        _ => 0.25,
    }
}
