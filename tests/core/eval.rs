//! Dataset evaluation against an independent per-class count and the official numpy formula.

use std::path::Path;

use occ3d_core::eval::{EvalOptions, MaskKind, evaluate};
use occ3d_core::io::npy::{DType, NpyArray};
use occ3d_core::io::npz::write_npz;
use occ3d_core::io::save_label;
use occ3d_core::metrics::rayiou::RayConvention;
use occ3d_core::{Dense3, OccLabel};

use crate::common::{perturbed, random_label, temp_dir};

struct Dataset {
    dir: tempfile::TempDir,
    labels: Vec<OccLabel>,
    preds: Vec<Dense3<u8>>,
}

fn dataset(frames: usize) -> Dataset {
    let dir = temp_dir("eval");
    let mut labels = Vec::new();
    let mut preds = Vec::new();
    for f in 0..frames {
        let scene = format!("scene-{:04}", f / 2);
        let token = format!("tok{f:03}");
        let label = random_label(100 + f as u64);
        let gt_dir = dir.path().join(format!("gts/{scene}/{token}"));
        std::fs::create_dir_all(&gt_dir).unwrap();
        save_label(gt_dir.join("labels.npz"), &label).unwrap();
        let pred = perturbed(&label.semantics, 0.3, 200 + f as u64);
        let a = NpyArray::new(DType::U8, vec![200, 200, 16], pred.as_slice().to_vec()).unwrap();
        std::fs::create_dir_all(dir.path().join("pred")).unwrap();
        write_npz(
            dir.path().join(format!("pred/{token}.npz")),
            &[("arr_0", &a)],
        )
        .unwrap();
        labels.push(label);
        preds.push(pred);
    }
    Dataset { dir, labels, preds }
}

/// Per-class TP / FP / FN counted directly, without a confusion matrix.
fn reference_miou(labels: &[OccLabel], preds: &[Dense3<u8>], mask: MaskKind) -> f64 {
    let mut tp = [0u64; 18];
    let mut fp = [0u64; 18];
    let mut fn_ = [0u64; 18];
    for (l, p) in labels.iter().zip(preds) {
        for i in 0..l.grid.len() {
            let keep = match mask {
                MaskKind::Camera => l.mask_camera.as_slice()[i] == 1,
                MaskKind::Lidar => l.mask_lidar.as_slice()[i] == 1,
                MaskKind::None => true,
            };
            if !keep {
                continue;
            }
            let (g, q) = (l.semantics.as_slice()[i] as usize, p.as_slice()[i] as usize);
            if g == q {
                tp[g] += 1;
            } else {
                fn_[g] += 1;
                fp[q] += 1;
            }
        }
    }
    let ious: Vec<f64> = (0..17)
        .filter(|&c| tp[c] + fp[c] + fn_[c] > 0)
        .map(|c| tp[c] as f64 / (tp[c] + fp[c] + fn_[c]) as f64)
        .collect();
    ious.iter().sum::<f64>() / ious.len() as f64 * 100.0
}

#[test]
fn miou_matches_independent_counts_for_every_mask() {
    let d = dataset(4);
    for mask in [MaskKind::Camera, MaskKind::Lidar, MaskKind::None] {
        let r = evaluate(
            d.dir.path(),
            &d.dir.path().join("pred"),
            EvalOptions::new(mask),
            &|_| {},
        )
        .unwrap();
        assert_eq!(r.frames, 4);
        let expected = reference_miou(&d.labels, &d.preds, mask);
        assert!(
            (r.confusion.miou().unwrap() - expected).abs() < 1e-9,
            "{mask:?}"
        );
    }
}

#[test]
fn miou_matches_the_official_numpy_formula() {
    let d = dataset(3);
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/official_miou.py");
    let pred = d.dir.path().join("pred");
    let text = crate::common::run_python([
        script.as_os_str(),
        d.dir.path().as_os_str(),
        pred.as_os_str(),
        "arr_0".as_ref(),
    ]);
    let numpy: f64 = text.split_whitespace().nth(1).unwrap().parse().unwrap();
    let r = evaluate(
        d.dir.path(),
        &d.dir.path().join("pred"),
        EvalOptions::new(MaskKind::Camera),
        &|_| {},
    )
    .unwrap();
    assert!(
        (r.confusion.miou().unwrap() - numpy).abs() < 1e-9,
        "ours {:?} numpy {numpy}",
        r.confusion.miou()
    );
}

