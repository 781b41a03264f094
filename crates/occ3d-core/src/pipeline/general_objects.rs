//! Stage 9, general objects (paper Appendix "General Objects"): the occupied voxels of the
//! `others` class are grouped into instances by 3D connected components with 26-connectivity
//! (voxels touching by a face, an edge or a corner belong together). Components are numbered
//! 1, 2, ... in the order of their first voxel in C order; 0 means no instance. Components
//! smaller than `general_objects.min_voxels` get 0.

use crate::error::{Error, Result};
use crate::grid::Dense3;
use crate::grid::bits::VoxelBits;
use crate::grid::flood::flood_fill_26;

/// Instance ids of the connected components of voxels equal to `class`.
pub fn general_objects(
    semantics: &Dense3<u8>,
    class: u8,
    min_voxels: usize,
) -> Result<Dense3<u16>> {
    let sem = semantics.as_slice();
    let mut ids = vec![0u16; sem.len()];
    let mut visited = VoxelBits::new(sem.len());
    let mut next: u32 = 1;
    let mut members = Vec::new();
    for start in 0..sem.len() {
        if sem[start] != class || visited.contains(start) {
            continue;
        }
        members.clear();
        let inside = |g: usize| sem[g] == class;
        flood_fill_26(semantics.dims(), start, inside, &mut visited, &mut members);
        if members.len() < min_voxels {
            continue;
        }
        let id = u16::try_from(next).map_err(|_| {
            Error::Invalid(
                "more than 65535 general-object instances: they do not fit uint16".into(),
            )
        })?;
        for &m in &members {
            ids[m] = id;
        }
        next += 1;
    }
    Ok(Dense3::from_vec(semantics.dims(), ids).expect("same dims"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    /// Reference: repeated relaxation of the minimum start index over 26-neighbours.
    fn reference(sem: &Dense3<u8>, class: u8) -> Vec<usize> {
        let [_, ny, nz] = sem.dims();
        let s = sem.as_slice();
        let mut root: Vec<usize> = (0..s.len()).collect();
        loop {
            let mut changed = false;
            for f in 0..s.len() {
                if s[f] != class {
                    continue;
                }
                let (i, j, k) = (f / (ny * nz), f / nz % ny, f % nz);
                for g in 0..s.len() {
                    let (a, b, c) = (g / (ny * nz), g / nz % ny, g % nz);
                    let near = i.abs_diff(a) <= 1 && j.abs_diff(b) <= 1 && k.abs_diff(c) <= 1;
                    if near && s[g] == class && root[g] < root[f] {
                        root[f] = root[g];
                        changed = true;
                    }
                }
            }
            if !changed {
                return root;
            }
        }
    }

    #[test]
    fn components_match_a_brute_force_reference() {
        let mut r = Rng::new(3);
        for density in [0.1, 0.25, 0.4] {
            let data: Vec<u8> = (0..6 * 7 * 5)
                .map(|_| if r.f64() < density { 0 } else { 17 })
                .collect();
            let sem = Dense3::from_vec([6, 7, 5], data).unwrap();
            let ids = general_objects(&sem, 0, 1).unwrap();
            let root = reference(&sem, 0);
            let s = sem.as_slice();
            for f in 0..s.len() {
                assert_eq!(ids.as_slice()[f] == 0, s[f] != 0);
                for g in 0..s.len() {
                    if s[f] == 0 && s[g] == 0 {
                        assert_eq!(ids.as_slice()[f] == ids.as_slice()[g], root[f] == root[g]);
                    }
                }
            }
        }
    }

    #[test]
    fn corner_contact_joins_and_small_components_are_dropped() {
        let mut sem = Dense3::filled([4, 4, 4], 17u8);
        sem.set([0, 0, 0], 0);
        sem.set([1, 1, 1], 0);
        sem.set([3, 3, 3], 0);
        let ids = general_objects(&sem, 0, 2).unwrap();
        assert_eq!(ids.get([0, 0, 0]), 1);
        assert_eq!(ids.get([1, 1, 1]), 1, "corner neighbours are one instance");
        assert_eq!(
            ids.get([3, 3, 3]),
            0,
            "a lone voxel is below min_voxels = 2"
        );
    }
}
