//! Label files: the real sample, round trips and every kind of bad input.

use std::io::Write;

use occ3d_core::io::labels::{LabelFile, Layer, load_prediction};
use occ3d_core::io::npy::{DType, NpyArray};
use occ3d_core::io::npz::{NpzReader, npz_bytes};
use occ3d_core::io::{load_label, save_label};
use occ3d_core::{Flavour, GridSpec, OccLabel};

use crate::common::{random_label, real_sample, temp_dir, u8_npz};

#[test]
fn real_sample_counts() {
    let label = load_label(real_sample()).unwrap();
    assert_eq!(label.flavour, Flavour::Nuscenes);
    assert_eq!(label.grid, GridSpec::OCC3D_NUSCENES);
    let hist = label.class_histogram();
    assert_eq!(hist[17], 600_908);
    assert_eq!(label.mask_lidar.count_nonzero(), 56_601);
    assert_eq!(label.mask_camera.count_nonzero(), 43_355);
    // mask_camera is a subset of mask_lidar.
    let outside = label
        .mask_camera
        .as_slice()
        .iter()
        .zip(label.mask_lidar.as_slice())
        .filter(|&(&c, &l)| c == 1 && l == 0)
        .count();
    assert_eq!(outside, 0);
}

#[test]
fn real_sample_round_trips_to_identical_arrays() {
    let dir = temp_dir("roundtrip");
    let label = load_label(real_sample()).unwrap();
    let out = dir.path().join("labels.npz");
    save_label(&out, &label).unwrap();
    let mut original = NpzReader::open(real_sample()).unwrap();
    let mut written = NpzReader::open(&out).unwrap();
    assert_eq!(
        written.keys(),
        vec!["mask_camera", "mask_lidar", "semantics"]
    );
    for key in ["semantics", "mask_lidar", "mask_camera"] {
        let a = original.read(key).unwrap();
        let b = written.read(key).unwrap();
        assert_eq!(a.dtype, b.dtype, "{key}");
        assert_eq!(a.shape, b.shape, "{key}");
        assert!(a.data() == b.data(), "{key} differs after the round trip");
    }
    assert_eq!(load_label(&out).unwrap(), label);
}

#[test]
fn waymo_round_trip_maps_free_23() {
    let dir = temp_dir("waymo");
    let mut label = OccLabel::empty(GridSpec::OCC3D_NUSCENES, Flavour::Waymo);
    label.semantics.set([1, 2, 3], 13);
    label.mask_lidar.set([1, 2, 3], 1);
    label.infov = Some(label.mask_lidar.clone());
    label.ego2global = Some([
        [1.0, 0.0, 0.0, 5.0],
        [0.0, 1.0, 0.0, 6.0],
        [0.0, 0.0, 1.0, 7.0],
        [0.0, 0.0, 0.0, 1.0],
    ]);
    let out = dir.path().join("frame_04.npz");
    save_label(&out, &label).unwrap();
    let mut raw = NpzReader::open(&out).unwrap();
    let stored = raw.read("voxel_label").unwrap();
    assert_eq!(stored.data()[0], 23, "free is stored as 23");
    assert_eq!(load_label(&out).unwrap(), label);
}

#[test]
fn custom_grid_and_go_instances_round_trip() {
    let dir = temp_dir("custom");
    let grid =
        GridSpec::from_range([-10.0, -10.0, -2.0, 10.0, 10.0, 2.0], [0.5, 0.5, 0.5]).unwrap();
    let mut label = OccLabel::empty(grid, Flavour::Nuscenes);
    label.semantics.set([3, 4, 5], 0);
    let mut go = occ3d_core::Dense3::filled(grid.dims, 0u16);
    go.set([3, 4, 5], 1);
    label.go_instances = Some(go);
    let out = dir.path().join("labels.npz");
    save_label(&out, &label).unwrap();
    assert_eq!(load_label(&out).unwrap(), label);
}

#[test]
fn three_file_form_loads() {
    let dir = temp_dir("split");
    let label = random_label(3);
    for (name, a) in [
        ("semantics", &label.semantics),
        ("mask_lidar", &label.mask_lidar),
        ("mask_camera", &label.mask_camera),
    ] {
        let bytes = u8_npz("arr_0", vec![200, 200, 16], a.as_slice().to_vec());
        std::fs::write(dir.path().join(format!("{name}.npz")), bytes).unwrap();
    }
    assert_eq!(load_label(dir.path()).unwrap(), label);
    assert_eq!(load_label(dir.path().join("semantics.npz")).unwrap(), label);
}

