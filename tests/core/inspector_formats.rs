//! The inspector on the field's other formats: an OpenOcc v2 root as numpy writes it, in the
//! window with its own classes, its flow layer and the hovered voxel's flow, read-only; a
//! prediction in Occ3D's classes shown against it; and the real SemanticKITTI frame in a
//! folder of the dataset's layout.

use std::path::Path;

use egui_kittest::kittest::Queryable;
use occ3d_core::edit::EditCommand;
use occ3d_core::formats::{self, Format, mapping};
use occ3d_core::inspect::Source;
use occ3d_core::io::npy::{DType, NpyArray};
use occ3d_core::io::npz::write_npz;
use occ3d_render::Layer;
use occ3d_render::layers::{code, flow_code};

use crate::common::{shared, studio_ok, temp_dir};
use crate::formats::write_openocc_v2_with_numpy;
use crate::inspector::{inspector, loaded, wait_for};

/// An OpenOcc v2 root (`<scene>/<token>/labels.npz`) of one frame, `tok-1`.
fn openocc_v2_root(root: &Path) -> std::path::PathBuf {
    let label = root.join("scene-0001/tok-1/labels.npz");
    std::fs::create_dir_all(label.parent().unwrap()).unwrap();
    write_openocc_v2_with_numpy(&label);
    label
}

#[test]
fn an_openocc_v2_root_opens_in_the_window_with_its_classes_and_flow() {
    let dir = temp_dir("inspect-openocc");
    let file = openocc_v2_root(dir.path());
    let want = formats::read(&file, None).unwrap();
    let mut h = inspector(dir.path().to_path_buf());
    wait_for(&mut h, "the OpenOcc v2 frame", loaded(0));
    let frame = h.state().frame().unwrap();
    assert_eq!(frame.format, Format::OpenOccV2);
    assert_eq!(frame.frame.token, "tok-1");
    assert_eq!(frame.label.taxonomy().name, "OpenOcc v2");
    assert!(frame.label.semantics == want.semantics);
    assert_eq!(frame.label.flow, want.flow);
    assert!(!frame.masks_from_file);
    h.get_by_label("OpenOcc v2");
    h.get_by_label(
        "openocc-v2 files have no visibility masks: every voxel not ignored is shown observed",
    );

    // The legend lists OpenOcc's classes: its `car` is id 0 (Occ3D's is 4).
    h.get_by_label("car").click();
    h.run_steps(2);
    assert!(!h.state().layers().unwrap().visible(0));
    assert!(h.state().layers().unwrap().visible(4));
    h.get_by_label("car").click();
    h.run_steps(2);

    // Key 4: the flow layer, every drawn voxel coded by its own flow.
    h.key_press(egui::Key::Num4);
    h.run_steps(3);
    assert_eq!(h.state().layers().unwrap().layer, Layer::Flow);
    h.get_by_label("Flow: hue by direction, brighter is faster");
    let codes = h.state().scene_codes().unwrap().as_slice();
    let flow = want.flow.as_ref().unwrap();
    let free = want.taxonomy().free_id();
    let mut moving = 0;
    for (i, (&s, &c)) in want.semantics.as_slice().iter().zip(codes).enumerate() {
        let expect = if s == free {
            code::EMPTY
        } else {
            flow_code(flow[i])
        };
        assert_eq!(c, expect, "voxel {i}");
        moving += usize::from(c != code::EMPTY && c != code::STILL);
    }
    assert!(moving > 1000, "{moving} voxels drawn moving");

    // The hovered voxel's flow, in the probe as the file has it.
    let rect = h.state().viewport_rect().unwrap();
    h.hover_at(rect.center() + egui::vec2(-20.0, 30.0));
    h.run_steps(2);
    let facts = h
        .state()
        .probes()
        .0
        .expect("a voxel under the pointer")
        .clone();
    let flat = want.grid.flat(facts.ijk);
    assert_eq!(facts.flow, Some(flow[flat]));
    h.get_by_label(facts.lines().last().unwrap());

    // Read-only: an edit is refused with how to get an editable copy.
    let refused = h
        .state_mut()
        .apply_edit(
            "brush",
            EditCommand::SetClass {
                voxels: vec![flat as u32],
                class: 3,
            },
        )
        .unwrap_err()
        .to_string();
    assert!(refused.contains("open read-only"), "{refused}");
    assert!(!h.state().is_dirty());
}

#[test]
fn a_prediction_in_occ3d_classes_is_shown_against_openocc_v2_ground_truth() {
    let dir = temp_dir("inspect-openocc-pred");
    let file = openocc_v2_root(&dir.path().join("gt"));
    let gt = formats::read(&file, None).unwrap();
    // The prediction is the ground truth in Occ3D's ids, as `eval` would take it.
    let table = mapping::class_table(Format::OpenOccV2, Format::Occ3d).unwrap();
    let occ3d: Vec<u8> = gt
        .semantics
        .as_slice()
        .iter()
        .map(|&s| match table[s as usize] {
            mapping::Mapped::Class(c) => c,
            other => panic!("OpenOcc v2 class {s} maps to {other:?}"),
        })
        .collect();
    let preds = dir.path().join("preds");
    std::fs::create_dir_all(&preds).unwrap();
    let array = NpyArray::new(DType::U8, vec![200, 200, 16], occ3d).unwrap();
    write_npz(preds.join("tok-1.npz"), &[("semantics", &array)]).unwrap();

    let mut source = Source::open(&dir.path().join("gt")).unwrap();
    assert_eq!(source.open_predictions(&preds).unwrap(), 1);
    let frame = source.load(0).unwrap();
    assert_eq!(frame.format, Format::OpenOccV2);
    assert!(frame.prediction.as_ref() == Some(&gt.semantics));

    // The prediction file opened alone: an Occ3D label without masks.
    let alone = Source::open(&preds.join("tok-1.npz"))
        .unwrap()
        .load(0)
        .unwrap();
    assert_eq!(alone.format, Format::Occ3d);
    assert!(!alone.masks_from_file);
    assert_eq!(alone.label.semantics.as_slice(), array.data());
}

