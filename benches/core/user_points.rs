//! A user's points through `visibility`: the aggregated cloud of 2,000,000 rays, grouped by
//! sweep as generated and the same rays shuffled [cast within 1.2x of each other, identical
//! masks], and reading them from two `.npy` files against reading the files' bytes [<= 30 ms
//! for two 24 MB float32 files, warm].

use glam::Vec3;
use occ3d_core::GridSpec;
use occ3d_core::io::point_array::read_point_array;
use occ3d_core::taxonomy::OCC3D_NUSCENES;
use occ3d_core::visibility::{LidarRays, lidar_visibility};

use crate::fixtures::{aggregated_cloud, shuffled_cloud, write_points};
use crate::timing::{interleaved_ms, report_variants};

pub fn run() {
    let cloud = aggregated_cloud(2_000_000);
    let (s_points, s_origins, s_labels) = shuffled_cloud(&cloud, 7);
    let (points, origins, labels) = cloud;
    let sweeps = 1 + origins.windows(2).filter(|w| w[0] != w[1]).count();
    let grid = GridSpec::OCC3D_NUSCENES;
    let cast = |points: &[Vec3], origins: &[Vec3], labels: &[u8]| {
        let rays = LidarRays {
            points,
            origins,
            labels,
        };
        lidar_visibility(&grid, &OCC3D_NUSCENES, rays, Default::default()).unwrap()
    };
    assert!(
        cast(&points, &origins, &labels) == cast(&s_points, &s_origins, &s_labels),
        "the shuffled cloud's masks differ"
    );
    let runs = 7;
    let times = interleaved_ms(
        runs,
        &mut [
            &mut || {
                cast(&points, &origins, &labels);
            },
            &mut || {
                cast(&s_points, &s_origins, &s_labels);
            },
        ],
    );
    report_variants(
        &format!("lidar_visibility of 2,000,000 rays in {sweeps} sweeps, identical masks:"),
        runs,
        &[("grouped by origin", times[0]), ("shuffled", times[1])],
    );
    let dir = tempfile::tempdir().unwrap();
    let files = [("points.npy", &s_points), ("origins.npy", &s_origins)]
        .map(|(name, values)| write_points(dir.path(), name, values));
    let times = interleaved_ms(
        runs,
        &mut [
            &mut || {
                for f in &files {
                    std::fs::read(f).unwrap();
                }
            },
            &mut || {
                for f in &files {
                    read_point_array(f).unwrap();
                }
            },
        ],
    );
    report_variants(
        "reading two 2,000,000 x 3 float32 .npy files (24 MB each), warm:",
        runs,
        &[
            ("their bytes (std::fs::read)", times[0]),
            ("read_point_array", times[1]),
        ],
    );
}
