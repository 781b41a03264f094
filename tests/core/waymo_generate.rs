//! `generate` on Waymo segments: a synthetic segment (seed 3, which no default was tuned on)
//! gives Occ3D-Waymo labels close to its exact truth, posed as their frames and with the field
//! of view; `check`, `eval` and `render` take the output; a damaged record is named and the other
//! frames still labelled; the real frame, whose range images are empty, fails in one line.

use std::path::Path;

use occ3d_core::datasets::waymo::segment::WaymoSegment;
use occ3d_core::datasets::waymo::tfrecord::index_records;
use occ3d_core::io::load_label;

use crate::common::{shared, studio, studio_ok, temp_dir};
use crate::flow_labels::FlowAgreement;
use crate::waymo::{assert_posed_coarse_waymo_label, synthetic_segment};

fn miou_of(eval_output: &str) -> f64 {
    let line = eval_output
        .lines()
        .find(|l| l.contains("mIoU of"))
        .expect("an mIoU line");
    line.rsplit(' ').next().unwrap().parse().unwrap()
}

/// The labels `generate` writes for [`synthetic_segment`], once per test run.
pub(crate) fn generated_root() -> &'static std::path::PathBuf {
    static ROOT: std::sync::OnceLock<std::path::PathBuf> = std::sync::OnceLock::new();
    ROOT.get_or_init(|| {
        let (_, segment) = synthetic_segment();
        let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("waymo-generated-seed3");
        let _ = std::fs::remove_dir_all(&out);
        studio_ok(&[
            "generate",
            segment.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--flow",
        ]);
        out
    })
}

#[test]
fn waymo_flow_labels_are_the_exact_motion_of_the_objects() {
    let (dir, segment) = synthetic_segment();
    let out = generated_root();
    let frames = WaymoSegment::open(segment).unwrap();
    let mut agreement = FlowAgreement::default();
    for i in 0..frames.len() {
        let token = frames
            .frame(i)
            .unwrap()
            .timestamp_micros
            .unwrap()
            .to_string();
        let label = load_label(out.join("gts/synth-0003").join(&token).join("labels.npz")).unwrap();
        let truth =
            load_label(dir.join("truth/synth-0003").join(&token).join("labels.npz")).unwrap();
        agreement.add(&label, &truth);
    }
    // The boxes went through the record's floats: a few voxel centres sit on a grown edge.
    assert!(agreement.moving > 1000, "{agreement:?}");
    assert!(agreement.on_edge * 500 < agreement.moving, "{agreement:?}");
}