fn expect_error(path: &std::path::Path, needles: &[&str]) {
    let e = load_label(path)
        .expect_err("bad input must fail")
        .to_string();
    assert!(
        e.contains(&path.display().to_string()),
        "error names the file: {e}"
    );
    for n in needles {
        assert!(e.contains(n), "error {e:?} should mention {n:?}");
    }
}

#[test]
fn bad_inputs_are_named() {
    let dir = temp_dir("bad");
    let missing = dir.path().join("nope.npz");
    expect_error(&missing, &["No such file"]);

    let real = std::fs::read(real_sample()).unwrap();
    let truncated = dir.path().join("truncated.npz");
    std::fs::write(&truncated, &real[..real.len() / 2]).unwrap();
    expect_error(&truncated, &["truncated or corrupt"]);

    let mut flipped = real.clone();
    // Corrupt deflated payload in the middle of the first entry (CRC or inflate must catch it).
    for b in &mut flipped[200..400] {
        *b ^= 0x5a;
    }
    let corrupt = dir.path().join("corrupt.npz");
    std::fs::write(&corrupt, &flipped).unwrap();
    expect_error(&corrupt, &["corrupt"]);

    let empty = dir.path().join("empty.npz");
    std::fs::write(&empty, b"").unwrap();
    expect_error(&empty, &["empty"]);

    let shape = dir.path().join("shape.npz");
    std::fs::write(
        &shape,
        u8_npz("semantics", vec![200, 3200], vec![17; 640_000]),
    )
    .unwrap();
    expect_error(&shape, &["(200, 3200)", "3 dimensions"]);

    let odd = dir.path().join("odd.npz");
    std::fs::write(&odd, u8_npz("semantics", vec![10, 10, 10], vec![17; 1000])).unwrap();
    let mut f = LabelFile::open(&odd).unwrap();
    let e = f.grid([10, 10, 10]).unwrap_err().to_string();
    assert!(
        e.contains("(10, 10, 10)") && e.contains("grid_range"),
        "{e}"
    );

    let dtype = dir.path().join("dtype.npz");
    let floats = NpyArray::new(DType::F32, vec![200, 200, 16], vec![0; 640_000 * 4]).unwrap();
    std::fs::write(&dtype, npz_bytes(&[("semantics", &floats)]).unwrap()).unwrap();
    expect_error(&dtype, &["float32", "uint8"]);

    let no_masks = dir.path().join("nomask.npz");
    std::fs::write(
        &no_masks,
        u8_npz("semantics", vec![200, 200, 16], vec![17; 640_000]),
    )
    .unwrap();
    expect_error(&no_masks, &["missing array 'mask_lidar'"]);

    let wrong_key = dir.path().join("wrongkey.npz");
    std::fs::write(
        &wrong_key,
        u8_npz("occupancy", vec![200, 200, 16], vec![17; 640_000]),
    )
    .unwrap();
    expect_error(&wrong_key, &["not an Occ3D label file", "occupancy"]);

    let mut sem = vec![17u8; 640_000];
    sem[3200 * 5 + 16 * 7 + 2] = 40;
    let class = dir.path().join("class.npz");
    let label = random_label(1);
    let arrays = [
        (
            "semantics",
            NpyArray::new(DType::U8, vec![200, 200, 16], sem).unwrap(),
        ),
        (
            "mask_lidar",
            NpyArray::new(
                DType::U8,
                vec![200, 200, 16],
                label.mask_lidar.as_slice().to_vec(),
            )
            .unwrap(),
        ),
        (
            "mask_camera",
            NpyArray::new(
                DType::U8,
                vec![200, 200, 16],
                label.mask_camera.as_slice().to_vec(),
            )
            .unwrap(),
        ),
    ];
    let refs: Vec<(&str, &NpyArray)> = arrays.iter().map(|(k, a)| (*k, a)).collect();
    std::fs::write(&class, npz_bytes(&refs).unwrap()).unwrap();
    expect_error(&class, &["class id 40", "[5, 7, 2]", "0..17"]);
}

