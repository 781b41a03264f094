//! Selections: evaluating a lasso with a class filter and relabelling what it holds, on the
//! 200x200x16 real sample [<= 50 ms each] and on a 1600x1600x64 fine grid [<= 500 ms each],
//! in the keyframe it was drawn in and in another keyframe of the scene (through the poses).

use std::f64::consts::TAU;
use std::path::Path;

use glam::{DQuat, DVec3};

use crate::fixtures::waymo_fine_street_label;
use crate::timing::median_ms;
use occ3d_core::OccLabel;
use occ3d_core::edit::EditSession;
use occ3d_core::edit::selection::{Combine, Region, SelectFilter, Selection, Shape};
use occ3d_core::edit::selection_op::SelectionOp;
use occ3d_core::geometry::Pose;
use occ3d_core::io::load_label;

/// A 24-corner lasso, a lumpy ring of radius 10-16 m around (8, 6) m, over every height.
fn lasso(classes: Vec<u8>) -> Selection {
    let polygon = (0..24)
        .map(|n| {
            let a = n as f64 / 24.0 * TAU;
            let r = if n % 2 == 0 { 16.0 } else { 10.0 };
            [8.0 + r * a.cos(), 6.0 + r * a.sin()]
        })
        .collect();
    let mut s = Selection {
        filter: SelectFilter {
            classes: Some(classes),
            ..SelectFilter::default()
        },
        ..Selection::default()
    };
    s.push(Shape {
        region: Region::Prism {
            polygon,
            z: [-10.0, 30.0],
        },
        ego_to_global: Pose::IDENTITY,
        combine: Combine::Replace,
    });
    s
}

/// Times evaluating `selection` on `label` here and from another keyframe 3 m and 4 degrees
/// away, and the relabel of what it holds (command and apply).
fn time(what: &str, label: &OccLabel, selection: &Selection, class: u8, runs: usize) {
    let here = Pose::IDENTITY;
    let other = Pose {
        rotation: DQuat::from_rotation_z(4f64.to_radians()),
        translation: DVec3::new(3.0, 0.5, 0.0),
    };
    let mut voxels = Vec::new();
    let (same, _) = median_ms(runs, || voxels = selection.voxels(label, &here));
    let (moved, _) = median_ms(runs, || {
        selection.voxels(label, &other);
    });
    let mut edited = label.clone();
    let mut session = EditSession::new();
    let (relabel, _) = median_ms(runs, || {
        let command = SelectionOp::Relabel(class)
            .command(&edited, &voxels)
            .unwrap();
        session.apply(&mut edited, "bench", command).unwrap();
        session.undo(&mut edited);
    });
    println!(
        "selection: {what}: lasso + class filter ({} voxels) median {same:.1} ms in its keyframe, \
         {moved:.1} ms from another keyframe; relabel (command, apply, undo) median {relabel:.1} ms \
         ({runs} runs)",
        voxels.len()
    );
}

pub fn run(sample: &Path) {
    let label = load_label(sample).unwrap();
    // manmade and vegetation.
    time(
        "200x200x16 real sample",
        &label,
        &lasso(vec![15, 16]),
        11,
        15,
    );
    let fine = waymo_fine_street_label();
    // Waymo building and vegetation.
    time("1600x1600x64 fine grid", &fine, &lasso(vec![10, 11]), 13, 5);
}
