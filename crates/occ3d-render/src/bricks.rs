//! Sparse bricks for large grids: the grid is cut into 4 x 4 x 4 bricks (measured faster than
//! 8^3 on lavapipe, as more empty space is skipped per fetch); a brick table holds for each
//! brick 0 (nothing drawn inside: skipped by the ray march) or 1 + its slot in a pool that
//! stores only the non-empty bricks, four display codes per 32-bit word. GPU memory grows with
//! the occupied bricks, not the grid, and the empty ones cost one texel each.

use rayon::prelude::*;

use occ3d_core::grid::Dense3;

/// Brick edge in voxels.
pub const BRICK: usize = 4;
/// 32-bit words per brick.
pub const WORDS_PER_BRICK: usize = BRICK * BRICK * BRICK / 4;

/// The brick table and pool of a grid of display codes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Bricks {
    /// Bricks per axis.
    pub dims: [usize; 3],
    /// Per brick (C order): 0 = empty, else 1 + pool slot.
    pub table: Vec<u32>,
    /// [`WORDS_PER_BRICK`] words per stored brick; code of local voxel `(x, y, z)` is byte
    /// `l % 4` of word `l / 4`, `l = (x * BRICK + y) * BRICK + z`.
    pub pool: Vec<u32>,
}

/// The words of brick `b` (C-order brick index) of `codes`; `None` when all its voxels are 0.
pub fn brick_words(codes: &Dense3<u8>, b: usize) -> Option<[u32; WORDS_PER_BRICK]> {
    let d = codes.dims();
    let dims = d.map(|n| n.div_ceil(BRICK));
    let (bx, by, bz) = (
        b / (dims[1] * dims[2]),
        (b / dims[2]) % dims[1],
        b % dims[2],
    );
    let c = codes.as_slice();
    let mut words = [0u32; WORDS_PER_BRICK];
    let mut any = false;
    for lx in 0..BRICK.min(d[0] - bx * BRICK) {
        let x = bx * BRICK + lx;
        for ly in 0..BRICK.min(d[1] - by * BRICK) {
            let y = by * BRICK + ly;
            for lz in 0..BRICK.min(d[2] - bz * BRICK) {
                let v = c[(x * d[1] + y) * d[2] + bz * BRICK + lz];
                if v != 0 {
                    any = true;
                    let l = (lx * BRICK + ly) * BRICK + lz;
                    words[l / 4] |= (v as u32) << (8 * (l % 4));
                }
            }
        }
    }
    any.then_some(words)
}

/// The bricks (C-order indices, sorted, each once) holding the voxels of `flat` indices into a
/// grid of `dims`.
pub fn bricks_of(dims: [usize; 3], flat: &[u32]) -> Vec<usize> {
    let bdims = dims.map(|n| n.div_ceil(BRICK));
    let mut out: Vec<usize> = flat
        .iter()
        .map(|&f| {
            let f = f as usize;
            let (i, j, k) = (
                f / (dims[1] * dims[2]),
                (f / dims[2]) % dims[1],
                f % dims[2],
            );
            ((i / BRICK) * bdims[1] + j / BRICK) * bdims[2] + k / BRICK
        })
        .collect();
    out.sort_unstable();
    out.dedup();
    out
}

impl Bricks {
    /// Splits `codes` into bricks (edge bricks are padded with empty voxels).
    pub fn build(codes: &Dense3<u8>) -> Bricks {
        let dims = codes.dims().map(|n| n.div_ceil(BRICK));
        let bricks: Vec<Option<[u32; WORDS_PER_BRICK]>> = (0..dims[0] * dims[1] * dims[2])
            .into_par_iter()
            .map(|b| brick_words(codes, b))
            .collect();
        let mut table = Vec::with_capacity(bricks.len());
        let mut pool = Vec::new();
        let mut next = 1u32;
        for b in bricks {
            match b {
                Some(words) => {
                    table.push(next);
                    next += 1;
                    pool.extend_from_slice(&words);
                }
                None => table.push(0),
            }
        }
        Bricks { dims, table, pool }
    }

    /// Stored bricks.
    pub fn stored(&self) -> usize {
        self.pool.len() / WORDS_PER_BRICK
    }

    /// The code of voxel `ijk` read back through the bricks (used to test the layout).
    pub fn code(&self, ijk: [usize; 3]) -> u8 {
        let b = ijk.map(|v| v / BRICK);
        let id = self.table[(b[0] * self.dims[1] + b[1]) * self.dims[2] + b[2]];
        if id == 0 {
            return 0;
        }
        let l = ((ijk[0] % BRICK) * BRICK + ijk[1] % BRICK) * BRICK + ijk[2] % BRICK;
        (self.pool[(id as usize - 1) * WORDS_PER_BRICK + l / 4] >> (8 * (l % 4))) as u8
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use occ3d_core::rng::Rng;

    #[test]
    fn bricks_store_exactly_the_codes() {
        let mut r = Rng::new(1);
        let dims = [19, 13, 9];
        let data = (0..dims.iter().product::<usize>())
            .map(|_| {
                if r.f64() < 0.05 {
                    r.below(60) as u8 + 1
                } else {
                    0
                }
            })
            .collect();
        let codes = Dense3::from_vec(dims, data).unwrap();
        let b = Bricks::build(&codes);
        assert_eq!(b.dims, dims.map(|d| d.div_ceil(BRICK)));
        for i in 0..dims[0] {
            for j in 0..dims[1] {
                for k in 0..dims[2] {
                    assert_eq!(b.code([i, j, k]), codes.get([i, j, k]));
                }
            }
        }
        let empty = Bricks::build(&Dense3::filled([16, 16, 16], 0));
        assert_eq!(empty.stored(), 0);
    }
}