#[test]
fn fortran_order_is_rejected() {
    let dir = temp_dir("fortran");
    let header = "{'descr': '|u1', 'fortran_order': True, 'shape': (200, 200, 16), }";
    let mut npy = b"\x93NUMPY\x01\x00".to_vec();
    let padded = format!("{header:<117}\n");
    npy.extend_from_slice(&(padded.len() as u16).to_le_bytes());
    npy.extend_from_slice(padded.as_bytes());
    npy.extend(std::iter::repeat_n(17u8, 640_000));
    let path = dir.path().join("fortran.npz");
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
    zip.start_file("semantics.npy", zip::write::SimpleFileOptions::default())
        .unwrap();
    zip.write_all(&npy).unwrap();
    zip.finish().unwrap();
    expect_error(&path, &["Fortran order"]);
}

#[test]
fn waymo_non_finite_pose_is_rejected() {
    let dir = temp_dir("pose");
    let n = 640_000;
    let mut pose = vec![0u8; 16 * 8];
    pose[..8].copy_from_slice(&f64::NAN.to_le_bytes());
    let arrays = [
        (
            "voxel_label",
            NpyArray::new(DType::U8, vec![200, 200, 16], vec![23; n]).unwrap(),
        ),
        (
            "origin_voxel_state",
            NpyArray::new(DType::Bool, vec![200, 200, 16], vec![0; n]).unwrap(),
        ),
        (
            "final_voxel_state",
            NpyArray::new(DType::Bool, vec![200, 200, 16], vec![0; n]).unwrap(),
        ),
        (
            "ego2global",
            NpyArray::new(DType::F64, vec![4, 4], pose).unwrap(),
        ),
    ];
    let refs: Vec<(&str, &NpyArray)> = arrays.iter().map(|(k, a)| (*k, a)).collect();
    let path = dir.path().join("waymo.npz");
    std::fs::write(&path, npz_bytes(&refs).unwrap()).unwrap();
    expect_error(&path, &["ego2global", "non-finite"]);
}

#[test]
fn predictions_accept_every_key_and_integer_dtype() {
    let dir = temp_dir("pred");
    let truth = random_label(9).semantics;
    for key in ["semantics", "arr_0", "pred"] {
        let wide: Vec<u8> = truth
            .as_slice()
            .iter()
            .flat_map(|&v| (v as i64).to_le_bytes())
            .collect();
        let a = NpyArray::new(DType::I64, vec![200, 200, 16], wide).unwrap();
        let path = dir.path().join(format!("{key}.npz"));
        std::fs::write(&path, npz_bytes(&[(key, &a)]).unwrap()).unwrap();
        assert_eq!(
            load_prediction(&path, Flavour::Nuscenes, [200, 200, 16]).unwrap(),
            truth
        );
    }
    let bad = dir.path().join("bad.npz");
    let mut data = truth.as_slice().to_vec();
    data[10] = 18;
    std::fs::write(&bad, u8_npz("semantics", vec![200, 200, 16], data)).unwrap();
    let e = load_prediction(&bad, Flavour::Nuscenes, [200, 200, 16])
        .unwrap_err()
        .to_string();
    assert!(e.contains("class id 18") && e.contains("bad.npz"), "{e}");
    let e = load_prediction(&bad, Flavour::Nuscenes, [100, 100, 16])
        .unwrap_err()
        .to_string();
    assert!(e.contains("(200, 200, 16)"), "{e}");
}

#[test]
fn layers_read_lazily() {
    let mut f = LabelFile::open(real_sample()).unwrap();
    let sem = f.read(Layer::Semantics).unwrap();
    assert_eq!(sem.dims(), [200, 200, 16]);
    assert_eq!(f.read(Layer::MaskCamera).unwrap().count_nonzero(), 43_355);
}

/// Overwrites the uncompressed size every zip header of `zip` records for its entries.
fn claim_uncompressed_size(zip: &mut [u8], size: u32) {
    let mut patched = 0;
    for at in 0..zip.len().saturating_sub(30) {
        let field = match &zip[at..at + 4] {
            [0x50, 0x4b, 0x03, 0x04] => at + 22,
            [0x50, 0x4b, 0x01, 0x02] => at + 24,
            _ => continue,
        };
        zip[field..field + 4].copy_from_slice(&size.to_le_bytes());
        patched += 1;
    }
    assert!(patched >= 2, "found the local and central headers");
}

