//! Stage 7b, one-voxel gaps: a free voxel between two voxels of the same class on opposite
//! faces takes that class: either side in x or y, or above and below for the classes that are
//! not ground (a voxel between two ground layers is not ground). On a vertical surface far
//! away, LiDAR rings lie more than a voxel apart and graze past the voxels between them; on the
//! thin side of an object the returns of two scan lines miss the voxel between; on the ground,
//! a fit left out between two fitted cells. The gaps are found on the labels as they were
//! before any is filled, axis z first, then x, then y, so the result does not depend on the
//! order voxels are visited in.

use crate::grid::Dense3;

use super::ground::GroundClasses;

/// Fills the one-voxel gaps of `semantics` in place; returns how many voxels were filled.
pub fn fill_gaps(semantics: &mut Dense3<u8>, free: u8, ground: GroundClasses) -> usize {
    let dims = semantics.dims();
    let before = semantics.as_slice().to_vec();
    let strides = [dims[1] * dims[2], dims[2], 1];
    let fills = |s: u8, axis: usize| s != free && (axis != 2 || !ground.contains(s));
    let mut filled = 0;
    for (f, s) in semantics.as_mut_slice().iter_mut().enumerate() {
        if *s != free {
            continue;
        }
        let ijk = crate::grid::unflat(dims, f);
        let class = [2, 0, 1].into_iter().find_map(|axis| {
            let inner = ijk[axis] > 0 && ijk[axis] + 1 < dims[axis];
            let (lo, hi) = inner.then(|| (before[f - strides[axis]], before[f + strides[axis]]))?;
            (lo == hi && fills(lo, axis)).then_some(lo)
        });
        if let Some(class) = class {
            *s = class;
            filled += 1;
        }
    }
    filled
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::taxonomy::OCC3D_NUSCENES;

    const FREE: u8 = 17;

    fn filled(dims: [usize; 3], set: &[([usize; 3], u8)]) -> (usize, Dense3<u8>) {
        let mut sem = Dense3::filled(dims, FREE);
        for &(ijk, class) in set {
            sem.set(ijk, class);
        }
        let n = fill_gaps(&mut sem, FREE, GroundClasses::of(&OCC3D_NUSCENES));
        (n, sem)
    }

    #[test]
    fn a_voxel_between_two_of_one_class_is_filled_along_every_axis() {
        let (car, wall) = (4, 15);
        // A wall with a gap in z, a car with a gap in x, another wall with a gap in y.
        let (n, sem) = filled(
            [6, 6, 6],
            &[
                ([1, 1, 1], wall),
                ([1, 1, 3], wall),
                ([2, 4, 4], car),
                ([4, 4, 4], car),
                ([4, 1, 2], wall),
                ([4, 3, 2], wall),
            ],
        );
        assert_eq!(n, 3);
        assert_eq!(sem.get([1, 1, 2]), wall);
        assert_eq!(sem.get([3, 4, 4]), car);
        assert_eq!(sem.get([4, 2, 2]), wall);
    }

    #[test]
    fn different_classes_ground_wide_gaps_and_filled_voxels_are_left() {
        let (car, wall, road) = (4, 15, 11);
        // Ground fills in x and y only.
        let (n, sem) = filled([3, 3, 3], &[([0, 1, 1], road), ([2, 1, 1], road)]);
        assert_eq!((n, sem.get([1, 1, 1])), (1, road));
        let (n, sem) = filled(
            [6, 6, 6],
            &[
                // Two classes either side.
                ([1, 1, 1], wall),
                ([1, 1, 3], car),
                // Ground above and below.
                ([3, 1, 0], road),
                ([3, 1, 2], road),
                // Two voxels apart.
                ([1, 4, 1], wall),
                ([1, 4, 4], wall),
                // The middle voxel is occupied already, by another class.
                ([4, 4, 1], car),
                ([4, 4, 2], wall),
                ([4, 4, 3], car),
            ],
        );
        assert_eq!(n, 0);
        assert_eq!(sem.get([4, 4, 2]), wall);
        // A gap filled is not a neighbour for another: only what was there counts. (0, 0, 1) is
        // filled in z; (1, 0, 1), between it and a wall in x, is not.
        let set = [([0, 0, 0], wall), ([0, 0, 2], wall), ([2, 0, 1], wall)];
        let (n, sem) = filled([3, 1, 3], &set);
        assert_eq!((n, sem.get([0, 0, 1]), sem.get([1, 0, 1])), (1, wall, FREE));
    }
}
