//! One bit per voxel: the voxels a flood fill reached, or a ray pass marked. 20 MB on the
//! 164M-voxel Waymo fine grid where a byte map takes 164 MB, so per-thread maps stay affordable.

use rayon::prelude::*;

/// A set of voxels of a grid of `len`, one bit each.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct VoxelBits {
    words: Vec<u64>,
    len: usize,
}

impl VoxelBits {
    /// The empty set of `len` voxels.
    pub fn new(len: usize) -> VoxelBits {
        VoxelBits {
            words: vec![0; len.div_ceil(64)],
            len,
        }
    }

    /// The voxels where `bytes` (one per voxel) is non-zero.
    pub fn of_nonzero(bytes: &[u8]) -> VoxelBits {
        let words = bytes
            .par_chunks(64)
            .map(|c| {
                c.iter()
                    .enumerate()
                    .fold(0u64, |w, (i, &b)| w | (u64::from(b != 0) << i))
            })
            .collect();
        VoxelBits {
            words,
            len: bytes.len(),
        }
    }

    /// The set of `len` voxels stored in `words`, as [`VoxelBits::words`] gives them; `None`
    /// when there are not `len.div_ceil(64)` of them.
    pub fn from_words(words: Vec<u64>, len: usize) -> Option<VoxelBits> {
        (words.len() == len.div_ceil(64)).then_some(VoxelBits { words, len })
    }

    /// The words: voxel `flat` is bit `flat % 64` of word `flat / 64`.
    pub fn words(&self) -> &[u64] {
        &self.words
    }

    /// Whether voxel `flat` is in the set.
    #[inline]
    pub fn contains(&self, flat: usize) -> bool {
        self.words[flat / 64] & (1 << (flat % 64)) != 0
    }

    /// Adds `flat`.
    #[inline]
    pub fn set(&mut self, flat: usize) {
        self.words[flat / 64] |= 1 << (flat % 64);
    }

    /// Adds `flat`; `true` when it was not in the set before.
    #[inline]
    pub fn insert(&mut self, flat: usize) -> bool {
        let fresh = !self.contains(flat);
        self.set(flat);
        fresh
    }

    /// Adds every voxel of each of `others` (of the same length), in parallel.
    pub fn union_with(&mut self, others: &[VoxelBits]) {
        const CHUNK: usize = 1 << 12;
        self.words
            .par_chunks_mut(CHUNK)
            .enumerate()
            .for_each(|(c, out)| {
                for o in others {
                    for (w, v) in out.iter_mut().zip(&o.words[c * CHUNK..]) {
                        *w |= v;
                    }
                }
            });
    }

    /// `value` at the voxels in the set and 0 elsewhere, one byte per voxel.
    pub fn to_bytes(&self, value: u8) -> Vec<u8> {
        let mut out = vec![0u8; self.len];
        out.par_chunks_mut(64 * 1024)
            .enumerate()
            .for_each(|(c, bytes)| {
                let words = &self.words[c * 1024..];
                for (b, chunk) in bytes.chunks_mut(64).enumerate() {
                    let w = words[b];
                    for (i, byte) in chunk.iter_mut().enumerate() {
                        *byte = value * ((w >> i) & 1) as u8;
                    }
                }
            });
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_union_and_bytes_agree_with_a_byte_map() {
        let n = 64 * 1024 * 2 + 77;
        let (mut a, mut b) = (VoxelBits::new(n), VoxelBits::new(n));
        let mut want = vec![0u8; n];
        for f in (0..n).step_by(7) {
            a.set(f);
            want[f] = 5;
        }
        for f in (3..n).step_by(11) {
            assert!(b.insert(f));
            assert!(!b.insert(f));
            want[f] = 5;
        }
        a.union_with(&[b]);
        assert_eq!(a.to_bytes(5), want);
        assert!(a.contains(n - 1) == (want[n - 1] != 0));
    }

    #[test]
    fn a_byte_map_and_its_words_round_trip() {
        let n = 64 * 3 + 5;
        let bytes: Vec<u8> = (0..n)
            .map(|f| u8::from(f % 3 == 0) * (f % 7) as u8)
            .collect();
        let bits = VoxelBits::of_nonzero(&bytes);
        let want: Vec<u8> = bytes.iter().map(|&b| u8::from(b != 0)).collect();
        assert_eq!(bits.to_bytes(1), want);
        assert!(bits.contains(3) && !bits.contains(21) && bits.contains(n - 2));
        let again = VoxelBits::from_words(bits.words().to_vec(), n).unwrap();
        assert_eq!(again, bits);
        assert!(VoxelBits::from_words(vec![0; 3], n).is_none());
    }
}
