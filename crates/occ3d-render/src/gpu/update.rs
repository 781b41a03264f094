//! Rewriting the bricks of a few changed voxels in place (an edit), instead of uploading the
//! whole grid again: each touched brick's pool words and table entry (its occupancy mask) are
//! rewritten, a brick that becomes
//! non-empty takes a free slot of the pool's last layer, and one that becomes empty keeps its
//! slot (drawn as empty voxels). When no slot is free the caller uploads the grid.

use occ3d_core::error::Result;
use occ3d_core::grid::Dense3;

use super::packing::table_entry;
use super::{Gpu, VoxelRenderer};
use crate::bricks::{Brick, WORDS_PER_BRICK, brick_words, bricks_of};

/// The CPU side of the uploaded bricks.
pub(super) struct Resident {
    /// Bricks per axis.
    pub dims: [usize; 3],
    /// The brick table, C order (0 = empty, else 1 + pool slot).
    pub table: Vec<u32>,
    /// Pool slots in use.
    pub stored: usize,
    /// Pool slots the texture has.
    pub capacity: usize,
    pub table_texture: wgpu::Texture,
    pub pool_texture: wgpu::Texture,
}

impl VoxelRenderer {
    /// Brings the uploaded grid up to `codes`, which differ from what was uploaded only at the
    /// flat indices `voxels`. Returns `false`, changing nothing, when that cannot be done in place
    /// (nothing uploaded, other dimensions, no free pool slot): upload `codes` instead.
    pub fn update_voxels(&mut self, gpu: &Gpu, codes: &Dense3<u8>, voxels: &[u32]) -> Result<bool> {
        let Some(scene) = self.scene.as_mut() else {
            return Ok(false);
        };
        let [pw, ph] = scene.pool_size;
        let r = &mut scene.bricks;
        if codes.dims() != scene.grid.dims || !(pw as usize).is_multiple_of(WORDS_PER_BRICK) {
            return Ok(false);
        }
        let touched: Vec<(usize, Option<Brick>)> = bricks_of(codes.dims(), voxels)
            .into_iter()
            .map(|b| (b, brick_words(codes, b)))
            .collect();
        let new = touched
            .iter()
            .filter(|(b, w)| r.table[*b] == 0 && w.is_some())
            .count();
        if r.stored + new > r.capacity {
            return Ok(false);
        }
        let one = |width| wgpu::Extent3d {
            width,
            height: 1,
            depth_or_array_layers: 1,
        };
        let [_, by, bz] = r.dims;
        for (b, brick) in touched {
            if r.table[b] == 0 {
                if brick.is_none() {
                    continue;
                }
                r.stored += 1;
                r.table[b] = r.stored as u32;
            }
            let Brick { words, mask } = brick.unwrap_or_default();
            let texel = [
                (b / (by * bz)) as u32,
                ((b / bz) % by) as u32,
                (b % bz) as u32,
            ];
            let entry = table_entry(r.table[b], mask);
            let entry = bytemuck::cast_slice(&entry);
            gpu.write_texture(&r.table_texture, texel, entry, (16, 1), one(1));
            let linear = (r.table[b] as usize - 1) as u32 * WORDS_PER_BRICK as u32;
            let texel = [linear % pw, (linear / pw) % ph, linear / (pw * ph)];
            let bytes = bytemuck::cast_slice(&words);
            gpu.write_texture(
                &r.pool_texture,
                texel,
                bytes,
                (pw * 4, 1),
                one(WORDS_PER_BRICK as u32),
            );
        }
        Ok(true)
    }
}
