//! Point sets as numpy `.npy` arrays: N x 3 float32 (or float64) rows of x, y, z, as users
//! export LiDAR points and their sensor origins for `visibility`.

use std::path::Path;

use glam::Vec3;
use rayon::prelude::*;

use super::npy::{DType, NpyArray};
use crate::error::{Error, Result};

/// Reads an N x 3 float array of finite coordinates.
pub fn read_point_array(path: &Path) -> Result<Vec<Vec3>> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse_point_array(path, bytes)
}

/// [`read_point_array`] of bytes already read (`path` names them in messages). The rows are
/// converted and checked in parallel, straight from the file's bytes.
pub fn parse_point_array(path: &Path, bytes: Vec<u8>) -> Result<Vec<Vec3>> {
    let array = NpyArray::parse(bytes).map_err(|m| Error::bad_file(path, m))?;
    if !matches!(array.dtype, DType::F32 | DType::F64)
        || array.shape.len() != 2
        || array.shape[1] != 3
    {
        return Err(Error::bad_file(
            path,
            format!(
                "expected an N x 3 float32 or float64 array of points, got {} of shape {:?}",
                array.dtype.numpy_name(),
                array.shape
            ),
        ));
    }
    // As f32, the type the ray casting uses: a float64 beyond its range is as unusable as NaN.
    let points: Vec<Vec3> = match array.dtype {
        DType::F32 => rows::<4>(array.data(), |b| f32::from_le_bytes(b.try_into().unwrap())),
        _ => rows::<8>(array.data(), |b| {
            f64::from_le_bytes(b.try_into().unwrap()) as f32
        }),
    };
    if let Some(i) = points.par_iter().position_first(|v| !v.is_finite()) {
        return Err(Error::bad_file(
            path,
            format!("row {i} holds a non-finite coordinate (or one beyond float32)"),
        ));
    }
    Ok(points)
}

/// Rows of three `S`-byte values, each read by `value`, in parallel.
fn rows<const S: usize>(data: &[u8], value: impl Fn(&[u8]) -> f32 + Sync) -> Vec<Vec3> {
    data.par_chunks_exact(3 * S)
        .with_min_len(1 << 14)
        .map(|r| Vec3::new(value(&r[..S]), value(&r[S..2 * S]), value(&r[2 * S..])))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(
        dir: &tempfile::TempDir,
        name: &str,
        dtype: DType,
        shape: Vec<usize>,
        data: Vec<u8>,
    ) -> std::path::PathBuf {
        let p = dir.path().join(name);
        std::fs::write(
            &p,
            NpyArray::new(dtype, shape, data).unwrap().to_npy_bytes(),
        )
        .unwrap();
        p
    }

    #[test]
    fn reads_float_rows_and_refuses_other_shapes_types_and_nan() {
        let dir = tempfile::tempdir().unwrap();
        let f32s = |v: &[f32]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
        let ok = write(
            &dir,
            "ok.npy",
            DType::F32,
            vec![2, 3],
            f32s(&[1.0, 2.0, 3.0, -4.0, 5.5, 6.0]),
        );
        assert_eq!(
            read_point_array(&ok).unwrap(),
            vec![Vec3::new(1.0, 2.0, 3.0), Vec3::new(-4.0, 5.5, 6.0)]
        );
        let flat = write(&dir, "flat.npy", DType::F32, vec![6], f32s(&[0.0; 6]));
        let e = read_point_array(&flat).unwrap_err().to_string();
        assert!(e.contains("flat.npy") && e.contains("N x 3"), "{e}");
        let ints = write(&dir, "ints.npy", DType::I32, vec![1, 3], vec![0; 12]);
        assert!(
            read_point_array(&ints)
                .unwrap_err()
                .to_string()
                .contains("int32")
        );
        let nan = write(
            &dir,
            "nan.npy",
            DType::F32,
            vec![2, 3],
            f32s(&[0.0, 0.0, 0.0, 1.0, f32::NAN, 0.0]),
        );
        assert!(
            read_point_array(&nan)
                .unwrap_err()
                .to_string()
                .contains("row 1")
        );
        // float64 rows become float32; one beyond float32's range is as unusable as NaN.
        let f64s = |v: &[f64]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
        let wide = f64s(&[0.5, -2.25, 1e3, 1.0, 2.0, 3.0, 4.0, 5.0, 1e300]);
        let wide = write(&dir, "wide.npy", DType::F64, vec![3, 3], wide);
        let e = read_point_array(&wide).unwrap_err().to_string();
        assert!(e.contains("wide.npy") && e.contains("row 2"), "{e}");
        let ok64 = write(
            &dir,
            "ok64.npy",
            DType::F64,
            vec![1, 3],
            f64s(&[0.5, -2.25, 1e3]),
        );
        assert_eq!(
            read_point_array(&ok64).unwrap(),
            vec![Vec3::new(0.5, -2.25, 1e3)]
        );
    }
}