/// A zip of one deflated entry `semantics.npy` holding `npy`.
fn deflated_npz(npy: &[u8]) -> Vec<u8> {
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    zip.start_file("semantics.npy", options).unwrap();
    zip.write_all(npy).unwrap();
    zip.finish().unwrap().into_inner()
}

fn npy_u8(shape: &str, data_len: usize) -> Vec<u8> {
    let header = format!("{{'descr': '|u1', 'fortran_order': False, 'shape': {shape}, }}");
    let padded = format!("{header:<117}\n");
    let mut npy = b"\x93NUMPY\x01\x00".to_vec();
    npy.extend_from_slice(&(padded.len() as u16).to_le_bytes());
    npy.extend_from_slice(padded.as_bytes());
    npy.resize(npy.len() + data_len, 17);
    npy
}

#[test]
fn lying_and_bomb_archives_fail_fast_without_allocating_what_they_claim() {
    let dir = temp_dir("hostile");
    // Zip headers claiming 4 GB for a 640 kB array.
    let mut lying = deflated_npz(&npy_u8("(200, 200, 16)", 640_000));
    claim_uncompressed_size(&mut lying, 4_000_000_000);
    // A deflate stream of 60 MB whose headers claim the 640 kB its npy header needs.
    let mut bomb = deflated_npz(&npy_u8("(200, 200, 16)", 60_000_000));
    claim_uncompressed_size(&mut bomb, 640_128);
    // An npy header claiming 4 G elements behind a few kB of deflate: beyond deflate's ratio.
    let mut huge = deflated_npz(&npy_u8("(4000000000,)", 1000));
    claim_uncompressed_size(&mut huge, 4_000_000_128);
    let cases = [
        (
            "lying",
            lying,
            &["semantics", "4000000000", "needs 640128"][..],
        ),
        ("bomb", bomb, &["semantics", "corrupt"][..]),
        ("huge", huge, &["semantics", "cannot inflate"][..]),
    ];
    let paths: Vec<_> = cases
        .iter()
        .map(|(name, bytes, _)| {
            let path = dir.path().join(format!("{name}.npz"));
            std::fs::write(&path, bytes).unwrap();
            path
        })
        .collect();
    let start = std::time::Instant::now();
    for ((_, _, needles), path) in cases.iter().zip(&paths) {
        expect_error(path, needles);
    }
    assert!(
        start.elapsed() < std::time::Duration::from_secs(1),
        "hostile archives took {:?}",
        start.elapsed()
    );
}

#[test]
fn images_whose_headers_claim_huge_sizes_fail_at_the_header() {
    let dir = temp_dir("hostile-image");
    // A real 16x16 JPEG whose frame header (SOF0) then claims 60000 x 60000 pixels.
    let img = image::RgbImage::from_pixel(16, 16, image::Rgb([90, 120, 200]));
    let mut jpeg = Vec::new();
    img.write_to(
        &mut std::io::Cursor::new(&mut jpeg),
        image::ImageFormat::Jpeg,
    )
    .unwrap();
    let sof = jpeg.windows(2).position(|w| w == [0xFF, 0xC0]).unwrap();
    jpeg[sof + 5..sof + 7].copy_from_slice(&60000u16.to_be_bytes());
    jpeg[sof + 7..sof + 9].copy_from_slice(&60000u16.to_be_bytes());
    let path = dir.path().join("huge.jpg");
    std::fs::write(&path, &jpeg).unwrap();
    let start = std::time::Instant::now();
    let e = occ3d_core::io::image::decode_image(&path, "camera image")
        .err()
        .unwrap()
        .to_string();
    assert!(start.elapsed() < std::time::Duration::from_secs(1));
    assert!(
        e.contains("huge.jpg") && e.contains("camera image") && e.contains("limit"),
        "{e}"
    );
    // The same file with its true size decodes.
    jpeg[sof + 5..sof + 7].copy_from_slice(&16u16.to_be_bytes());
    jpeg[sof + 7..sof + 9].copy_from_slice(&16u16.to_be_bytes());
    std::fs::write(&path, &jpeg).unwrap();
    let ok = occ3d_core::io::image::decode_image(&path, "camera image").unwrap();
    assert_eq!((ok.width(), ok.height()), (16, 16));
}