#[test]
fn the_real_semantickitti_frame_opens_from_a_folder_of_the_dataset_layout() {
    let Some(bin) = shared("reference/semantickitti-ssc/08_001000.bin") else {
        return;
    };
    let dir = temp_dir("inspect-kitti");
    let voxels = dir.path().join("sequences/08/voxels");
    std::fs::create_dir_all(&voxels).unwrap();
    for ext in ["bin", "label", "invalid", "occluded"] {
        let from = bin.with_extension(ext);
        if from.exists() {
            std::os::unix::fs::symlink(&from, voxels.join(format!("001000.{ext}"))).unwrap();
        }
    }
    // A LiDAR scan beside it is not a label file.
    std::fs::create_dir_all(dir.path().join("sequences/08/velodyne")).unwrap();
    std::fs::write(
        dir.path().join("sequences/08/velodyne/001000.bin"),
        [0u8; 64],
    )
    .unwrap();

    let source = Source::open(dir.path()).unwrap();
    assert_eq!(source.frames.len(), 1);
    assert_eq!(source.frames[0].scene, "sequences/08/voxels");
    assert_eq!(source.frames[0].token, "001000");
    let frame = source.load(0).unwrap();
    assert_eq!(frame.format, Format::SemanticKitti);
    assert_eq!(
        frame.label.taxonomy().name,
        formats::semantickitti::TAXONOMY.name
    );
    let info: serde_json::Value =
        serde_json::from_str(&studio_ok(&["info", "--json", bin.to_str().unwrap()])).unwrap();
    assert_eq!(info["occupied"], frame.stats.occupied());
    // Ignored voxels are shown unobserved, the rest observed.
    let read = formats::read(&bin, None).unwrap();
    let ignored = read.ignored.unwrap();
    let unobserved = frame
        .label
        .mask_camera
        .as_slice()
        .iter()
        .filter(|&&m| m == 0)
        .count();
    assert_eq!(
        unobserved,
        ignored.as_slice().iter().filter(|&&i| i != 0).count()
    );
    assert!(unobserved > 0);
}

/// An OpenOcc v2 frame of a road, a wall, three cars driving in different directions at
/// different speeds and a walking pedestrian.
fn street_with_movers() -> formats::FormatLabel {
    let mut label = formats::FormatLabel::empty(Format::OpenOccV2);
    let dims = label.grid.dims;
    let mut flow = vec![[0.0f32; 2]; label.grid.len()];
    let mut fill = |x: std::ops::Range<usize>,
                    y: std::ops::Range<usize>,
                    z: std::ops::Range<usize>,
                    class: u8,
                    v: [f32; 2]| {
        for i in x.clone() {
            for j in y.clone() {
                for k in z.clone() {
                    let f = (i * dims[1] + j) * dims[2] + k;
                    label.semantics.as_mut_slice()[f] = class;
                    flow[f] = v;
                }
            }
        }
    };
    fill(0..200, 0..200, 0..1, 10, [0.0; 2]);
    fill(0..200, 80..90, 0..1, 12, [0.0; 2]);
    fill(20..180, 120..125, 1..8, 14, [0.0; 2]);
    fill(110..120, 102..107, 1..5, 0, [8.0, 0.0]);
    fill(70..80, 95..100, 1..5, 0, [-5.0, 0.5]);
    fill(130..140, 92..97, 1..5, 0, [2.0, 2.0]);
    fill(100..102, 84..86, 1..5, 7, [0.0, 1.4]);
    label.flow = Some(flow);
    label
}

#[test]
fn the_flow_layer_snapshot() {
    let dir = temp_dir("inspect-flow-snapshot");
    let file = dir.path().join("scene-0001/tok-1/labels.npz");
    std::fs::create_dir_all(file.parent().unwrap()).unwrap();
    formats::write(&file, &street_with_movers()).unwrap();
    let mut h = inspector(dir.path().to_path_buf());
    wait_for(&mut h, "the frame", loaded(0));
    h.key_press(egui::Key::Num4);
    h.run_steps(3);
    assert_eq!(h.state().layers().unwrap().layer, Layer::Flow);
    let timing = h.get_by_label_contains("loaded in").rect();
    h.mask(timing);
    // The temporary folder's name differs from run to run.
    let path = h.get_by_label_contains("tok-1/labels.npz").rect();
    h.mask(path);
    // As the bundled sample's window snapshot: small colour noise between Mesa versions.
    let options = egui_kittest::SnapshotOptions::new()
        .threshold(2.0)
        .max_failed_pixels(6300);
    h.snapshot_options("inspector_openocc_v2_flow", &options);
}
