//! `generate --flow` against the synthetic scene's exact motion: its truth carries each
//! annotated object's own constant velocity on its voxels (`occ3d-synth`'s `exact_flow`), which
//! the generated flow, taken from the annotated boxes, must match wherever both say the voxel is
//! of the same object class; static classes get zero; the array is OpenOcc v2's layout, and it
//! survives conversion to OpenOcc v2.

use std::path::Path;

use occ3d_core::formats::{self, Format};
use occ3d_core::io::load_label;
use occ3d_core::io::npy::DType;
use occ3d_core::io::npz::NpzReader;
use occ3d_core::taxonomy::OCC3D_NUSCENES;

use crate::common::{studio_ok, temp_dir};

fn speed(v: [f32; 2]) -> f64 {
    (v[0] as f64).hypot(v[1] as f64)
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
    let tax = &OCC3D_NUSCENES;
    let mut compared = 0;
    for frame in &frames {
        let file = frame.path.join("labels.npz");
        let label = load_label(&file).unwrap();
        let truth_file = scene.join(format!("truth/{}/{}/labels.npz", frame.scene, frame.token));
        let truth = load_label(&truth_file).unwrap();
        let (flow, exact) = (label.flow.as_ref().unwrap(), truth.flow.as_ref().unwrap());
        let (sem, exact_sem) = (label.semantics.as_slice(), truth.semantics.as_slice());
        for f in 0..sem.len() {
            if tax.is_unboxed_static(sem[f]) {
                assert_eq!(flow[f], [0.0, 0.0], "static voxel {f} moves");
                continue;
            }
            if sem[f] != exact_sem[f] {
                continue;
            }
            // The same object class in both: the same velocity, moving or not.
            let error = speed([flow[f][0] - exact[f][0], flow[f][1] - exact[f][1]]);
            assert!(
                error < 1e-3,
                "{}: voxel {f} has flow {:?}, the object moves at {:?}",
                frame.token,
                flow[f],
                exact[f]
            );
            compared += usize::from(speed(exact[f]) > 0.5);
        }
        // OpenOcc v2's layout: float32 (200, 200, 16, 2) beside the semantics.
        let header = NpzReader::open(&file).unwrap().header("flow").unwrap();
        assert_eq!(header.dtype, DType::F32);
        assert_eq!(header.shape, vec![200, 200, 16, 2]);
    }
    assert!(compared > 2000, "{compared} moving voxels compared");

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
