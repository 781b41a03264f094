//! Range images to points, as the Waymo Open Dataset defines them: a zlib-compressed
//! `MatrixFloat` of `[H, W, 4]` (range, intensity, elongation, in a no-label zone); row `r` looks
//! at the `r`-th beam inclination counted from the top (explicit inclinations reversed, or `H`
//! uniform ones between the calibrated minimum and maximum at row centres); column `c` at azimuth
//! `((W - c - 0.5) / W * 2 - 1) * pi` less the extrinsic's yaw. A pixel with range > 0 is a return:
//! `(cos az cos inc, sin az cos inc, sin inc) * range` in the LiDAR frame, through the extrinsic
//! into the vehicle frame. For the top LiDAR's first return, each pixel's own vehicle pose
//! (`[H, W, 6]`: roll, pitch, yaw, x, y, z, vehicle -> global) takes the point to the global frame
//! and the frame pose's inverse back into the frame's vehicle frame (ego-motion compensation).
//! Decompressed sizes are capped, so a lying payload cannot allocate without bound.

use std::io::Read;

use glam::{DMat3, DMat4, DVec3};
use prost::Message;

use super::proto::{LaserCalibration, RangeImage, Transform};
use crate::error::{Error, Result};

/// The largest decompressed payload accepted (the top LiDAR's is about 2.7 MB).
const MAX_PAYLOAD: u64 = 256 << 20;

/// `MatrixShape`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct MatrixShape {
    #[prost(int32, repeated, packed = "false", tag = "1")]
    pub dims: Vec<i32>,
}

/// `MatrixFloat`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct MatrixFloat {
    #[prost(float, repeated, packed = "true", tag = "1")]
    pub data: Vec<f32>,
    #[prost(message, optional, tag = "2")]
    pub shape: Option<MatrixShape>,
}

/// `MatrixInt32`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct MatrixInt32 {
    #[prost(int32, repeated, packed = "true", tag = "1")]
    pub data: Vec<i32>,
    #[prost(message, optional, tag = "2")]
    pub shape: Option<MatrixShape>,
}

/// A decoded `[H, W, C]` matrix.
#[derive(Clone, Debug, PartialEq)]
pub struct Matrix<T = f32> {
    pub dims: [usize; 3],
    pub data: Vec<T>,
}

/// Inflates `compressed` with the size cap; `what` names the field in errors.
fn inflate(compressed: &[u8], what: &str) -> Result<Vec<u8>> {
    let mut raw = Vec::new();
    flate2::read::ZlibDecoder::new(compressed)
        .take(MAX_PAYLOAD + 1)
        .read_to_end(&mut raw)
        .map_err(|e| Error::Invalid(format!("{what}: not zlib data ({e})")))?;
    if raw.len() as u64 > MAX_PAYLOAD {
        return Err(Error::Invalid(format!(
            "{what}: inflates beyond {MAX_PAYLOAD} bytes"
        )));
    }
    Ok(raw)
}

/// `data` shaped by `shape`, which must be `[H, W, channels]` and hold exactly its values.
fn shaped<T>(
    shape: Option<MatrixShape>,
    data: Vec<T>,
    channels: usize,
    what: &str,
) -> Result<Matrix<T>> {
    let bad = |m: String| Error::Invalid(format!("{what}: {m}"));
    let dims = shape.map(|s| s.dims).unwrap_or_default();
    let [h, w, c] = match dims.as_slice() {
        &[h, w, c] if h >= 0 && w >= 0 && c as usize == channels => {
            [h as usize, w as usize, channels]
        }
        _ => return Err(bad(format!("shape {dims:?}, expected [H, W, {channels}]"))),
    };
    if h.checked_mul(w).and_then(|n| n.checked_mul(c)) != Some(data.len()) {
        return Err(bad(format!("shape {dims:?} but {} values", data.len())));
    }
    Ok(Matrix {
        dims: [h, w, c],
        data,
    })
}

/// Inflates and parses a compressed `MatrixFloat` of `channels` channels; `what` names the field
/// in errors.
pub fn decode_matrix(compressed: &[u8], channels: usize, what: &str) -> Result<Matrix> {
    let raw = inflate(compressed, what)?;
    let m = MatrixFloat::decode(raw.as_slice())
        .map_err(|e| Error::Invalid(format!("{what}: not a MatrixFloat ({e})")))?;
    shaped(m.shape, m.data, channels, what)
}

/// Inflates and parses a compressed `MatrixInt32` of `channels` channels.
pub fn decode_int_matrix(compressed: &[u8], channels: usize, what: &str) -> Result<Matrix<i32>> {
    let raw = inflate(compressed, what)?;
    let m = MatrixInt32::decode(raw.as_slice())
        .map_err(|e| Error::Invalid(format!("{what}: not a MatrixInt32 ({e})")))?;
    shaped(m.shape, m.data, channels, what)
}

