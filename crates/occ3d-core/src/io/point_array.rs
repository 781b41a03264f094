//! Point sets as numpy `.npy` arrays: N x 3 float32 (or float64) rows of x, y, z, as users
//! export LiDAR points and their sensor origins for `visibility`.

use std::fs::File;
use std::io::Read;
use std::path::Path;

use glam::Vec3;
use rayon::prelude::*;

use super::npy::{DType, Header, NpyArray};
use crate::error::{Error, Result};
use crate::par_scan::position_first;

/// Reads an N x 3 float array of finite coordinates. A little-endian float32 file, as numpy
/// writes one, is read in one call straight into the points' memory (on a little-endian host);
/// any other file (float64, big-endian, or one whose size does not match its header) is read
/// whole and converted.
pub fn read_point_array(path: &Path) -> Result<Vec<Vec3>> {
    let io = |e| Error::io(path, e);
    let mut file = File::open(path).map_err(io)?;
    let mut head = Vec::with_capacity(HEAD_BYTES);
    (&mut file)
        .take(HEAD_BYTES as u64)
        .read_to_end(&mut head)
        .map_err(io)?;
    let file_len = file.metadata().map_err(io)?.len();
    let Some(header) = Header::parse(&head)
        .ok()
        .flatten()
        .filter(|h| holds_float32_rows(h, file_len))
    else {
        file.read_to_end(&mut head).map_err(io)?;
        return parse_point_array(path, head);
    };
    let mut points: Vec<Vec3> = bytemuck::zeroed_vec(header.shape[0]);
    let dest: &mut [u8] = bytemuck::cast_slice_mut(&mut points);
    let start = &head[header.data_offset.min(head.len())..];
    let already = start.len().min(dest.len());
    dest[..already].copy_from_slice(&start[..already]);
    file.read_exact(&mut dest[already..]).map_err(io)?;
    check_finite(path, points)
}

/// Bytes read first: the header of any file numpy writes, and the start of its data.
const HEAD_BYTES: usize = 1 << 16;

/// Whether `h` is a little-endian float32 N x 3 array, on a little-endian host, whose file is
/// exactly as long as the header says: its data bytes are the points' memory.
fn holds_float32_rows(h: &Header, file_len: u64) -> bool {
    matches!(h.shape[..], [_, 3])
        && h.dtype == DType::F32
        && !h.big_endian
        && cfg!(target_endian = "little")
        && h.file_len() as u64 == file_len
}

/// The float32 N x 3 `.npy` array of `points`, as [`read_point_array`] reads it back.
pub fn point_array_npy(points: &[Vec3]) -> NpyArray {
    let bytes = points
        .iter()
        .flat_map(|p| p.to_array())
        .flat_map(f32::to_le_bytes)
        .collect();
    NpyArray::new(DType::F32, vec![points.len(), 3], bytes).expect("3 floats a row")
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
    check_finite(path, points)
}

fn check_finite(path: &Path, points: Vec<Vec3>) -> Result<Vec<Vec3>> {
    if let Some(i) = position_first(&points, |v| !v.is_finite()) {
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

    #[test]
    fn large_float32_files_read_in_one_call_match_the_parsed_bytes_and_lying_sizes_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        // 30,000 rows: the data runs far beyond the first read of the header.
        let rows: Vec<f32> = (0..90_000).map(|i| (i as f32) * 0.25 - 7.0).collect();
        let bytes: Vec<u8> = rows.iter().flat_map(|x| x.to_le_bytes()).collect();
        let big = write(&dir, "big.npy", DType::F32, vec![30_000, 3], bytes.clone());
        let want: Vec<Vec3> = rows.chunks(3).map(Vec3::from_slice).collect();
        assert_eq!(read_point_array(&big).unwrap(), want);
        assert_eq!(
            parse_point_array(&big, std::fs::read(&big).unwrap()).unwrap(),
            want
        );
        // A NaN in the last row, read by the one-call path.
        let mut late = bytes.clone();
        late[bytes.len() - 4..].copy_from_slice(&f32::NAN.to_le_bytes());
        let late = write(&dir, "late.npy", DType::F32, vec![30_000, 3], late);
        let e = read_point_array(&late).unwrap_err().to_string();
        assert!(e.contains("late.npy") && e.contains("row 29999"), "{e}");
        // A file cut short, or with bytes after its data, is refused with its sizes.
        let whole = std::fs::read(&big).unwrap();
        for (name, len) in [
            ("short.npy", whole.len() - 5),
            ("long.npy", whole.len() + 7),
        ] {
            let mut lying = whole.clone();
            lying.resize(len, 0);
            let p = dir.path().join(name);
            std::fs::write(&p, lying).unwrap();
            let e = read_point_array(&p).unwrap_err().to_string();
            assert!(e.contains(name) && e.contains("360000 data bytes"), "{e}");
        }
    }
}
