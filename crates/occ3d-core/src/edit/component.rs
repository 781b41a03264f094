//! The connected component of one voxel: a seeded flood fill over 26-connected voxels of the
//! seed's class (the "relabel the clicked component" tool), touching only that component.

use crate::grid::Dense3;
use crate::grid::bits::VoxelBits;
use crate::grid::flood::flood_fill_26;

/// Flat indices, ascending, of the 26-connected voxels of `semantics` that share the class of
/// voxel `seed` and are connected to it.
pub fn connected_component(semantics: &Dense3<u8>, seed: usize) -> Vec<u32> {
    let sem = semantics.as_slice();
    let class = sem[seed];
    let mut out = Vec::new();
    let mut visited = VoxelBits::new(sem.len());
    let inside = |g: usize| sem[g] == class;
    flood_fill_26(semantics.dims(), seed, inside, &mut visited, &mut out);
    out.sort_unstable();
    out.into_iter().map(|f| f as u32).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    /// Reference: grow the seed's set by every same-class voxel within one step on each axis of
    /// a member, until nothing joins.
    fn grown(sem: &Dense3<u8>, seed: usize) -> Vec<u32> {
        let [_, ny, nz] = sem.dims();
        let s = sem.as_slice();
        let ijk = |f: usize| [f / (ny * nz), f / nz % ny, f % nz];
        let mut member = vec![false; s.len()];
        member[seed] = true;
        loop {
            let mut changed = false;
            for g in 0..s.len() {
                if s[g] != s[seed] || member[g] {
                    continue;
                }
                let touches = (0..s.len())
                    .any(|f| member[f] && (0..3).all(|a| ijk(f)[a].abs_diff(ijk(g)[a]) <= 1));
                if touches {
                    member[g] = true;
                    changed = true;
                }
            }
            if !changed {
                return (0..s.len())
                    .filter(|&f| member[f])
                    .map(|f| f as u32)
                    .collect();
            }
        }
    }

    #[test]
    fn equals_growing_the_seed_by_brute_force() {
        let mut r = Rng::new(11);
        let dims = [6, 5, 4];
        let data = (0..dims.iter().product::<usize>())
            .map(|_| if r.f64() < 0.3 { 2 } else { 17 })
            .collect();
        let sem = Dense3::from_vec(dims, data).unwrap();
        for seed in 0..sem.len() {
            assert_eq!(
                connected_component(&sem, seed),
                grown(&sem, seed),
                "seed {seed}"
            );
        }
    }
}
