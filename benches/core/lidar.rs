//! LiDAR visibility: 2,000,000 aggregated 32-beam points into 200x200x16 at 0.4 m [<= 100 ms],
//! against the brute-force reference, at 1 and 2 threads, and into the Waymo fine grid
//! 1600x1600x64 at 0.1/0.2 m.

use crate::fixtures::aggregated_cloud;
use crate::reference_visibility;
use crate::timing::{in_pool, interleaved_ms, peak_rss_mb, report_variants};
use occ3d_core::GridSpec;
use occ3d_core::taxonomy::OCC3D_NUSCENES;
use occ3d_core::visibility::{LidarRays, lidar_visibility};

pub fn run() {
    let (points, origins, labels) = aggregated_cloud(2_000_000);
    let rays = LidarRays {
        points: &points,
        origins: &origins,
        labels: &labels,
    };
    let cores = rayon::current_num_threads();
    for (name, grid, runs) in [
        ("200x200x16 @ 0.4 m", GridSpec::OCC3D_NUSCENES, 7),
        ("1600x1600x64 @ 0.1/0.2 m", GridSpec::OCC3D_WAYMO_FINE, 3),
    ] {
        let free = OCC3D_NUSCENES.free_id();
        let current =
            || lidar_visibility(&grid, &OCC3D_NUSCENES, rays, Default::default()).unwrap();
        let got = current();
        let want = reference_visibility::lidar(&grid, free, &points, &origins, &labels);
        assert!(
            got.state.as_slice() == want.0 && got.label.as_slice() == want.1,
            "lidar_visibility differs from the reference on {name}"
        );
        let occupied = got.state.as_slice().iter().filter(|&&s| s == 2).count();
        drop((got, want));
        // Before the reference has run: its per-thread byte maps would set the peak.
        if let Some(mb) = peak_rss_mb() {
            println!("lidar_visibility {name}: peak RSS of the process so far {mb:.0} MB");
        }
        let times = interleaved_ms(
            runs,
            &mut [
                &mut || {
                    reference_visibility::lidar(&grid, free, &points, &origins, &labels);
                },
                &mut || {
                    current();
                },
                &mut || {
                    in_pool(1, current);
                },
            ],
        );
        let (reference, now, sequential) = (times[0], times[1], times[2]);
        let what = format!(
            "lidar_visibility {name}, {} points, {occupied} occupied voxels, identical to the reference:",
            points.len()
        );
        report_variants(
            &what,
            runs,
            &[
                ("reference (before the speed-ups)", reference),
                (&format!("current, {cores} threads"), now),
                ("current, 1 thread", sequential),
            ],
        );
    }
}
