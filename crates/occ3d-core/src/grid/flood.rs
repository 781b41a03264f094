//! 26-connected flood fill on a dense grid (voxels touching by a face, an edge or a corner are
//! connected), with one bit per voxel to mark what was reached: the general-object stage labels
//! every component with it, the editor's component tool one.

use super::bits::VoxelBits;

/// Appends to `out` the voxels of a grid of `dims` (C order) that are 26-connected to `seed`
/// through voxels where `inside` holds, `seed` included, and marks them in `visited`. `seed`
/// must be inside and not yet visited.
pub fn flood_fill_26(
    dims: [usize; 3],
    seed: usize,
    inside: impl Fn(usize) -> bool,
    visited: &mut VoxelBits,
    out: &mut Vec<usize>,
) {
    let [nx, ny, nz] = dims;
    visited.insert(seed);
    let mut stack = vec![seed];
    while let Some(f) = stack.pop() {
        out.push(f);
        let (i, j, k) = (f / (ny * nz), f / nz % ny, f % nz);
        for a in i.saturating_sub(1)..=(i + 1).min(nx - 1) {
            for b in j.saturating_sub(1)..=(j + 1).min(ny - 1) {
                for c in k.saturating_sub(1)..=(k + 1).min(nz - 1) {
                    let g = (a * ny + b) * nz + c;
                    if inside(g) && visited.insert(g) {
                        stack.push(g);
                    }
                }
            }
        }
    }
}
