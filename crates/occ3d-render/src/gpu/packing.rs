//! Brick packing, plain CPU code: the brick table laid out as the shader reads it (x fastest,
//! one [`TableEntry`] per brick: its pool id and occupancy mask in one texel, so that the march
//! fetches one texel per brick entered and none per voxel) and the pool of stored bricks cut into the layers of a 3D texture whose layer sides are
//! powers of two (so that the shader addresses texels with shifts and masks: integer division
//! is scalarised on CPU rasterisers), checked against the adapter's 3D texture limit.

use rayon::prelude::*;

use crate::bricks::Bricks;
use occ3d_core::error::{Error, Result};

/// One `Rgba32Uint` texel of the brick table: 0 or 1 + pool slot, the occupancy mask's low and
/// high words (see [`crate::bricks::occupancy`]), and padding.
pub type TableEntry = [u32; 4];

/// The table entry of a brick with pool id `id` (0 = not stored) and occupancy `mask`.
pub fn table_entry(id: u32, mask: u64) -> TableEntry {
    [id, mask as u32, (mask >> 32) as u32, 0]
}

/// What the GPU textures hold.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Packed {
    /// Bricks per axis as texture width, height, depth (x, y, z).
    pub table_size: [u32; 3],
    /// The brick table with x fastest: entry `(z * by + y) * bx + x`.
    pub table: Vec<TableEntry>,
    /// Pool texture width, height (powers of two) and layers.
    pub pool_size: [u32; 3],
    /// The pool, zero-padded to whole layers.
    pub pool: Vec<u32>,
    /// Bricks stored.
    pub stored: usize,
}

/// Packs `bricks` for an adapter whose 3D textures are at most `max_side` texels per side.
pub fn pack(bricks: Bricks, max_side: u32) -> Result<Packed> {
    if bricks.dims.iter().any(|&d| d as u32 > max_side) {
        return Err(Error::Invalid(format!(
            "render: {:?} bricks exceed the adapter's 3D texture limit {max_side}",
            bricks.dims
        )));
    }
    let side = prev_power_of_two(max_side.clamp(1, 2048)) as usize;
    let texels = bricks.pool.len().max(1);
    let rows = texels.div_ceil(side).next_power_of_two().min(side);
    let layers = texels.div_ceil(side * rows);
    let stored = bricks.stored();
    if layers > side {
        return Err(Error::Invalid(format!(
            "render: {stored} occupied bricks exceed the adapter's 3D texture limit {side}"
        )));
    }
    let [bx, by, bz] = bricks.dims;
    // The table is C order with z fastest; the shader reads (x, y, z) texel coordinates.
    let mut table = vec![table_entry(0, 0); bricks.table.len()];
    table
        .par_chunks_mut((bx * by).max(1))
        .enumerate()
        .for_each(|(z, layer)| {
            for y in 0..by {
                for x in 0..bx {
                    let id = bricks.table[(x * by + y) * bz + z];
                    layer[y * bx + x] = table_entry(id, bricks.mask(id));
                }
            }
        });
    let mut pool = bricks.pool;
    pool.resize(side * rows * layers, 0);
    Ok(Packed {
        table_size: [bx, by, bz].map(|d| d as u32),
        table,
        pool_size: [side, rows, layers].map(|d| d as u32),
        pool,
        stored,
    })
}

/// The largest power of two not above `n` (n >= 1).
fn prev_power_of_two(n: u32) -> u32 {
    1 << (31 - n.leading_zeros())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bricks::WORDS_PER_BRICK;
    use occ3d_core::grid::Dense3;
    use occ3d_core::rng::Rng;

    fn random_bricks(dims: [usize; 3], fill: f64) -> Bricks {
        let mut r = Rng::new(7);
        let n = dims.iter().product();
        let codes = (0..n)
            .map(|_| {
                if r.f64() < fill {
                    1 + r.below(200) as u8
                } else {
                    0
                }
            })
            .collect();
        Bricks::build(&Dense3::from_vec(dims, codes).unwrap())
    }

    #[test]
    fn the_table_is_transposed_and_the_pool_padded_to_power_of_two_layers() {
        let bricks = random_bricks([37, 21, 10], 0.05);
        let p = pack(bricks.clone(), 64).unwrap();
        let [bx, by, bz] = bricks.dims;
        assert_eq!(p.table_size, [bx, by, bz].map(|d| d as u32));
        for x in 0..bx {
            for y in 0..by {
                for z in 0..bz {
                    let id = bricks.table[(x * by + y) * bz + z];
                    let entry = p.table[(z * by + y) * bx + x];
                    assert_eq!(entry[0], id);
                    let mask = entry[1] as u64 | (entry[2] as u64) << 32;
                    assert_eq!(mask, bricks.mask(id));
                    assert_eq!(mask == 0, id == 0, "stored bricks are not empty");
                }
            }
        }
        let [w, h, d] = p.pool_size;
        assert!(w.is_power_of_two() && h.is_power_of_two() && w <= 64 && h <= w);
        assert_eq!(p.pool.len(), (w * h * d) as usize);
        assert!(p.pool.len() >= bricks.pool.len());
        assert!(
            p.pool.len() < bricks.pool.len() + (w * h) as usize,
            "one partial layer at most"
        );
        assert_eq!(p.pool[..bricks.pool.len()], bricks.pool[..]);
        assert!(p.pool[bricks.pool.len()..].iter().all(|&v| v == 0));
        assert_eq!(p.stored * WORDS_PER_BRICK, bricks.pool.len());
    }

    #[test]
    fn grids_beyond_the_adapter_limit_are_refused_with_a_reason() {
        let bricks = random_bricks([40, 8, 8], 0.5);
        let e = pack(bricks.clone(), 8).unwrap_err().to_string();
        assert!(e.contains("exceed the adapter's 3D texture limit 8"), "{e}");
        // Fits the table, not the pool: 8 bricks of 16 words need 8 layers of 4 x 4 texels.
        let e = pack(random_bricks([16, 8, 4], 0.9), 4)
            .unwrap_err()
            .to_string();
        assert!(e.contains("occupied bricks exceed"), "{e}");
        assert!(pack(random_bricks([1, 1, 1], 0.0), 1).is_ok());
    }
}
