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
// A brick's occupancy is one 64-bit mask, and a run of its codes along z one 32-bit word.
const _: () = assert!(BRICK == 4);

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
    /// The occupancy mask of each stored brick, in pool order: bit `l` is set where local voxel
    /// `l` holds a non-zero code. The ray march tests these bits instead of reading a code per
    /// voxel, and reads the code only of the voxel it stops in.
    pub masks: Vec<u64>,
}

/// One brick's codes as the pool stores them, and its occupancy mask (see [`Bricks::masks`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Brick {
    /// The pool words.
    pub words: [u32; WORDS_PER_BRICK],
    /// Bit `l` set where local voxel `l` is not 0.
    pub mask: u64,
}

/// Brick `b` (C-order brick index) of `codes`; `None` when all its voxels are 0. With 4 voxels
/// per edge, word `x * BRICK + y` is the brick's run of 4 codes along z, read as one
/// little-endian word.
pub fn brick_words(codes: &Dense3<u8>, b: usize) -> Option<Brick> {
    let d = codes.dims();
    let dims = d.map(|n| n.div_ceil(BRICK));
    let (bx, by, bz) = (
        b / (dims[1] * dims[2]),
        (b / dims[2]) % dims[1],
        b % dims[2],
    );
    let c = codes.as_slice();
    let depth = BRICK.min(d[2] - bz * BRICK);
    let mut words = [0u32; WORDS_PER_BRICK];
    let mut mask = 0u64;
    for lx in 0..BRICK.min(d[0] - bx * BRICK) {
        for ly in 0..BRICK.min(d[1] - by * BRICK) {
            let start = ((bx * BRICK + lx) * d[1] + by * BRICK + ly) * d[2] + bz * BRICK;
            let mut run = [0u8; BRICK];
            run[..depth].copy_from_slice(&c[start..start + depth]);
            let w = lx * BRICK + ly;
            words[w] = u32::from_le_bytes(run);
            mask |= (nonzero_bytes(words[w]) as u64) << (BRICK * w);
        }
    }
    (mask != 0).then_some(Brick { words, mask })
}

/// Bit `i` set where byte `i` of `w` is not zero.
fn nonzero_bytes(w: u32) -> u32 {
    let high = (((w & 0x7f7f_7f7f) + 0x7f7f_7f7f) | w) & 0x8080_8080;
    ((high >> 7) & 1) | ((high >> 14) & 2) | ((high >> 21) & 4) | ((high >> 28) & 8)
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
        // Masks first (8 bytes per brick), then each stored brick's words straight into its
        // slot: no grid-sized vector of whole bricks.
        let words_of = |b: usize| brick_words(codes, b).unwrap_or_default();
        let all_masks: Vec<u64> = (0..dims[0] * dims[1] * dims[2])
            .into_par_iter()
            .map(|b| words_of(b).mask)
            .collect();
        let mut table = vec![0u32; all_masks.len()];
        let mut stored = Vec::new();
        for (b, &mask) in all_masks.iter().enumerate() {
            if mask != 0 {
                stored.push(b);
                table[b] = stored.len() as u32;
            }
        }
        let mut pool = vec![0u32; stored.len() * WORDS_PER_BRICK];
        pool.par_chunks_mut(WORDS_PER_BRICK)
            .zip(&stored)
            .for_each(|(slot, &b)| slot.copy_from_slice(&words_of(b).words));
        let masks = stored.iter().map(|&b| all_masks[b]).collect();
        Bricks {
            dims,
            table,
            pool,
            masks,
        }
    }

    /// Stored bricks.
    pub fn stored(&self) -> usize {
        self.pool.len() / WORDS_PER_BRICK
    }

    /// The occupancy mask of brick table entry `id`: 0 for an empty brick (id 0).
    pub fn mask(&self, id: u32) -> u64 {
        id.checked_sub(1)
            .map_or(0, |slot| self.masks[slot as usize])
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
    fn nonzero_bytes_finds_every_byte() {
        for w in [
            0u32,
            1,
            0x80,
            0xff,
            0x100,
            0x0100_0000,
            0x8000_0000,
            0x0101_0101,
            0x7f00_ff00,
        ] {
            let want = (0..4).fold(0, |m, i| m | u32::from((w >> (8 * i)) & 0xff != 0) << i);
            assert_eq!(nonzero_bytes(w), want, "{w:#x}");
        }
    }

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
                    let code = codes.get([i, j, k]);
                    assert_eq!(b.code([i, j, k]), code);
                    let brick = ((i / BRICK) * b.dims[1] + j / BRICK) * b.dims[2] + k / BRICK;
                    let id = b.table[brick];
                    let l = ((i % BRICK) * BRICK + j % BRICK) * BRICK + k % BRICK;
                    let bit = b.mask(id) >> l & 1 == 1;
                    assert_eq!(bit, code != 0, "occupancy bit of {:?}", [i, j, k]);
                }
            }
        }
        let empty = Bricks::build(&Dense3::filled([16, 16, 16], 0));
        assert_eq!(empty.stored(), 0);
    }
}
