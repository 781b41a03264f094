//! Why a voxel is observed, against the masks it explains: on the bundled generated keyframes,
//! the LiDAR rays rebuilt from the source scene explain a voxel as observed exactly when its
//! `mask_lidar` bit is set (every voxel, through the rays' traversals; the explanation itself on
//! random, observed and border voxels), and the cameras' explanation says seen exactly where
//! `mask_camera` is set within the LiDAR mask (on the same voxels).

use std::path::Path;

use occ3d_core::inspect::Source;
use occ3d_core::inspect::lidar_probe::{KeyframeLidar, SceneStages};
use occ3d_core::inspect::probe::camera_report;
use occ3d_core::io::load_label;
use occ3d_core::raycast::VoxelRay;
use occ3d_core::rng::Rng;

#[test]
fn the_explanations_agree_with_the_masks_on_the_bundled_keyframes() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("sample-scenes/synth-0001-occ3d");
    let source = Source::open(&root).unwrap();
    let mut r = Rng::new(23);
    let mut sampled = 0;
    let mut camera_seen = 0;
    // The scene's per-sequence stages are made once and reused for its other keyframes.
    let mut stages = SceneStages::default();
    for (index, frame) in source.frames.iter().enumerate() {
        let label = load_label(&frame.label).unwrap();
        let rays = KeyframeLidar::of_frame_with(&source, index, &mut stages)
            .unwrap()
            .unwrap();
        assert_eq!(*rays.grid(), label.grid);
        let mask = label.mask_lidar.as_slice();
        let g = label.grid;
        // Every voxel: each ray's traversal from its point back to its origin (as the
        // explanation casts it; points outside the grid cast none) and each sample's voxel,
        // marked over the grid, give the mask.
        let mut reached = vec![false; g.len()];
        let cast = rays.rays();
        for (p, o) in cast.points.iter().zip(cast.origins) {
            let Some(ijk) = g.voxel_of(p.as_dvec3()) else {
                continue;
            };
            reached[g.flat(ijk)] = true;
            VoxelRay::new(&g, p.as_dvec3(), o.as_dvec3()).for_each_flat(|f| {
                reached[f] = true;
                true
            });
        }
        for s in rays.samples() {
            if let Some(ijk) = g.voxel_of(s.as_dvec3()) {
                reached[g.flat(ijk)] = true;
            }
        }
        let wrong = (0..g.len())
            .filter(|&v| reached[v] != (mask[v] == 1))
            .count();
        assert_eq!(
            wrong, 0,
            "keyframe {index}: voxels whose rays disagree with mask_lidar"
        );
        let shown = source.load(index).unwrap();
        let stride = source.camera_pixel_stride();
        // Observed and unobserved voxels at random, and unobserved ones beside observed ones
        // (where an off-by-one voxel in the traversal would show).
        let (mut observed, mut unobserved, mut border) = (Vec::new(), Vec::new(), Vec::new());
        while observed.len() < 25 || unobserved.len() < 25 || border.len() < 25 {
            let v = r.below(g.len() as u64) as usize;
            let [i, j, k] = g.unflat(v);
            let beside_observed = [[1i64, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]]
                .iter()
                .any(|d| {
                    let n = [i as i64 + d[0], j as i64 + d[1], k as i64 + d[2]];
                    g.contains(n) && mask[g.flat(n.map(|c| c as usize))] == 1
                });
            let bucket = match (mask[v], beside_observed) {
                (1, _) => &mut observed,
                (_, true) => &mut border,
                _ => &mut unobserved,
            };
            if bucket.len() < 25 {
                bucket.push(v);
            }
        }
        let mut counts = [0usize; 3];
        for v in observed.iter().chain(&unobserved).chain(&border) {
            let report = rays.report(*v).unwrap();
            assert_eq!(
                report.observed(),
                mask[*v] == 1,
                "keyframe {index} voxel {:?}: {}",
                g.unflat(*v),
                report.line()
            );
            assert_eq!(report.observed(), reached[*v]);
            let cameras = camera_report(&shown, *v, stride);
            let seen = !cameras.seen.is_empty() && mask[*v] == 1;
            assert_eq!(
                seen,
                label.mask_camera.as_slice()[*v] == 1,
                "keyframe {index} voxel {:?}: {:?}",
                g.unflat(*v),
                cameras.lines
            );
            camera_seen += usize::from(seen);
            counts[0] += usize::from(report.hits > 0);
            counts[1] += usize::from(report.hits == 0 && report.passes > 0);
            counts[2] += usize::from(report.hits + report.passes == 0 && report.samples > 0);
            sampled += 1;
            assert!(report.rays.len() <= report.hits + report.passes);
        }
        // Both ways rays observe a voxel occur (voxels filled only by mesh or ground samples are
        // rarer and may not be drawn).
        assert!(
            counts[0] > 0 && counts[1] > 0,
            "keyframe {index}: {counts:?}"
        );
        if index == 2 {
            // Reused stages give the rays a fresh rebuild gives.
            let fresh = KeyframeLidar::of_frame(&source, index).unwrap().unwrap();
            for v in observed.iter().take(5) {
                assert_eq!(fresh.report(*v).unwrap(), rays.report(*v).unwrap());
            }
        }
    }
    assert_eq!(sampled, 4 * 75);
    assert!(
        camera_seen > 10,
        "{camera_seen} sampled voxels seen by a camera"
    );
}