#[test]
fn perfect_prediction_scores_100_and_missing_ones_are_listed() {
    let d = dataset(3);
    let perfect = d.dir.path().join("perfect");
    for (f, l) in d.labels.iter().enumerate() {
        let dir = perfect.join(format!("scene/tok{f:03}"));
        std::fs::create_dir_all(&dir).unwrap();
        save_label(dir.join("labels.npz"), l).unwrap();
    }
    let r = evaluate(
        d.dir.path(),
        &perfect,
        EvalOptions::new(MaskKind::Camera),
        &|_| {},
    )
    .unwrap();
    assert_eq!(r.confusion.miou(), Some(100.0));
    std::fs::remove_file(d.dir.path().join("pred/tok001.npz")).unwrap();
    let e = evaluate(
        d.dir.path(),
        &d.dir.path().join("pred"),
        EvalOptions::new(MaskKind::Camera),
        &|_| {},
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("tok001") && e.to_string().contains("--allow-missing"),
        "{e}"
    );
    let mut o = EvalOptions::new(MaskKind::Camera);
    o.allow_missing = true;
    let r = evaluate(d.dir.path(), &d.dir.path().join("pred"), o, &|_| {}).unwrap();
    assert_eq!(
        (r.frames, r.missing.clone()),
        (2, vec!["tok001".to_string()])
    );
}

#[test]
fn rayiou_of_a_perfect_prediction_is_100() {
    let d = dataset(1);
    let gt = d.dir.path().join("gts/scene-0000/tok000/labels.npz");
    let mut o = EvalOptions::new(MaskKind::Camera);
    o.ray_iou = Some(RayConvention::SparseOcc);
    let r = evaluate(&gt, &gt, o, &|_| {}).unwrap();
    let rays = r.ray_iou.unwrap();
    assert_eq!(rays.ray_iou(), Some(100.0));
    // Random occupancy stops most rays within the grid: many rays are scored.
    assert!(rays.gt.iter().sum::<u64>() > 10_000);
}

#[test]
fn the_confusion_plot_shades_each_cell_by_its_share_of_the_row() {
    use occ3d_core::eval::plot::{Layout, shade};
    // Two frames whose hand-counted confusion is known: of the car voxels, 3 predicted car and
    // 1 truck; every other voxel right.
    let dir = temp_dir("eval-plot");
    let grid = occ3d_core::GridSpec::OCC3D_NUSCENES;
    let (gt_dir, pred_dir) = (dir.path().join("gt/s/tok"), dir.path().join("pred"));
    std::fs::create_dir_all(&gt_dir).unwrap();
    std::fs::create_dir_all(&pred_dir).unwrap();
    let mut gt = OccLabel::empty(grid, occ3d_core::Flavour::Nuscenes);
    gt.mask_camera = Dense3::filled(grid.dims, 1);
    gt.mask_lidar = Dense3::filled(grid.dims, 1);
    let sem = gt.semantics.as_mut_slice();
    sem[..4].fill(4);
    sem[4..10].fill(11);
    let mut pred = gt.semantics.clone().into_vec();
    pred[3] = 10;
    save_label(gt_dir.join("labels.npz"), &gt).unwrap();
    let array = NpyArray::new(DType::U8, vec![200, 200, 16], pred).unwrap();
    write_npz(pred_dir.join("tok.npz"), &[("semantics", &array)]).unwrap();
    let plots = dir.path().join("plots");
    crate::common::studio_ok(&[
        "eval",
        "--gt",
        dir.path().join("gt").to_str().unwrap(),
        "--pred",
        pred_dir.to_str().unwrap(),
        "--plot",
        plots.to_str().unwrap(),
    ]);
    let image = occ3d_core::io::image::decode_image(&plots.join("confusion.png"), "plot")
        .unwrap()
        .to_rgb8();
    let names: Vec<String> = occ3d_core::taxonomy::OCC3D_NUSCENES
        .classes
        .iter()
        .map(|c| c.name.to_string())
        .collect();
    let layout = Layout::of(&names);
    assert_eq!(
        (image.width(), image.height()),
        (layout.width, layout.height)
    );
    // A cell's colour, read just inside its corner (away from the grid lines and the text).
    let cell = |gt: usize, pred: usize| {
        let (x, y) = layout.cell_origin(gt, pred);
        image.get_pixel(x + 3, y + 3).0
    };
    assert_eq!(cell(4, 4), shade(0.75), "car as car");
    assert_eq!(cell(4, 10), shade(0.25), "car as truck");
    assert_eq!(cell(11, 11), shade(1.0), "driveable surface");
    assert_eq!(cell(10, 4), shade(0.0), "no truck in the ground truth");
    assert_eq!(cell(17, 17), shade(1.0), "free");
}
