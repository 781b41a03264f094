//! The connected component of one voxel: a seeded flood fill over 26-connected voxels of the
//! seed's class (the "relabel the clicked component" tool), touching only that component.

use crate::grid::Dense3;

/// Flat indices, ascending, of the 26-connected voxels of `semantics` that share the class of
/// voxel `seed` and are connected to it.
pub fn connected_component(semantics: &Dense3<u8>, seed: usize) -> Vec<u32> {
    let [nx, ny, nz] = semantics.dims();
    let sem = semantics.as_slice();
    let class = sem[seed];
    // One bit per voxel: 20 MB on the 164M-voxel Waymo fine grid, whatever the component size.
    let mut seen = vec![0u64; sem.len().div_ceil(64)];
    let mut mark = |g: usize| {
        let (word, bit) = (g / 64, 1u64 << (g % 64));
        let fresh = seen[word] & bit == 0;
        seen[word] |= bit;
        fresh
    };
    mark(seed);
    let mut stack = vec![seed];
    let mut out = Vec::new();
    while let Some(f) = stack.pop() {
        out.push(f as u32);
        let (i, j, k) = (f / (ny * nz), f / nz % ny, f % nz);
        for a in i.saturating_sub(1)..=(i + 1).min(nx - 1) {
            for b in j.saturating_sub(1)..=(j + 1).min(ny - 1) {
                for c in k.saturating_sub(1)..=(k + 1).min(nz - 1) {
                    let g = (a * ny + b) * nz + c;
                    if sem[g] == class && mark(g) {
                        stack.push(g);
                    }
                }
            }
        }
    }
    out.sort_unstable();
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::general_objects::general_objects;
    use crate::rng::Rng;

    #[test]
    fn equals_the_component_that_labelling_every_component_finds() {
        let mut r = Rng::new(11);
        let dims = [12, 9, 5];
        let data = (0..dims.iter().product::<usize>())
            .map(|_| if r.f64() < 0.3 { 2 } else { 17 })
            .collect();
        let sem = Dense3::from_vec(dims, data).unwrap();
        let ids = general_objects(&sem, 2, 1).unwrap();
        for seed in (0..sem.len()).filter(|&f| sem.as_slice()[f] == 2) {
            let id = ids.as_slice()[seed];
            let want: Vec<u32> = (0..sem.len())
                .filter(|&f| ids.as_slice()[f] == id)
                .map(|f| f as u32)
                .collect();
            assert_eq!(connected_component(&sem, seed), want, "seed {seed}");
        }
        // A free seed gives the free region around it: the tool refuses free seeds itself.
        assert!(!connected_component(&sem, 0).is_empty());
    }
}
