//! `generate --flow` against the synthetic scene's exact motion: its truth carries each
//! annotated object's own constant velocity on its voxels (`occ3d-synth`'s `exact_flow`), which
//! the generated flow, taken from the annotated boxes, must match wherever both say the voxel is
//! of the same object class ([`FlowAgreement`], which the Waymo test shares); static classes get
//! zero; the array is OpenOcc v2's layout, and it survives conversion to OpenOcc v2.

use std::path::Path;

use occ3d_core::OccLabel;
use occ3d_core::formats::{self, Format};
use occ3d_core::io::load_label;
use occ3d_core::io::npy::DType;
use occ3d_core::io::npz::NpzReader;

use crate::common::{studio_ok, temp_dir};

fn speed(v: [f32; 2]) -> f32 {
    v[0].hypot(v[1])
}

/// How a generated label's flow agrees with the exact flow of its truth, over the frames added.
#[derive(Debug, Default)]
pub struct FlowAgreement {
    /// Voxels of the same object class in both, moving faster than 0.5 m/s in the truth.
    pub moving: usize,
    /// Voxels of the same object class still in one and moving in the other: centres on the
    /// edge of a grown box, which the annotation's rounding or the anchored pose's residual
    /// puts either side.
    pub on_edge: usize,
}

impl FlowAgreement {
    /// Adds one frame. Fails the test unless every static-class voxel of `label` is still and
    /// every voxel of the same object class in both, moving in both or in neither, has the
    /// truth's velocity within 1e-3 m/s.
    pub fn add(&mut self, label: &OccLabel, truth: &OccLabel) {
        let tax = label.taxonomy();
        let (flow, exact) = (label.flow.as_ref().unwrap(), truth.flow.as_ref().unwrap());
        let (sem, exact_sem) = (label.semantics.as_slice(), truth.semantics.as_slice());
        // Parked vehicles: their boxes' rounding can leave some 1e-12 m/s.
        let still = |v: [f32; 2]| speed(v) < 1e-3;
        for f in 0..sem.len() {
            if tax.is_unboxed_static(sem[f]) {
                assert_eq!(flow[f], [0.0, 0.0], "static voxel {f} moves");
            } else if sem[f] == exact_sem[f] {
                if still(flow[f]) != still(exact[f]) {
                    self.on_edge += 1;
                    continue;
                }
                let error = speed([flow[f][0] - exact[f][0], flow[f][1] - exact[f][1]]);
                assert!(
                    error < 1e-3,
                    "voxel {f} has flow {:?}, the object moves at {:?}",
                    flow[f],
                    exact[f]
                );
                self.moving += usize::from(speed(exact[f]) > 0.5);
            }
        }
    }
}

#[test]
fn generated_flow_is_the_exact_motion_of_the_synthetic_objects() {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("sample-scenes/synth-0001");
    let dir = temp_dir("generate-flow");
    let out = dir.path().join("out");
    studio_ok(&[
        "generate",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--flow",
    ]);
    let frames = occ3d_core::release::find_gt_frames(&out).unwrap();
    assert_eq!(frames.len(), 4);
    let mut agreement = FlowAgreement::default();
    for frame in &frames {
        let file = frame.path.join("labels.npz");
        let truth_file = scene.join(format!("truth/{}/{}/labels.npz", frame.scene, frame.token));
        agreement.add(
            &load_label(&file).unwrap(),
            &load_label(&truth_file).unwrap(),
        );
        // OpenOcc v2's layout: float32 (200, 200, 16, 2) beside the semantics.
        let header = NpzReader::open(&file).unwrap().header("flow").unwrap();
        assert_eq!(header.dtype, DType::F32);
        assert_eq!(header.shape, vec![200, 200, 16, 2]);
    }
    assert!(agreement.moving > 2000, "{agreement:?}");
    // The scene's boxes are exact, but the boxes are placed with the keyframe's anchored pose
    // (stage 2a), which registration's residual puts millimetres off the true one: a few voxel
    // centres on a box's grown edge fall the other side.
    assert!(agreement.on_edge * 500 < agreement.moving, "{agreement:?}");

    // Conversion to OpenOcc v2 keeps the flow of every voxel it keeps.
    let first = frames[0].path.join("labels.npz");
    let converted = dir.path().join("openocc.npz");
    studio_ok(&[
        "convert",
        first.to_str().unwrap(),
        "--to",
        "openocc-v2",
        "--out",
        converted.to_str().unwrap(),
    ]);
    let openocc = formats::read(&converted, None).unwrap();
    assert_eq!(openocc.format, Format::OpenOccV2);
    assert_eq!(openocc.flow, load_label(&first).unwrap().flow);
}
