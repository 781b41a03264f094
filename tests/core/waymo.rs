//! The Waymo Open Dataset reader on the real frame of `../shared/reference/waymo-real/` (five
//! camera JPEGs, calibrations, pose, 75 laser labels), checked field by field against a decoder
//! of the protocol buffer wire format written separately in Python (`tests/python/
//! waymo_frame.py`); the segment description; and damaged records named by file and record.

use std::path::Path;

use serde_json::{Value, json};

use occ3d_core::datasets::waymo::proto::{Frame, Transform};
use occ3d_core::datasets::waymo::segment::WaymoSegment;
use occ3d_core::datasets::waymo::tfrecord::{encode_records, index_records, read_record};

use crate::common::{run_python, shared, studio, temp_dir};

const FRAME: &str = "reference/waymo-real/pvps_data_one_frame.tfrecord";

fn transform(t: &Option<Transform>) -> Value {
    t.as_ref().map_or(Value::Null, |t| json!(t.transform))
}

/// The fields the Python decoder prints, from our reader.
fn as_json(frame: &Frame) -> Value {
    let context = frame.context.as_ref().expect("a context");
    json!({
        "context": context.name,
        "timestamp_micros": frame.timestamp_micros,
        "pose": transform(&frame.pose),
        "cameras": context.camera_calibrations.iter().map(|c| json!({
            "name": c.name,
            "intrinsic": c.intrinsic,
            "extrinsic": transform(&c.extrinsic),
            "width": c.width,
            "height": c.height,
            "rolling_shutter_direction": c.rolling_shutter_direction,
        })).collect::<Vec<_>>(),
        "lasers": context.laser_calibrations.iter().map(|c| json!({
            "name": c.name,
            "beam_inclinations": c.beam_inclinations.len(),
            "beam_inclination_min": c.beam_inclination_min,
            "beam_inclination_max": c.beam_inclination_max,
            "extrinsic": transform(&c.extrinsic),
        })).collect::<Vec<_>>(),
        "images": frame.images.iter().map(|im| {
            let jpeg = im.image.clone().unwrap_or_default();
            json!({
                "name": im.name,
                "jpeg_bytes": jpeg.len(),
                "jpeg_sum": jpeg.iter().map(|&b| b as u64).sum::<u64>() % (1 << 32),
                "jpeg_ends": format!("{}{}", hex(&jpeg[..8]), hex(&jpeg[jpeg.len() - 8..])),
                "pose": transform(&im.pose),
                "pose_timestamp": im.pose_timestamp,
                "shutter": im.shutter,
                "camera_trigger_time": im.camera_trigger_time,
                "camera_readout_done_time": im.camera_readout_done_time,
            })
        }).collect::<Vec<_>>(),
        "laser_labels": frame.laser_labels.iter().map(|l| {
            let b = l.r#box.clone().unwrap_or_default();
            json!({
                "id": l.id,
                "type": l.r#type,
                "box": [b.center_x, b.center_y, b.center_z, b.width, b.length, b.height, b.heading],
                "speed_x": l.metadata.as_ref().and_then(|m| m.speed_x),
                "num_lidar_points_in_box": l.num_lidar_points_in_box,
            })
        }).collect::<Vec<_>>(),
        "lasers_with_returns": frame.lasers.iter().filter(|l| l.ri_return1.is_some()).count(),
    })
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

#[test]
fn the_real_frame_reads_as_the_independent_wire_decoder_reads_it() {
    let Some(path) = shared(FRAME) else { return };
    let segment = WaymoSegment::open(&path).unwrap();
    assert_eq!(segment.len(), 1);
    let frame = segment.frame(0).unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/waymo_frame.py");
    let theirs: Value =
        serde_json::from_str(&run_python([script.as_os_str(), path.as_os_str()])).unwrap();
    let ours = as_json(&frame);
    for key in theirs.as_object().unwrap().keys() {
        assert_eq!(ours[key], theirs[key], "{key} differs");
    }
    assert_eq!(ours, theirs);
    // What the README of the file promises, and JPEGs of the calibrated sizes.
    let context = frame.context.as_ref().unwrap();
    assert_eq!(
        context.name.as_deref(),
        Some("1024360143612057520_3580_000_3600_000")
    );
    assert_eq!(frame.timestamp_micros, Some(1553735853462203));
    assert_eq!((frame.images.len(), frame.laser_labels.len()), (5, 75));
    assert_eq!(
        (
            context.camera_calibrations.len(),
            context.laser_calibrations.len()
        ),
        (5, 5)
    );
    for image in &frame.images {
        let cal = context
            .camera_calibrations
            .iter()
            .find(|c| c.name == image.name)
            .unwrap();
        let jpeg = image::load_from_memory(image.image.as_ref().unwrap()).unwrap();
        assert_eq!(
            [jpeg.width() as i32, jpeg.height() as i32],
            [cal.width.unwrap(), cal.height.unwrap()]
        );
    }
}

#[test]
fn the_segment_description_counts_cameras_lidars_and_boxes() {
    let Some(path) = shared(FRAME) else { return };
    let out = studio(&["scene", path.to_str().unwrap(), "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(s["frames"], 1);
    let cams: Vec<(String, Value)> = s["cameras"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            (
                c["name"].as_str().unwrap().to_string(),
                c["resolution"].clone(),
            )
        })
        .collect();
    assert_eq!(cams.len(), 5);
    for (name, res) in &cams {
        let want = if name.starts_with("SIDE") {
            json!([1920, 886])
        } else {
            json!([1920, 1280])
        };
        assert_eq!(res, &want, "{name}");
    }
    assert_eq!(
        s["boxes"],
        json!({"CYCLIST": 1, "PEDESTRIAN": 12, "SIGN": 25, "VEHICLE": 37})
    );
    let top = s["lidars"]
        .as_array()
        .unwrap()
        .iter()
        .find(|l| l["name"] == "TOP")
        .unwrap();
    assert_eq!(top["beam_inclinations"], 64);
    assert_eq!(
        top["frames_with_return1"], 0,
        "the test frame's range images are stripped"
    );
}

#[test]
fn damaged_records_are_named_and_the_other_frames_still_read() {
    let Some(path) = shared(FRAME) else { return };
    let bytes = std::fs::read(&path).unwrap();
    let mut file = std::io::Cursor::new(&bytes);
    let spans = index_records(&path, &mut file).unwrap();
    let record = read_record(&path, &mut file, 0, spans[0]).unwrap();
    let dir = temp_dir("waymo-damage");
    // Three frames: the real one, one with a flipped byte, one that is no Frame at all.
    let mut three = encode_records([record.as_slice(), record.as_slice(), &[0xff; 64][..]]);
    let second = 12 + record.len() + 4 + 12 + 1000;
    three[second] ^= 0x55;
    let damaged = dir.path().join("damaged.tfrecord");
    std::fs::write(&damaged, &three).unwrap();
    let out = studio(&["scene", damaged.to_str().unwrap(), "--json"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("damaged.tfrecord") && err.contains("record 1") && err.contains("data CRC"),
        "{err}"
    );
    assert!(
        err.contains("record 2") && err.contains("not a Frame"),
        "{err}"
    );
    let s: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(s["frames"], 1, "the intact frame is still described");
    // A folder of segments: each described, the damaged one's failures reported.
    std::fs::write(dir.path().join("intact.tfrecord"), &bytes).unwrap();
    let out = studio(&["scene", dir.path().to_str().unwrap(), "--json"]);
    assert_eq!(out.status.code(), Some(2));
    let all: Value = serde_json::from_slice(&out.stdout).unwrap();
    let frames: Vec<u64> = all
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["frames"].as_u64().unwrap())
        .collect();
    assert_eq!(frames, [1, 1], "damaged.tfrecord then intact.tfrecord");
    // A truncated segment fails at open, naming the record.
    let cut = dir.path().join("cut.tfrecord");
    std::fs::write(&cut, &bytes[..bytes.len() - 100]).unwrap();
    let out = studio(&["scene", cut.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.lines().count() == 1
            && err.contains("cut.tfrecord")
            && err.contains("record 0")
            && err.contains("truncated"),
        "{err}"
    );
}

#[test]
fn range_image_points_match_an_independent_numpy_reconstruction() {
    use glam::{DMat4, DQuat, DVec3};
    use occ3d_core::datasets::waymo::proto::{LaserCalibration, RangeImage};
    use occ3d_core::datasets::waymo::range_image::{
        decode_matrix, encode_matrix, range_image_returns,
    };
    use occ3d_core::rng::Rng;
    let (h, w) = (8usize, 24usize);
    let mut r = Rng::new(11);
    let mut image = vec![0f32; h * w * 4];
    for px in image.chunks_mut(4) {
        px[0] = if r.f64() < 0.2 {
            -1.0
        } else {
            r.range(2.0, 70.0) as f32
        };
        px[1] = r.f64() as f32;
        px[3] = f32::from(r.f64() < 0.1);
    }
    let mut poses = vec![0f32; h * w * 6];
    for (i, p) in poses.chunks_mut(6).enumerate() {
        let t = i as f64 / (h * w) as f64;
        p.copy_from_slice(
            &[
                0.01 * t,
                -0.02 * t,
                0.3 + 0.05 * t,
                100.0 + 2.0 * t,
                -50.0 + t,
                3.0,
            ]
            .map(|v| v as f32),
        );
    }
    let extrinsic =
        DMat4::from_rotation_translation(DQuat::from_rotation_z(0.7), DVec3::new(1.4, -0.1, 2.1));
    let frame_pose = DMat4::from_rotation_translation(
        DQuat::from_rotation_z(0.31),
        DVec3::new(100.5, -49.7, 3.0),
    );
    let row_major = |m: DMat4| m.transpose().to_cols_array().to_vec();
    let inclinations: Vec<f64> = (0..h).map(|k| -0.3 + 0.05 * k as f64).collect();
    let calibration = LaserCalibration {
        name: Some(1),
        beam_inclinations: inclinations.clone(),
        beam_inclination_min: None,
        beam_inclination_max: None,
        extrinsic: Some(occ3d_core::datasets::waymo::proto::Transform {
            transform: row_major(extrinsic),
        }),
    };
    let (ri_bytes, pose_bytes) = (
        encode_matrix([h, w, 4], &image),
        encode_matrix([h, w, 6], &poses),
    );
    let ri = RangeImage {
        range_image_compressed: Some(ri_bytes.clone().into()),
        ..RangeImage::default()
    };
    let pose_matrix = decode_matrix(&pose_bytes, 6, "poses").unwrap();
    let ours = range_image_returns(&calibration, &ri, Some((&pose_matrix, frame_pose))).unwrap();
    let dir = temp_dir("waymo-range-image");
    let spec = dir.path().join("spec.json");
    std::fs::write(
        &spec,
        json!({
            "range_image": hex(&ri_bytes),
            "pixel_pose": hex(&pose_bytes),
            "extrinsic": row_major(extrinsic),
            "frame_pose": row_major(frame_pose),
            "beam_inclinations": inclinations,
        })
        .to_string(),
    )
    .unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/waymo_range_image.py");
    let theirs: Value =
        serde_json::from_str(&run_python([script.as_os_str(), spec.as_os_str()])).unwrap();
    let pixels: Vec<(u32, u32)> = theirs["pixels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p[0].as_u64().unwrap() as u32, p[1].as_u64().unwrap() as u32))
        .collect();
    assert_eq!(ours.pixels, pixels);
    assert!(ours.points.len() > 100);
    for (i, p) in ours.points.iter().enumerate() {
        let q = &theirs["points"][i];
        let q = DVec3::new(
            q[0].as_f64().unwrap(),
            q[1].as_f64().unwrap(),
            q[2].as_f64().unwrap(),
        );
        assert!(
            (*p - q).length() < 1e-6,
            "pixel {:?}: {p} vs {q}",
            ours.pixels[i]
        );
        assert_eq!(
            ours.in_no_label_zone[i],
            theirs["nlz"][i].as_bool().unwrap()
        );
    }
}

/// A short synthetic segment (seed 3, 6 frames) with the sensor moving during each sweep, so
/// that the per-pixel poses matter; written once per test run under the target's temporary
/// folder. Returns the output folder and the segment file.
pub(crate) fn synthetic_segment() -> &'static (std::path::PathBuf, std::path::PathBuf) {
    static SEGMENT: std::sync::OnceLock<(std::path::PathBuf, std::path::PathBuf)> =
        std::sync::OnceLock::new();
    SEGMENT.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("waymo-synth-seed3");
        let _ = std::fs::remove_dir_all(&dir);
        let out = studio(&[
            "synth",
            "--format",
            "waymo",
            "--seed",
            "3",
            "--seconds",
            "0.5",
            "--size",
            "240x160",
            "--truth-window",
            "1",
            "--lidar-motion",
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let segment = dir.join("segment-synth-0003_with_camera_labels.tfrecord");
        (dir, segment)
    })
}

/// `label` is an Occ3D-Waymo label on the 0.4 m grid whose `ego2global` is `frame`'s pose.
pub(crate) fn assert_posed_coarse_waymo_label(label: &occ3d_core::label::OccLabel, frame: &Frame) {
    assert_eq!(label.flavour, occ3d_core::label::Flavour::Waymo);
    assert_eq!(label.grid, occ3d_core::grid::GridSpec::OCC3D_WAYMO_COARSE);
    let pose = &frame.pose.as_ref().unwrap().transform;
    let stored: Vec<f64> = label
        .ego2global
        .unwrap()
        .iter()
        .flatten()
        .copied()
        .collect();
    assert!(pose.iter().zip(&stored).all(|(a, b)| (a - b).abs() < 1e-9));
}

fn simulated_points(truth: &Path, frame: &Frame) -> Vec<[f32; 3]> {
    let timestamp = frame.timestamp_micros.unwrap();
    let npy = occ3d_core::io::npy::NpyArray::parse(
        std::fs::read(truth.join(format!("{timestamp}/points.npy"))).unwrap(),
    )
    .unwrap();
    assert_eq!(npy.shape[1], 3);
    npy.data()
        .chunks_exact(12)
        .map(|c| {
            std::array::from_fn(|k| f32::from_le_bytes(c[k * 4..k * 4 + 4].try_into().unwrap()))
        })
        .collect()
}

#[test]
fn a_synthetic_segment_reads_back_in_python_as_the_simulated_points() {
    use occ3d_core::datasets::waymo::range_image::{
        decode_int_matrix, decode_matrix, range_image_returns,
    };
    let (dir, path) = synthetic_segment();
    let truth = dir.join("truth/synth-0003");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/waymo_segment_points.py");
    let theirs: Vec<Value> = run_python([script.as_os_str(), path.as_os_str(), truth.as_os_str()])
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let segment = WaymoSegment::open(path).unwrap();
    let seq = occ3d_core::datasets::waymo::sequence::read_segment(path).unwrap();
    assert_eq!((segment.len(), theirs.len()), (6, 6));
    for (i, t) in theirs.iter().enumerate() {
        // Python: the range image's returns, reconstructed with the pixel poses, are the
        // simulated points to f32 precision of ranges and global poses.
        let frame = segment.frame(i).unwrap();
        let simulated = simulated_points(&truth, &frame);
        assert!(
            simulated.len() > 100_000,
            "frame {i}: {} points",
            simulated.len()
        );
        assert_eq!(
            t["points"].as_u64(),
            Some(simulated.len() as u64),
            "frame {i}"
        );
        let err = t["max_error"].as_f64().unwrap();
        assert!(err < 1e-3, "frame {i}: Python points off by {err} m");
        // The sequence reader: every LiDAR's points, each with its LiDAR's origin.
        let sweep = &seq.sweeps[i];
        let loaded = sweep.load_sweep_points(true).unwrap();
        assert_eq!(loaded.points.len(), simulated.len(), "frame {i}");
        let worst = loaded
            .points
            .iter()
            .zip(&simulated)
            .map(|(p, s)| {
                let ego = sweep
                    .sensor_to_ego
                    .transform_point(glam::Vec3::from(p.xyz).as_dvec3());
                (ego - glam::Vec3::from(*s).as_dvec3()).abs().max_element()
            })
            .fold(0.0, f64::max);
        assert!(worst < 1e-3, "frame {i}: sequence points off by {worst} m");
        let top = t["top_points"].as_u64().unwrap() as usize;
        let short_range = simulated.len() - top;
        assert!(
            short_range > 10_000,
            "frame {i}: {short_range} short-range points"
        );
        assert_eq!(loaded.sensors.len(), simulated.len());
        assert!(loaded.sensors[..top].iter().all(|&s| s == 0));
        let calibrations = &frame.context.as_ref().unwrap().laser_calibrations;
        for (k, name) in [(1, 2), (2, 3), (3, 4), (4, 5)] {
            assert!(
                loaded.sensors[top..].contains(&k),
                "frame {i}: no points of LiDAR {name}"
            );
            let mount = calibrations.iter().find(|c| c.name == Some(name)).unwrap();
            let t = &mount.extrinsic.as_ref().unwrap().transform;
            let want = glam::DVec3::new(t[3], t[7], t[11]);
            let got = sweep
                .sensor_to_ego
                .transform_point(loaded.origins[k as usize]);
            assert!((got - want).length() < 1e-9, "LiDAR {name} at {got:?}");
        }
        // Our reader: the same points.
        let context = frame.context.as_ref().unwrap();
        let laser = &frame.lasers[0];
        let ri = laser.ri_return1.as_ref().unwrap();
        let poses =
            decode_matrix(ri.range_image_pose_compressed.as_ref().unwrap(), 6, "pose").unwrap();
        let frame_pose = occ3d_core::datasets::waymo::range_image::transform_matrix(
            frame.pose.as_ref().unwrap(),
            "pose",
        )
        .unwrap();
        let ours = range_image_returns(
            &context.laser_calibrations[0],
            ri,
            Some((&poses, frame_pose)),
        )
        .unwrap();
        assert_eq!(ours.points.len(), top);
        let worst = ours
            .points
            .iter()
            .zip(&simulated[..top])
            .map(|(a, b)| (*a - glam::Vec3::from(*b).as_dvec3()).abs().max_element())
            .fold(0.0, f64::max);
        assert!(worst < 1e-3, "frame {i}: our points off by {worst} m");
        // 3D segmentation on the 2 Hz frames (0 and 5), the same histogram both ways.
        let labelled = ri.segmentation_label_compressed.as_ref();
        assert_eq!(labelled.is_some(), i % 5 == 0, "frame {i}");
        assert_eq!(t["segmentation"].is_null(), labelled.is_none());
        if let Some(bytes) = labelled {
            let seg = decode_int_matrix(bytes, 2, "segmentation").unwrap();
            let mut hist = vec![0u64; 23];
            for (r, c) in &ours.pixels {
                let px = (*r as usize * seg.dims[1] + *c as usize) * 2;
                hist[seg.data[px + 1] as usize] += 1;
            }
            assert_eq!(json!(hist), t["segmentation"]);
            // Road, buildings, cars and pedestrians are all there.
            for kind in [18, 14, 1, 7] {
                assert!(hist[kind] > 0, "no returns of type {kind}");
            }
        }
    }
    // The whole first frame decodes in Python as our reader decodes it: context, calibrations,
    // pose, five JPEGs, boxes.
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/waymo_frame.py");
    let theirs: Value =
        serde_json::from_str(&run_python([script.as_os_str(), path.as_os_str()])).unwrap();
    let frame = segment.frame(0).unwrap();
    assert_eq!(as_json(&frame), theirs);
    assert_eq!(frame.images.len(), 5);
    assert!(frame.laser_labels.len() > 10);
}

#[test]
fn the_synthetic_truth_is_an_occ3d_waymo_label_posed_as_its_frame() {
    let (dir, path) = synthetic_segment();
    let segment = WaymoSegment::open(path).unwrap();
    let frame = segment.frame(3).unwrap();
    let timestamp = frame.timestamp_micros.unwrap();
    let label =
        occ3d_core::io::load_label(dir.join(format!("truth/synth-0003/{timestamp}/labels.npz")))
            .unwrap();
    assert_posed_coarse_waymo_label(&label, &frame);
    let infov = label.infov.as_ref().unwrap();
    // The five cameras look forward and sideways: ahead of the car is in view, behind is not.
    let grid = label.grid;
    let at = |x: f64, y: f64| infov.get(grid.voxel_of(glam::DVec3::new(x, y, 1.0)).unwrap());
    assert_eq!((at(30.0, 0.0), at(0.5, 30.0), at(-30.0, 0.0)), (1, 1, 0));
    // Camera-observed voxels are LiDAR-observed, and but for the voxels a pixel ray clips at
    // the edge of an image, in view.
    let (mut observed, mut outside) = (0, 0);
    for ((&c, &l), &v) in label
        .mask_camera
        .as_slice()
        .iter()
        .zip(label.mask_lidar.as_slice())
        .zip(infov.as_slice())
    {
        assert!(c <= l);
        observed += c as usize;
        outside += usize::from(c > v);
    }
    assert!(
        outside * 20 < observed,
        "{outside} of {observed} camera-observed voxels out of view"
    );
    let hist = label.class_histogram();
    for class in ["vehicle", "building", "road", "walkable", "pedestrian"] {
        let id = label.taxonomy().id_of(class).unwrap();
        assert!(hist[id as usize] > 0, "no {class} voxels");
    }
}

#[test]
fn second_returns_are_read_with_the_top_lidars_labels_and_the_others_unlabelled() {
    use occ3d_core::scene::NO_POINT_LABEL;
    use prost::Message;
    let (_, path) = synthetic_segment();
    let seq = occ3d_core::datasets::waymo::sequence::read_segment(path).unwrap();
    let before = seq.sweeps[0].load_sweep_points(true).unwrap();
    // Frame 0 (labelled) gets second returns: the TOP LiDAR's and the FRONT one's, copies of
    // their first returns, as a range image of second returns is laid out.
    let mut raw = std::fs::File::open(path).unwrap();
    let spans = index_records(path, &mut raw).unwrap();
    let mut frame =
        Frame::decode(read_record(path, &mut raw, 0, spans[0]).unwrap().as_slice()).unwrap();
    for laser in &mut frame.lasers {
        if matches!(laser.name, Some(1) | Some(2)) {
            laser.ri_return2 = laser.ri_return1.clone();
        }
    }
    let dir = temp_dir("waymo-second-returns");
    let file = dir
        .path()
        .join("segment-second_with_camera_labels.tfrecord");
    let record = frame.encode_to_vec();
    std::fs::write(&file, encode_records([record.as_slice()])).unwrap();
    let seq = occ3d_core::datasets::waymo::sequence::read_segment(&file).unwrap();
    assert!(seq.notes.is_empty(), "{:?}", seq.notes);
    let after = seq.sweeps[0].load_sweep_points(true).unwrap();
    let count = |sensor: u8| before.sensors.iter().filter(|&&s| s == sensor).count();
    let (top, front) = (count(0), count(1));
    assert_eq!(after.points.len(), before.points.len() + top + front);
    // Order: TOP first and second returns, then each short-range LiDAR's.
    assert_eq!(after.points[..top], before.points[..top]);
    assert_eq!(after.points[top..2 * top], before.points[..top]);
    let (labels_before, labels_after) = (before.labels.unwrap(), after.labels.unwrap());
    assert_eq!(labels_after[top..2 * top], labels_before[..top]);
    assert!(labels_before[..top].iter().all(|&l| l != NO_POINT_LABEL));
    assert!(labels_after[2 * top..].iter().all(|&l| l == NO_POINT_LABEL));
    assert!(after.sensors[..2 * top].iter().all(|&s| s == 0));
    assert!(
        after.sensors[2 * top..2 * top + 2 * front]
            .iter()
            .all(|&s| s == 1)
    );
}

#[test]
fn split_other_lidars_off_keeps_the_top_lidars_points_only() {
    use occ3d_core::pipeline::config::SplitConfig;
    use occ3d_core::pipeline::split::split_sequence;
    let (_, path) = synthetic_segment();
    let mut seq = occ3d_core::datasets::waymo::sequence::read_segment(path).unwrap();
    seq.sweeps.truncate(1);
    seq.keyframes.truncate(1);
    let count = |config: &SplitConfig| {
        let split = split_sequence(&seq, config).unwrap();
        let sweep = split.sweeps[0].as_ref().unwrap();
        (
            sweep.static_points.len() + sweep.dynamic.len(),
            sweep.static_sensors.clone(),
        )
    };
    let all = SplitConfig::default();
    let top_only = SplitConfig {
        other_lidars: false,
        ..all
    };
    let (n_all, sensors_all) = count(&all);
    let (n_top, sensors_top) = count(&top_only);
    assert!(sensors_top.is_empty(), "every point is the TOP LiDAR's");
    assert!(sensors_all.iter().any(|&s| s != 0));
    // The difference is the short-range points outside the ego box.
    let sweep = &seq.sweeps[0];
    let loaded = sweep.load_sweep_points(true).unwrap();
    let (lo, hi) = (
        glam::DVec3::from(all.ego_box_min),
        glam::DVec3::from(all.ego_box_max),
    );
    let short_outside = loaded
        .points
        .iter()
        .zip(&loaded.sensors)
        .filter(|(p, s)| {
            let e = sweep
                .sensor_to_ego
                .transform_point(glam::Vec3::from(p.xyz).as_dvec3());
            **s != 0 && !(e.cmpge(lo).all() && e.cmple(hi).all())
        })
        .count();
    assert!(short_outside > 10_000);
    assert_eq!(n_all, n_top + short_outside);
}
