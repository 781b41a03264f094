//! LiDAR point files of the nuScenes layout: `.pcd.bin` (little-endian float32 x 5 per point:
//! x, y, z, intensity, ring index, in the sensor frame) and lidarseg `.bin` (one uint8 class
//! index per point).

use std::path::Path;

use crate::error::{Error, Result};
use crate::scene::points::LidarPoint;

/// Bytes per point in a `.pcd.bin` file.
pub const POINT_BYTES: usize = 20;

/// Reads a `.pcd.bin`; fails on a size not divisible by 20 bytes or non-finite coordinates.
pub fn read_points(path: &Path) -> Result<Vec<LidarPoint>> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse_points(path, &bytes)
}

/// Parses the bytes of a `.pcd.bin` (`path` names it in messages).
pub fn parse_points(path: &Path, bytes: &[u8]) -> Result<Vec<LidarPoint>> {
    if !bytes.len().is_multiple_of(POINT_BYTES) {
        return Err(Error::bad_file(
            path,
            format!(
                "{} bytes is not a whole number of 20-byte points (5 x float32)",
                bytes.len()
            ),
        ));
    }
    let f = |c: &[u8], i: usize| f32::from_le_bytes(c[i * 4..i * 4 + 4].try_into().unwrap());
    let points: Vec<LidarPoint> = bytes
        .chunks_exact(POINT_BYTES)
        .map(|c| LidarPoint {
            xyz: [f(c, 0), f(c, 1), f(c, 2)],
            intensity: f(c, 3),
            ring: f(c, 4),
        })
        .collect();
    if let Some(i) = points
        .iter()
        .position(|p| p.xyz.iter().any(|v| !v.is_finite()))
    {
        return Err(Error::bad_file(
            path,
            format!("point {i} has non-finite coordinates {:?}", points[i].xyz),
        ));
    }
    Ok(points)
}

/// The bytes of a `.pcd.bin` holding `points`.
pub fn points_bytes(points: &[LidarPoint]) -> Vec<u8> {
    let mut out = Vec::with_capacity(points.len() * POINT_BYTES);
    for p in points {
        for v in [p.xyz[0], p.xyz[1], p.xyz[2], p.intensity, p.ring] {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    out
}

/// Reads a lidarseg `.bin` for a cloud of `n_points`; fails when the lengths differ or a class
/// index is not one of the 32 lidarseg classes.
pub fn read_lidarseg(path: &Path, n_points: usize) -> Result<Vec<u8>> {
    let labels = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    if labels.len() != n_points {
        return Err(Error::bad_file(
            path,
            format!("{} labels for a cloud of {n_points} points", labels.len()),
        ));
    }
    if let Some(i) = labels.iter().position(|&l| l >= 32) {
        return Err(Error::bad_file(
            path,
            format!("point {i} has lidarseg class {} (0..31 exist)", labels[i]),
        ));
    }
    Ok(labels)
}