#[test]
fn generated_waymo_labels_come_close_to_the_exact_truth() {
    let (dir, segment) = synthetic_segment();
    let out = generated_root();
    let frames = WaymoSegment::open(segment).unwrap();
    for i in 0..frames.len() {
        let frame = frames.frame(i).unwrap();
        let token = frame.timestamp_micros.unwrap().to_string();
        let label = load_label(out.join("gts/synth-0003").join(&token).join("labels.npz")).unwrap();
        assert_posed_coarse_waymo_label(&label, &frame);
        // The same field of view as the truth's: both project voxel centres into the cameras.
        let truth =
            load_label(dir.join("truth/synth-0003").join(&token).join("labels.npz")).unwrap();
        assert_eq!(label.infov, truth.infov, "frame {i}");
    }
    // The official Waymo metric (infov AND camera mask) against the exact truth.
    let truth = dir.join("truth");
    let gts = out.join("gts");
    let text = studio_ok(&[
        "eval",
        "--gt",
        truth.to_str().unwrap(),
        "--pred",
        gts.to_str().unwrap(),
    ]);
    let miou = miou_of(&text);
    assert!(text.contains("of 6 samples"), "{text}");
    assert!(miou >= 70.0, "mIoU {miou} against the exact truth:\n{text}");
    // check finds the source segment from generation.json and scores against the truth.
    let report = studio_ok(&["check", out.to_str().unwrap()]);
    assert!(
        report.contains("against truth") && report.contains("road"),
        "{report}"
    );
    let render_dir = temp_dir("waymo-render");
    let png = render_dir.path().join("frame.png");
    let first = out
        .join("gts/synth-0003")
        .join(
            frames
                .frame(0)
                .unwrap()
                .timestamp_micros
                .unwrap()
                .to_string(),
        )
        .join("labels.npz");
    studio_ok(&[
        "render",
        first.to_str().unwrap(),
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(image::open(&png).unwrap().width() > 100);
}

#[test]
fn a_damaged_record_is_named_and_the_other_frames_are_generated() {
    let (_, segment) = synthetic_segment();
    let dir = temp_dir("waymo-damaged");
    let mut bytes = std::fs::read(segment).unwrap();
    let spans = index_records(segment, &mut std::io::Cursor::new(&bytes)).unwrap();
    // Flip a byte inside record 2's payload: its CRC no longer matches.
    let middle = (spans[2].offset + spans[2].len / 2) as usize;
    bytes[middle] ^= 0x5a;
    let damaged = dir
        .path()
        .join("segment-damaged_with_camera_labels.tfrecord");
    std::fs::write(&damaged, &bytes).unwrap();
    let out = dir.path().join("out");
    let run = studio(&[
        "generate",
        damaged.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{err}");
    let note = err
        .lines()
        .find(|l| l.contains("record 2"))
        .unwrap_or_else(|| panic!("no line names record 2:\n{err}"));
    assert!(note.contains("damaged") && note.contains("CRC"), "{note}");
    let written = std::fs::read_dir(out.join("gts/damaged")).unwrap().count();
    assert_eq!(written, 5);
}

#[test]
fn the_real_frame_without_returns_fails_in_one_line_naming_it() {
    let Some(path) = shared("reference/waymo-real/pvps_data_one_frame.tfrecord") else {
        return;
    };
    let dir = temp_dir("waymo-real-generate");
    let run = studio(&[
        "generate",
        path.to_str().unwrap(),
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert_eq!(run.status.code(), Some(2));
    let err = String::from_utf8_lossy(&run.stderr);
    let line = err
        .lines()
        .find(|l| l.contains("1553735853462203"))
        .unwrap_or_else(|| panic!("the frame is not named:\n{err}"));
    assert!(line.contains("empty frame"), "{line}");
    assert!(!Path::new(&dir.path().join("gts/pvps_data_one_frame/1553735853462203")).exists());
}

#[test]
fn a_missing_camera_calibration_and_a_corrupt_range_image_are_named_by_record_and_field() {
    use occ3d_core::datasets::waymo::proto::Frame;
    use occ3d_core::datasets::waymo::tfrecord::{encode_records, read_record};
    use prost::Message;
    let (_, segment) = synthetic_segment();
    let file = WaymoSegment::open(segment).unwrap();
    let mut records: Vec<Vec<u8>> = Vec::new();
    let mut raw = std::fs::File::open(segment).unwrap();
    let spans = index_records(segment, &mut raw).unwrap();
    for (i, span) in spans.iter().enumerate() {
        let mut frame =
            Frame::decode(read_record(segment, &mut raw, i, *span).unwrap().as_slice()).unwrap();
        match i {
            // Frame 1 loses the FRONT camera's calibration (name 1).
            1 => frame
                .context
                .as_mut()
                .unwrap()
                .camera_calibrations
                .retain(|c| c.name != Some(1)),
            // Frame 3's range image is not zlib data.
            3 => {
                frame.lasers[0]
                    .ri_return1
                    .as_mut()
                    .unwrap()
                    .range_image_compressed = Some(vec![7u8; 64].into())
            }
            _ => {}
        }
        records.push(frame.encode_to_vec());
    }
    assert_eq!(records.len(), file.len());
    let dir = temp_dir("waymo-bad-fields");
    let bad = dir.path().join("segment-bad_with_camera_labels.tfrecord");
    std::fs::write(&bad, encode_records(records.iter().map(Vec::as_slice))).unwrap();
    let out = dir.path().join("out");
    let run = studio(&[
        "generate",
        bad.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{err}");
    let line = |needle: &str| {
        err.lines()
            .find(|l| l.contains(needle))
            .unwrap_or_else(|| panic!("no line with {needle:?}:\n{err}"))
            .to_string()
    };
    let calibration = line("image FRONT left out");
    assert!(calibration.contains("record 1") && calibration.contains("camera_calibrations"));
    let corrupt = line("record 3");
    assert!(
        corrupt.contains("range_image_compressed") && corrupt.contains("not zlib"),
        "{corrupt}"
    );
    // Every other frame is labelled; frame 1 with its four other cameras.
    let written = std::fs::read_dir(out.join("gts/bad")).unwrap().count();
    assert_eq!(written, 5);
}

#[test]
fn visibility_recomputes_a_waymo_frames_masks_from_its_segment() {
    let (_, segment) = synthetic_segment();
    let root = generated_root();
    let frame = WaymoSegment::open(segment).unwrap().frame(2).unwrap();
    let token = frame.timestamp_micros.unwrap().to_string();
    let label = root.join("gts/synth-0003").join(&token).join("labels.npz");
    let dir = temp_dir("waymo-visibility");
    let out = dir.path().join("again.npz");
    studio_ok(&[
        "visibility",
        label.to_str().unwrap(),
        "--scene-root",
        segment.to_str().unwrap(),
        "--token",
        &token,
        "--out",
        out.to_str().unwrap(),
    ]);
    let (before, after) = (load_label(&label).unwrap(), load_label(&out).unwrap());
    assert_posed_coarse_waymo_label(&after, &frame);
    assert_eq!(after.semantics, before.semantics);
    assert_eq!(after.infov, before.infov);
    // One sweep observes less than the aggregated window did, and nothing it does not cover.
    let (one, all) = (
        after.mask_lidar.count_nonzero(),
        before.mask_lidar.count_nonzero(),
    );
    assert!(one > 0 && one < all, "{one} vs {all}");
    let camera = after.mask_camera.as_slice();
    assert!(
        camera
            .iter()
            .zip(after.mask_lidar.as_slice())
            .all(|(c, l)| c <= l)
    );
    assert!(after.mask_camera.count_nonzero() > 0);
}
