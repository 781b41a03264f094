//! A user's points through `visibility`: the aggregated cloud of 2,000,000 rays, grouped by
//! sweep as generated and the same rays shuffled [cast within 1.2x of each other, identical
//! masks], and reading them from two `.npy` files against reading the files' bytes [<= 30 ms
//! for two 24 MB float32 files, warm].

use std::path::Path;

use glam::Vec3;
use occ3d_core::GridSpec;
use occ3d_core::io::npy::{DType, NpyArray};
use occ3d_core::io::point_array::read_point_array;
use occ3d_core::rng::Rng;
use occ3d_core::taxonomy::OCC3D_NUSCENES;
use occ3d_core::visibility::{LidarRays, lidar_visibility};

use crate::fixtures::aggregated_cloud;
use crate::timing::{interleaved_ms, report_variants};

pub fn run() {
    let (points, origins, labels) = aggregated_cloud(2_000_000);
    let sweeps = 1 + origins.windows(2).filter(|w| w[0] != w[1]).count();
    let mut order: Vec<usize> = (0..points.len()).collect();
    Rng::new(7).shuffle(&mut order);
    let shuffled = |v: &[Vec3]| order.iter().map(|&i| v[i]).collect::<Vec<_>>();
    let (s_points, s_origins) = (shuffled(&points), shuffled(&origins));
    let s_labels: Vec<u8> = order.iter().map(|&i| labels[i]).collect();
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

fn write_points(dir: &Path, name: &str, values: &[Vec3]) -> std::path::PathBuf {
    let bytes: Vec<u8> = values
        .iter()
        .flat_map(|v| v.to_array())
        .flat_map(f32::to_le_bytes)
        .collect();
    let array = NpyArray::new(DType::F32, vec![values.len(), 3], bytes).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, array.to_npy_bytes()).unwrap();
    path
}
