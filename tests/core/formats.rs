//! The other formats (`formats/`): the real SemanticKITTI frame, OpenOcc v2 and SurroundOcc
//! files built by numpy exactly as their loaders expect, conversions checked voxel by voxel in
//! numpy, round trips, and bad files refused with one line.

use std::path::Path;

use occ3d_core::formats::{self, Format, FormatLabel, LidarExtrinsic};
use occ3d_core::rng::Rng;
use serde_json::Value;

use crate::common::{real_sample, run_python, shared, studio, studio_ok, temp_dir};

fn info_json(path: &Path) -> Value {
    serde_json::from_str(&studio_ok(&["info", "--json", path.to_str().unwrap()])).unwrap()
}

#[test]
fn the_real_semantickitti_bin_reads_as_numpy_unpacks_it() {
    let Some(bin) = shared("reference/semantickitti-ssc/08_001000.bin") else {
        return;
    };
    let info = info_json(&bin);
    assert_eq!(info["format"], "semantickitti");
    assert_eq!(info["occupied"], 16_150);
    let dir = temp_dir("kitti-real");
    let script = r#"
import sys, numpy as np
for ext in ("bin", "invalid"):
    bits = np.unpackbits(np.fromfile(sys.argv[1] + "." + ext, dtype=np.uint8))
    bits.reshape(256, 256, 32).astype(np.uint8).tofile(sys.argv[2] + "/" + ext + ".raw")
    print(ext, int(bits.sum()))
"#;
    let stem = bin.with_extension("");
    let out = run_python([
        "-c".as_ref(),
        script.as_ref(),
        stem.as_os_str(),
        dir.path().as_os_str(),
    ]);
    assert!(out.contains("bin 16150"), "{out}");
    let label = formats::read(&bin, None).unwrap();
    let occupied: Vec<u8> = label
        .semantics
        .as_slice()
        .iter()
        .map(|&s| u8::from(s == formats::semantickitti::OCCUPIED))
        .collect();
    assert!(occupied == std::fs::read(dir.path().join("bin.raw")).unwrap());
    let ignored = label.ignored.as_ref().unwrap().as_slice();
    assert!(ignored == std::fs::read(dir.path().join("invalid.raw")).unwrap());
}

/// Writes an OpenOcc v2 `labels.npz` at `path` as numpy does: int32 `semantics`, float32 `flow`
/// on the car and pedestrian voxels, and an `instances` array no reader uses; beside it the
/// semantics and flow as raw bytes. Returns the numbers of occupied and moving voxels.
pub fn write_openocc_v2_with_numpy(path: &Path) -> Vec<u64> {
    let script = r#"
import sys, numpy as np
rng = np.random.default_rng(7)
sem = np.full((200, 200, 16), 16, dtype=np.int32)
occ = rng.random(sem.shape) < 0.05
sem[occ] = rng.integers(0, 16, occ.sum())
flow = np.zeros((200, 200, 16, 2), dtype=np.float32)
moving = occ & ((sem == 0) | (sem == 7))
flow[moving] = rng.uniform(-1.3, 1.2, (moving.sum(), 2)).astype(np.float32)
np.savez_compressed(sys.argv[1], semantics=sem, flow=flow, instances=(sem % 7).astype(np.uint8))
sem.astype(np.uint8).tofile(sys.argv[1] + ".sem.raw")
flow.tofile(sys.argv[1] + ".flow.raw")
print(int(occ.sum()), int((np.hypot(flow[..., 0], flow[..., 1]) > 0).sum()))
"#;
    let out = run_python(["-c".as_ref(), script.as_ref(), path.as_os_str()]);
    out.split_whitespace().map(|v| v.parse().unwrap()).collect()
}

