//! RayIoU's rays cast exactly (`--rayiou-exact`): float64 throughout, the start voxel the one
//! the ray runs through from its origin (the project's Amanatides-Woo traversal with its EPS
//! nudge along the ray), no step bound. Geometrically cleaner than SparseOcc's kernel, but not
//! comparable with published RayIoU figures: an origin on a voxel face, as the nuScenes LiDAR's
//! y = 0 is, starts in a different voxel.

use glam::DVec3;

use crate::grid::GridSpec;
use crate::raycast::VoxelRay;

/// Class, depth and voxel of one ray: the first non-free voxel and the distance at which the ray
/// leaves it; with no hit, free, the distance at which the ray leaves the grid (0 if it never
/// enters) and no voxel.
pub fn cast(
    grid: &GridSpec,
    semantics: &[u8],
    free: u8,
    origin: DVec3,
    dir: DVec3,
) -> (u8, f64, Option<usize>) {
    let max = grid.max();
    let reach = (0..3)
        .map(|k| (max[k] - grid.min[k]).powi(2))
        .sum::<f64>()
        .sqrt()
        * 2.0;
    let reach = reach + origin.length();
    let mut exit = 0.0;
    for v in VoxelRay::new(grid, origin, origin + dir * reach) {
        exit = v.t_exit * reach;
        if semantics[v.flat] != free {
            return (semantics[v.flat], exit, Some(v.flat));
        }
    }
    (free, exit, None)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_single_ray() {
        // 10 x 1 x 1 grid of 0.75 m voxels; a wall in voxel 6.
        let g = GridSpec {
            min: [0.0, 0.0, 0.0],
            voxel_size: [0.75; 3],
            dims: [10, 1, 1],
        };
        let free = 3u8;
        let mut gt = vec![free; 10];
        gt[6] = 1;
        let o = DVec3::new(0.5, 0.3, 0.3);
        // The ray leaves voxel 6 at x = 7 * 0.75 = 5.25, 4.75 m from the origin.
        let (label, depth, voxel) = cast(&g, &gt, free, o, DVec3::X);
        assert_eq!(voxel, Some(6));
        assert_eq!(label, 1);
        assert!((depth - 4.75).abs() < 1e-9, "{depth}");
        // Backwards the ray leaves the grid at x = 0, 0.5 m away, with no hit.
        let (label, depth, voxel) = cast(&g, &gt, free, o, -DVec3::X);
        assert_eq!(voxel, None);
        assert_eq!(label, free);
        assert!((depth - 0.5).abs() < 1e-9, "{depth}");
    }
}