/// A 4x4 row-major `Transform` as a matrix.
pub fn transform_matrix(t: &Transform, what: &str) -> Result<DMat4> {
    let v: [f64; 16] = t.transform.as_slice().try_into().map_err(|_| {
        Error::Invalid(format!("{what}: {} values, expected 16", t.transform.len()))
    })?;
    if v.iter().any(|x| !x.is_finite()) {
        return Err(Error::Invalid(format!("{what}: not finite")));
    }
    Ok(DMat4::from_cols_array(&v).transpose())
}

/// The inclination of each row, top row first.
pub fn row_inclinations(calibration: &LaserCalibration, height: usize) -> Result<Vec<f64>> {
    let mut rows: Vec<f64> = if calibration.beam_inclinations.is_empty() {
        let (Some(lo), Some(hi)) = (
            calibration.beam_inclination_min,
            calibration.beam_inclination_max,
        ) else {
            return Err(Error::Invalid(
                "laser calibration: no beam inclinations and no min/max".into(),
            ));
        };
        (0..height)
            .map(|r| (0.5 + r as f64) / height as f64 * (hi - lo) + lo)
            .collect()
    } else if calibration.beam_inclinations.len() == height {
        calibration.beam_inclinations.clone()
    } else {
        return Err(Error::Invalid(format!(
            "laser calibration: {} beam inclinations for a range image of {height} rows",
            calibration.beam_inclinations.len()
        )));
    };
    rows.reverse();
    Ok(rows)
}

/// The LiDAR-frame azimuth of column `c` of a `width`-column range image from a LiDAR whose
/// extrinsic has yaw `yaw`: column 0 looks backwards, columns turn clockwise.
pub fn column_azimuth(c: usize, width: usize, yaw: f64) -> f64 {
    ((width - c) as f64 - 0.5) / width as f64 * 2.0 * std::f64::consts::PI
        - std::f64::consts::PI
        - yaw
}

/// The unit direction, in the LiDAR frame, of a ray at azimuth `az` and inclination `inc`.
pub fn ray_direction(az: f64, inc: f64) -> DVec3 {
    DVec3::new(az.cos() * inc.cos(), az.sin() * inc.cos(), inc.sin())
}

/// The yaw of a LiDAR extrinsic (`atan2(m[1][0], m[0][0])` of the row-major matrix).
pub fn extrinsic_yaw(extrinsic: &DMat4) -> f64 {
    extrinsic.x_axis.y.atan2(extrinsic.x_axis.x)
}

/// The returns of one range image.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Returns {
    /// Points in the frame's vehicle frame.
    pub points: Vec<DVec3>,
    /// Whether each point lies in a no-label zone.
    pub in_no_label_zone: Vec<bool>,
    /// The pixel `(row, column)` of each point.
    pub pixels: Vec<(u32, u32)>,
}

/// Vehicle -> global of a pixel pose `[roll, pitch, yaw, x, y, z]`.
fn pixel_pose(v: &[f32]) -> DMat4 {
    let [roll, pitch, yaw] = [v[0], v[1], v[2]].map(f64::from);
    let r =
        DMat3::from_rotation_z(yaw) * DMat3::from_rotation_y(pitch) * DMat3::from_rotation_x(roll);
    DMat4::from_mat3_translation(r, DVec3::new(v[3] as f64, v[4] as f64, v[5] as f64))
}

/// The points of `image` from the LiDAR of `calibration`; with `pixel_poses` (the top LiDAR's
/// decoded `[H, W, 6]` poses) and the frame's vehicle -> global `frame_pose`, ego-motion
/// compensated into the frame's vehicle frame.
pub fn range_image_returns(
    calibration: &LaserCalibration,
    image: &RangeImage,
    motion: Option<(&Matrix, DMat4)>,
) -> Result<Returns> {
    let Some(compressed) = image
        .range_image_compressed
        .as_ref()
        .filter(|b| !b.is_empty())
    else {
        return Ok(Returns::default());
    };
    let m = decode_matrix(compressed, 4, "range_image_compressed")?;
    let [h, w, _] = m.dims;
    let extrinsic = transform_matrix(
        calibration
            .extrinsic
            .as_ref()
            .ok_or_else(|| Error::Invalid("laser calibration: no extrinsic".into()))?,
        "laser extrinsic",
    )?;
    if let Some((poses, _)) = motion
        && poses.dims != [h, w, 6]
    {
        return Err(Error::Invalid(format!(
            "range_image_pose_compressed: shape {:?} for a {h}x{w} range image",
            poses.dims
        )));
    }
    let inclinations = row_inclinations(calibration, h)?;
    let yaw = extrinsic_yaw(&extrinsic);
    let to_frame = motion.map(|(_, frame_pose)| frame_pose.inverse());
    let mut out = Returns::default();
    for (r, inc) in inclinations.iter().enumerate() {
        for c in 0..w {
            let px = &m.data[(r * w + c) * 4..(r * w + c) * 4 + 4];
            let range = px[0] as f64;
            // No return: range 0 or -1 (NaN is no return either).
            if range.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                continue;
            }
            let sensor = ray_direction(column_azimuth(c, w, yaw), *inc) * range;
            let mut p = extrinsic.transform_point3(sensor);
            if let (Some((poses, _)), Some(to_frame)) = (motion, &to_frame) {
                let pose = pixel_pose(&poses.data[(r * w + c) * 6..(r * w + c) * 6 + 6]);
                p = to_frame.transform_point3(pose.transform_point3(p));
            }
            out.points.push(p);
            out.in_no_label_zone.push(px[3] > 0.0);
            out.pixels.push((r as u32, c as u32));
        }
    }
    Ok(out)
}