#[test]
fn an_openocc_v2_file_as_numpy_writes_it_opens_with_flow_and_extra_keys() {
    let dir = temp_dir("openocc-v2");
    let path = dir.path().join("labels.npz");
    let counts = write_openocc_v2_with_numpy(&path);
    let info = info_json(&path);
    assert_eq!(info["format"], "openocc-v2");
    assert_eq!(info["occupied"], counts[0]);
    assert_eq!(info["flow"]["moving_voxels"], counts[1]);
    assert_eq!(info["unused_arrays"], serde_json::json!(["instances"]));
    let label = formats::read(&path, None).unwrap();
    let raw = |ext: &str| std::fs::read(dir.path().join(format!("labels.npz.{ext}.raw"))).unwrap();
    assert!(label.semantics.as_slice() == raw("sem"));
    let flow: Vec<u8> = label
        .flow
        .unwrap()
        .iter()
        .flatten()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    assert!(flow == raw("flow"));
}

#[test]
fn the_real_occ3d_sample_converts_to_surroundocc_with_the_class_at_each_centre() {
    let dir = temp_dir("to-surroundocc");
    let out = dir.path().join("sample.pcd.bin.npy");
    let sample = real_sample();
    let run = studio(&[
        "convert",
        sample.to_str().unwrap(),
        "--to",
        "surroundocc",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(run.status.success());
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(stderr.contains("assuming nuScenes' LIDAR_TOP"), "{stderr}");
    // numpy: every SurroundOcc voxel whose centre (LiDAR frame, taken to the ego frame by the
    // stated default extrinsic) falls in an occupied Occ3D voxel is a row, with that class.
    let script = r#"
import sys, numpy as np
occ = np.load(sys.argv[1])["semantics"]
rows = np.load(sys.argv[2])
assert rows.dtype == np.int64 and rows.ndim == 2 and rows.shape[1] == 4, (rows.dtype, rows.shape)
idx = np.stack(np.meshgrid(np.arange(200), np.arange(200), np.arange(16), indexing="ij"), -1).reshape(-1, 3)
lidar = (idx + 0.5) * 0.5 + np.array([-50.0, -50.0, -5.0])
ego = np.stack([lidar[:, 1], -lidar[:, 0], lidar[:, 2]], -1) + np.array([0.94, 0.0, 1.84])
v = np.floor((ego - np.array([-40.0, -40.0, -1.0])) / 0.4).astype(np.int64)
inside = np.all((v >= 0) & (v < np.array([200, 200, 16])), 1)
cls = np.full(len(idx), 17)
cls[inside] = occ[v[inside, 0], v[inside, 1], v[inside, 2]]
want = np.concatenate([idx, cls[:, None]], 1)[cls != 17]
got = rows[np.lexsort((rows[:, 2], rows[:, 1], rows[:, 0]))]
assert np.array_equal(got, want), (len(got), len(want))
print(len(rows))
"#;
    let n = run_python([
        "-c".as_ref(),
        script.as_ref(),
        sample.as_os_str(),
        out.as_os_str(),
    ]);
    assert!(n.trim().parse::<u64>().unwrap() > 10_000, "{n}");
}

/// A random label of `format` on its grid: a twentieth occupied, flow where the format has it.
fn random_label(format: Format, seed: u64) -> FormatLabel {
    let mut r = Rng::new(seed);
    let mut label = FormatLabel::empty(format);
    let classes = format.taxonomy().num_classes() as u64 - 1;
    for s in label.semantics.as_mut_slice() {
        if r.f64() < 0.05 {
            *s = r.below(classes) as u8;
        }
    }
    if format == Format::OpenOccV2 {
        let flow = (0..label.grid.len()).map(|_| [r.f64() as f32, -(r.f64() as f32)]);
        label.flow = Some(flow.collect());
    }
    label
}

#[test]
fn each_format_round_trips_through_its_files() {
    let dir = temp_dir("format-round-trip");
    for (format, name) in [
        (Format::OpenOccV2, "labels.npz"),
        (Format::SurroundOcc, "x.pcd.bin.npy"),
        (Format::Occ3d, "occ3d.npz"),
    ] {
        let label = random_label(format, 3);
        let path = dir.path().join(name);
        formats::write(&path, &label).unwrap();
        assert_eq!(formats::detect(&path).unwrap(), format);
        let back = formats::read(&path, None).unwrap();
        assert!(back.semantics == label.semantics, "{format}");
        assert!(back.flow == label.flow, "{format}");
    }
    let mut kitti = random_label(Format::SemanticKitti, 4);
    kitti.semantics.as_mut_slice().iter_mut().for_each(|s| {
        if *s == formats::semantickitti::OCCUPIED {
            *s = 3;
        }
    });
    let mut ignored = occ3d_core::Dense3::filled(kitti.grid.dims, 0u8);
    ignored.as_mut_slice()[..9_000].fill(1);
    kitti.ignored = Some(ignored);
    let stem = dir.path().join("000010");
    formats::write(&stem, &kitti).unwrap();
    let back = formats::read(&stem.with_extension("label"), None).unwrap();
    assert!(back.semantics == kitti.semantics);
    assert!(back.ignored == kitti.ignored);
}

#[test]
fn occ3d_to_openocc_v2_permutes_classes_and_drops_only_others() {
    let label = formats::read(&real_sample(), None).unwrap();
    let extrinsic = LidarExtrinsic::nuscenes_default();
    let (openocc, report) = formats::convert(&label, Format::OpenOccV2, &extrinsic).unwrap();
    let others = label
        .semantics
        .as_slice()
        .iter()
        .filter(|&&s| s == 0)
        .count() as u64;
    assert!(others > 0);
    assert_eq!(report.losses.unmapped, vec![("others".to_string(), others)]);
    assert_eq!(
        report.round_trip_changed, others,
        "only the others voxels change"
    );
    // Same grid and frame: voxel for voxel, the class of the same name.
    let (occ3d, open) = (Format::Occ3d.taxonomy(), Format::OpenOccV2.taxonomy());
    for (&a, &b) in label
        .semantics
        .as_slice()
        .iter()
        .zip(openocc.semantics.as_slice())
    {
        let want = if a == 0 { "free" } else { occ3d.name(a) };
        assert_eq!(open.name(b), want);
    }
}

#[test]
fn bad_files_of_each_format_fail_with_one_line_naming_them() {
    let dir = temp_dir("format-bad");
    let short = dir.path().join("000001.bin");
    std::fs::write(&short, vec![0u8; 1000]).unwrap();
    let rows = dir.path().join("far.pcd.bin.npy");
    let bad_rows = occ3d_core::io::npy::NpyArray::new(
        occ3d_core::io::npy::DType::I64,
        vec![1, 4],
        [3i64, 250, 2, 4]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect(),
    )
    .unwrap();
    std::fs::write(&rows, bad_rows.to_npy_bytes()).unwrap();
    let mut open = random_label(Format::OpenOccV2, 5);
    open.semantics.as_mut_slice()[77] = 16;
    let bad_id = dir.path().join("labels.npz");
    formats::write(&bad_id, &open).unwrap();
    let script = r#"
import sys, numpy as np
d = dict(np.load(sys.argv[1]))
d["semantics"] = d["semantics"].astype(np.int64); d["semantics"][0, 0, 5] = 40
np.savez_compressed(sys.argv[1], **d)
"#;
    run_python(["-c".as_ref(), script.as_ref(), bad_id.as_os_str()]);
    for (path, says) in [
        (&short, "1000 bytes, expected 262144"),
        (&rows, "row 0: voxel [3, 250, 2] is outside"),
        (&bad_id, "class id 40 at voxel [0, 0, 5]"),
    ] {
        let out = studio(&["info", path.to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        assert!(
            stderr.contains(path.to_str().unwrap()) && stderr.contains(says),
            "{stderr}"
        );
    }
}

#[test]
fn eval_scores_openocc_v2_predictions_on_occ3d_ground_truth() {
    let dir = temp_dir("eval-openocc");
    let sample = real_sample();
    let pred = dir.path().join("openocc.npz");
    studio_ok(&[
        "convert",
        sample.to_str().unwrap(),
        "--to",
        "openocc-v2",
        "--out",
        pred.to_str().unwrap(),
    ]);
    let report = |pred: &Path, extra: &[&str]| -> Value {
        let json = dir.path().join("report.json");
        let mut args = vec![
            "eval",
            "--gt",
            sample.to_str().unwrap(),
            "--pred",
            pred.to_str().unwrap(),
            "--json",
            json.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        studio_ok(&args);
        serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap()
    };
    let converted = report(&pred, &["--pred-format", "openocc-v2"]);
    // The same prediction written in Occ3D's own ids: the sample with `others` made free.
    let mut label = occ3d_core::io::load_label(&sample).unwrap();
    for s in label.semantics.as_mut_slice() {
        if *s == 0 {
            *s = 17;
        }
    }
    let own = dir.path().join("own.npz");
    occ3d_core::io::save_label(&own, &label).unwrap();
    let direct = report(&own, &[]);
    assert_eq!(converted["confusion_matrix"], direct["confusion_matrix"]);
    assert_eq!(converted["miou"], direct["miou"]);
    // By hand: `others` is lost (IoU 0), the nine other classes in the camera mask are exact.
    assert_eq!(converted["iou_per_class"]["others"], 0.0, "{converted}");
    assert_eq!(converted["iou_per_class"]["car"], 100.0, "{converted}");
    assert_eq!(converted["miou"], 90.0, "{converted}");
}

#[test]
fn openoccupancy_and_openocc_v1_files_as_numpy_writes_them_read_voxel_for_voxel() {
    let dir = temp_dir("sparse-formats");
    let occupancy = dir.path().join("occupancy");
    std::fs::create_dir(&occupancy).unwrap();
    let (ooc, ooc_vel, v1) = (
        occupancy.join("tok.npy"),
        dir.path().join("vel.npy"),
        dir.path().join("001_occ.npy"),
    );
    // Each file, and beside it the dense grid numpy expects in [x, y, z] order (free 17 / 16).
    let script = r#"
import sys, numpy as np
ooc, vel, v1 = sys.argv[1:4]
rng = np.random.default_rng(5)
xyz = np.stack([rng.integers(0, 512, 3000), rng.integers(0, 512, 3000), rng.integers(0, 40, 3000)], 1)
cls = rng.integers(0, 17, 3000)
# A voxel named three times: two rows say 4, one says 9: the vote gives 4.
xyz[:3] = [7, 8, 9]; cls[:3] = [9, 4, 4]
rows = np.concatenate([xyz[:, [2, 1, 0]], cls[:, None]], 1).astype(np.int64)
np.save(ooc, rows)
dense = np.full((512, 512, 40), 17, dtype=np.uint8)
for (x, y, z), c in zip(xyz[::-1], cls[::-1]):
    dense[x, y, z] = c
dense[7, 8, 9] = 4
dense.tofile(ooc + ".dense")
v = rng.normal(0, 1, (3000, 3)).astype(np.float32)
np.save(vel, np.concatenate([xyz[3:, [2, 1, 0]], v[3:], cls[3:, None]], 1).astype(np.float32))
flat = rng.choice(200 * 200 * 16, 5000, replace=False)
c1 = rng.integers(0, 16, 5000)
np.save(v1, np.stack([flat, c1], 1).astype(np.int64))
d1 = np.full(200 * 200 * 16, 16, dtype=np.uint8)
d1[flat] = c1
d1.reshape(16, 200, 200).transpose(2, 1, 0).copy().tofile(v1 + ".dense")
"#;
    run_python([
        "-c".as_ref(),
        script.as_ref(),
        ooc.as_os_str(),
        ooc_vel.as_os_str(),
        v1.as_os_str(),
    ]);
    let dense = |p: &Path| std::fs::read(format!("{}.dense", p.display())).unwrap();
    let label = formats::read(&ooc, None).unwrap();
    assert_eq!(label.format, Format::OpenOccupancy);
    assert!(label.semantics.as_slice() == dense(&ooc));
    let with_velocity = formats::read(&ooc_vel, None).unwrap();
    assert_eq!(with_velocity.format, Format::OpenOccupancy);
    assert!(
        with_velocity
            .flow
            .as_ref()
            .unwrap()
            .iter()
            .any(|v| v[0] != 0.0)
    );
    let v1_label = formats::read(&v1, None).unwrap();
    assert_eq!(v1_label.format, Format::OpenOccV1);
    assert!(v1_label.semantics.as_slice() == dense(&v1));
    // Our writes read back the same (OpenOccupancy's voted voxels are single rows by then).
    for (label, name) in [(&label, "tok-out.npy"), (&v1_label, "002_occ.npy")] {
        let path = occupancy.join(name);
        formats::write(&path, label).unwrap();
        let back = formats::read(&path, Some(label.format)).unwrap();
        assert!(back.semantics == label.semantics, "{}", label.format);
    }
}

#[test]
fn surroundocc_and_openoccupancy_convert_through_the_same_lidar_frame() {
    let label = formats::read(&real_sample(), None).unwrap();
    let extrinsic = LidarExtrinsic::nuscenes_default();
    let (surround, _) = formats::convert(&label, Format::SurroundOcc, &extrinsic).unwrap();
    let (ooc, report) = formats::convert(&surround, Format::OpenOccupancy, &extrinsic).unwrap();
    assert!(!report.used_extrinsic, "both are in the LiDAR frame");
    // Each 0.2 m voxel takes the class of the 0.5 m voxel its centre falls in.
    for (f, &s) in ooc.semantics.as_slice().iter().enumerate() {
        let centre = ooc.grid.voxel_center(ooc.grid.unflat(f));
        let want = surround
            .grid
            .voxel_of(centre)
            .map_or(17, |ijk| surround.semantics.get(ijk));
        assert_eq!(s, want, "voxel {f}");
    }
}

#[test]
fn a_uniocc_frame_as_numpy_writes_it_opens_and_converts_to_nothing_guessed() {
    let dir = temp_dir("uniocc");
    let path = dir.path().join("000.npz");
    let script = r#"
import sys, numpy as np
rng = np.random.default_rng(2)
occ = np.full((200, 200, 16), 10, dtype=np.int64)
solid = rng.random(occ.shape) < 0.04
occ[solid] = rng.integers(0, 10, solid.sum())
cam = (rng.random(occ.shape) < 0.3).astype(np.bool_)
np.savez_compressed(sys.argv[1], occ_label=occ, occ_mask_camera=cam,
    occ_flow_forward=np.zeros((200, 200, 16, 3), np.float32), ego_to_world_transformation=np.eye(4))
occ.astype(np.uint8).tofile(sys.argv[1] + ".raw")
print(int(solid.sum()), int(cam.sum()))
"#;
    let out = run_python(["-c".as_ref(), script.as_ref(), path.as_os_str()]);
    let counts: Vec<u64> = out.split_whitespace().map(|v| v.parse().unwrap()).collect();
    let info = info_json(&path);
    assert_eq!(info["format"], "uniocc");
    assert_eq!(info["occupied"], counts[0]);
    assert_eq!(info["mask_camera"], counts[1]);
    let label = formats::read(&path, None).unwrap();
    let raw = std::fs::read(dir.path().join("000.npz.raw")).unwrap();
    assert!(label.semantics.as_slice() == raw);
    let out_path = dir.path().join("out.npz");
    let run = studio(&[
        "convert",
        path.to_str().unwrap(),
        "--to",
        "occ3d",
        "--out",
        out_path.to_str().unwrap(),
    ]);
    assert_eq!(run.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(
        stderr.contains("no class mapping joins UniOcc and Occ3D-nuScenes"),
        "{stderr}"
    );
    assert!(!out_path.exists());
}

#[test]
fn an_sscbench_frame_with_an_unpacked_invalid_reads_as_its_loader_reads_it() {
    let dir = temp_dir("sscbench");
    let stem = dir.path().join("000125");
    // Raw SemanticKITTI-style ids in .label; .invalid one uint8 per voxel.
    let script = r#"
import sys, numpy as np
stem = sys.argv[1]
rng = np.random.default_rng(8)
raw = np.zeros(256 * 256 * 32, dtype=np.uint16)
at = rng.choice(raw.size, 20000, replace=False)
raw[at] = rng.choice([10, 40, 50, 70, 252, 52], 20000)
raw.tofile(stem + ".label")
invalid = (rng.random(raw.size) < 0.1).astype(np.uint8)
invalid.tofile(stem + ".invalid")
lut = {0: 0, 10: 1, 40: 9, 50: 13, 70: 15, 252: 1, 52: 0}
learn = np.array([lut[v] for v in raw], dtype=np.int64)
ignored = (invalid == 1) | ((learn == 0) & (raw != 0))
print(int(((learn > 0) & ~((learn == 0) & (raw != 0))).sum()), int(ignored.sum()))
"#;
    let out = run_python(["-c".as_ref(), script.as_ref(), stem.as_os_str()]);
    let counts: Vec<u64> = out.split_whitespace().map(|v| v.parse().unwrap()).collect();
    let label = formats::read(&stem.with_extension("label"), None).unwrap();
    assert_eq!(label.occupied(), counts[0]);
    assert_eq!(
        label.ignored.as_ref().unwrap().count_nonzero() as u64,
        counts[1]
    );
}

#[test]
fn an_occ3d_label_with_a_flow_array_is_still_occ3d() {
    let dir = temp_dir("occ3d-flow");
    let path = dir.path().join("labels.npz");
    let script = r#"
import sys, numpy as np
d = dict(np.load(sys.argv[1]))
d["flow"] = np.zeros((200, 200, 16, 2), np.float32)
np.savez_compressed(sys.argv[2], **d)
"#;
    let sample = real_sample();
    run_python([
        "-c".as_ref(),
        script.as_ref(),
        sample.as_os_str(),
        path.as_os_str(),
    ]);
    assert_eq!(formats::detect(&path).unwrap(), Format::Occ3d);
}

#[test]
fn convert_takes_the_lidar_extrinsic_a_root_records_for_the_keyframe() {
    let dir = temp_dir("recorded-extrinsic");
    let label = Path::new(env!("CARGO_MANIFEST_DIR")).join(
        "sample-scenes/synth-0001-occ3d/gts/synth-0001/1b5536184950e8794be68f713a0b587e/labels.npz",
    );
    let (recorded, given) = (
        dir.path().join("a.pcd.bin.npy"),
        dir.path().join("b.pcd.bin.npy"),
    );
    let convert = |out: &Path, extra: &[&str]| {
        let mut args = vec![
            "convert",
            label.to_str().unwrap(),
            "--to",
            "surroundocc",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let run = studio(&args);
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        (
            String::from_utf8(run.stdout).unwrap(),
            String::from_utf8(run.stderr).unwrap(),
        )
    };
    let (stdout, stderr) = convert(&recorded, &[]);
    assert!(stdout.contains("annotations.json"), "{stdout}");
    assert!(!stderr.contains("assuming"), "{stderr}");
    // The pose annotations.json records for this keyframe, given by hand: the same file.
    let pose = "0.943713,0.0,1.84023,0.7071067811865476,0.0,0.0,-0.7071067811865475";
    convert(&given, &["--lidar-extrinsic", pose]);
    assert!(std::fs::read(&recorded).unwrap() == std::fs::read(&given).unwrap());
}