fn shape_of(dims: [usize; 3]) -> Option<MatrixShape> {
    Some(MatrixShape {
        dims: dims.iter().map(|&d| d as i32).collect(),
    })
}

fn deflate(message: &impl Message) -> Vec<u8> {
    use std::io::Write;
    let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
    z.write_all(&message.encode_to_vec()).expect("in memory");
    z.finish().expect("in memory")
}

/// A compressed `MatrixFloat` of `dims` (the inverse of [`decode_matrix`]), for writers and tests.
pub fn encode_matrix(dims: [usize; 3], data: &[f32]) -> Vec<u8> {
    deflate(&MatrixFloat {
        data: data.to_vec(),
        shape: shape_of(dims),
    })
}

/// A compressed `MatrixInt32` of `dims` (the inverse of [`decode_int_matrix`]).
pub fn encode_int_matrix(dims: [usize; 3], data: &[i32]) -> Vec<u8> {
    deflate(&MatrixInt32 {
        data: data.to_vec(),
        shape: shape_of(dims),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn calibration(inclinations: Vec<f64>) -> LaserCalibration {
        LaserCalibration {
            name: Some(1),
            beam_inclinations: inclinations,
            beam_inclination_min: Some(-0.3),
            beam_inclination_max: Some(0.1),
            extrinsic: Some(Transform {
                transform: DMat4::from_translation(DVec3::new(1.0, 0.0, 2.0))
                    .transpose()
                    .to_cols_array()
                    .to_vec(),
            }),
        }
    }

    #[test]
    fn a_hand_computed_pixel_lands_where_the_formulas_put_it() {
        // 2 rows x 4 columns, uniform inclinations -0.2 (bottom row) and 0.0 (top row); only
        // pixel (row 0, column 1) has a return, 10 m, in a no-label zone.
        let (h, w) = (2, 4);
        let mut data = vec![0f32; h * w * 4];
        let pixel = 4; // row 0, column 1
        data[pixel] = 10.0;
        data[pixel + 3] = 1.0;
        let mut cal = calibration(Vec::new());
        cal.beam_inclination_min = Some(-0.3);
        cal.beam_inclination_max = Some(0.1);
        let image = RangeImage {
            range_image_compressed: Some(encode_matrix([h, w, 4], &data).into()),
            ..RangeImage::default()
        };
        let r = range_image_returns(&cal, &image, None).unwrap();
        assert_eq!(r.pixels, [(0, 1)]);
        assert_eq!(r.in_no_label_zone, [true]);
        // Row 0 is the top: inclination (0.5 + 1) / 2 * 0.4 - 0.3 = 0.0; column 1 of 4: azimuth
        // (4 - 1 - 0.5) / 4 * 2 pi - pi = pi / 4.
        let want = DVec3::new(
            10.0 * (0.25 * std::f64::consts::PI).cos(),
            10.0 * (0.25 * std::f64::consts::PI).sin(),
            0.0,
        ) + DVec3::new(1.0, 0.0, 2.0);
        assert!((r.points[0] - want).length() < 1e-9, "{:?}", r.points[0]);
    }

    #[test]
    fn lying_payloads_are_refused() {
        let image = |bytes: Vec<u8>| RangeImage {
            range_image_compressed: Some(bytes.into()),
            ..RangeImage::default()
        };
        let cal = calibration(Vec::new());
        let err = |e: Result<Returns>| e.unwrap_err().to_string();
        assert!(err(range_image_returns(&cal, &image(vec![1, 2, 3]), None)).contains("not zlib"));
        let wrong_count = encode_matrix([2, 2, 4], &[1.0; 15]);
        assert!(err(range_image_returns(&cal, &image(wrong_count), None)).contains("15 values"));
        let three_channels = encode_matrix([2, 2, 3], &[1.0; 12]);
        assert!(
            err(range_image_returns(&cal, &image(three_channels), None))
                .contains("expected [H, W, 4]")
        );
        let rows = calibration(vec![0.1, 0.2, 0.3]);
        let ok = encode_matrix([2, 2, 4], &[1.0; 16]);
        assert!(err(range_image_returns(&rows, &image(ok), None)).contains("3 beam inclinations"));
    }
}
