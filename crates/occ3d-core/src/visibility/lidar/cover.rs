//! How much of each ray of a sweep its walk may leave out: near the sweep's origin the rays of
//! the sweeps walked before it have usually marked every voxel already, and the voxels a ray
//! walks there can add nothing to the union of traversed voxels.
//!
//! The bound is exact, not a guess. Around the origin the directions are cut into the tiles of
//! a cube map: a face per signed axis `k`, tiled in `(u, v) = (w_a, w_b) / |w_k|` for a
//! direction `w` whose largest component is along `k`. The rays of one tile lie in the pyramid
//! spanned by its four corner directions. The voxel layers along `k` are checked outwards from
//! the origin's: a layer is safe when every voxel meeting the box of the pyramid's part within
//! it (widened by a margin far above the traversal's rounding) is marked. A ray toward the
//! origin moves monotonically along `k`, so once it enters the first of a tile's safe layers it
//! stays in them and inside the pyramid: every voxel it visits from there on is marked, and its
//! walk stops there ([`VoxelRay::for_each_flat_until`]). A ray that starts in a safe layer is
//! not walked at all.
//!
//! Each tile is checked on first use, from any thread; a tile's count of safe layers depends only
//! on the marks seen, and marks are only ever added, so any count stored is safe. Tiles come in
//! [`LEVELS`] of size: a tile's check starts where that of the tile holding it one level up
//! stopped, since its pyramid lies inside the larger one. So a finest tile's count holds all its
//! coarser tiles know, and a ray looks up its finest tile alone once that tile is checked.

use std::ops::Range;
use std::sync::atomic::{AtomicU32, Ordering};

use crate::grid::GridSpec;
use crate::raycast::{VoxelPoint, VoxelRay, voxel_index, whole_floor};
use crate::visibility::safe_depth::{MARGIN, all_runs_in, voxel_span};

/// Tiles along each edge of a cube face at each level, coarsest first: powers of two.
const LEVELS: [usize; 2] = [16, 32];
const FINEST: usize = LEVELS[LEVELS.len() - 1];
const _: () = {
    let mut level = 0;
    while level < LEVELS.len() {
        assert!(LEVELS[level].is_power_of_two());
        level += 1;
    }
};

/// A tile not checked yet.
const UNCHECKED: u32 = u32::MAX;
/// A tile whose pyramid is safe wherever it meets the grid.
const WHOLE: u32 = u32::MAX - 1;

/// The tiles around one sweep origin and their counts of safe layers.
pub(super) struct OriginCover {
    /// The origin, voxel units.
    origin: VoxelPoint,
    /// Its voxel index along each axis.
    layer: [i64; 3],
    /// Safe layers per tile, per level of [`LEVELS`].
    levels: [Vec<AtomicU32>; LEVELS.len()],
}

/// What the walk of one ray toward the origin must visit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Walk {
    /// Nothing: every voxel it can visit is marked.
    Nothing,
    /// Every voxel.
    Full,
    /// The voxels before its index along `axis` reaches `bound`.
    Until { axis: usize, bound: usize },
}

impl OriginCover {
    /// The cover of the sweep from `origin`, no tile checked yet.
    pub(super) fn new(origin: VoxelPoint) -> OriginCover {
        let unchecked = |n: usize| (0..6 * n * n).map(|_| AtomicU32::new(UNCHECKED)).collect();
        OriginCover {
            origin,
            layer: origin.coords().map(whole_floor),
            levels: LEVELS.map(unchecked),
        }
    }

    /// The origin, in voxel units.
    pub(super) fn origin(&self) -> VoxelPoint {
        self.origin
    }

    /// What the walk of the ray `point -> origin` must visit, where `safe(flats)` tells whether
    /// every voxel of a run of flat indices is marked.
    pub(super) fn walk(
        &self,
        grid: &GridSpec,
        point: VoxelPoint,
        safe: &impl Fn(Range<usize>) -> bool,
    ) -> Walk {
        let (point, origin) = (point.coords(), self.origin.coords());
        let w: [f64; 3] = std::array::from_fn(|k| point[k] - origin[k]);
        let a = w.map(f64::abs);
        // Which face varies from ray to ray: a branch here is mispredicted half the time.
        use std::hint::select_unpredictable as pick;
        let k = pick(a[0] >= a[1] && a[0] >= a[2], 0, pick(a[1] >= a[2], 1, 2));
        if a[k] == 0.0 {
            return Walk::Full;
        }
        let tile = Tile::of(k, w, FINEST);
        // Most rays meet a finest tile checked already, which holds all that its coarser ones
        // know: its check started from theirs.
        let finest = &self.levels[LEVELS.len() - 1][tile.index()];
        let layers = match finest.load(Ordering::Relaxed) {
            UNCHECKED => self.check_levels(grid, &tile, safe),
            layers => layers,
        };
        match layers {
            WHOLE => Walk::Nothing,
            0 => Walk::Full,
            n if self.starts_within(&tile, point[k], n) => Walk::Nothing,
            n => Walk::Until {
                axis: k,
                bound: (self.layer[k] + (i64::from(n) - 1) * tile.sign()) as usize,
            },
        }
    }

    /// Whether a ray starting at coordinate `x` along the axis of `tile` (voxel units) starts
    /// within its first `layers` safe layers, either side of rounding. Its layer counted
    /// outwards from the origin's, `s = sign * (floor(x) - layer)`, lies in `[0, layers)` when
    /// `r = sign * (x - edge)` does in `(0, layers)`, where `edge` is the origin layer's inner
    /// face, so a margin inside that open range keeps both sides of rounding in it.
    fn starts_within(&self, tile: &Tile, x: f64, layers: u32) -> bool {
        let k = tile.axis;
        let edge = (self.layer[k] + i64::from(tile.negative)) as f64;
        let r = if tile.negative { edge - x } else { x - edge };
        MARGIN < r && r < f64::from(layers) - MARGIN
    }

    /// The safe layers of the finest `tile`, checking it and the tiles holding it that are not
    /// checked yet: coarsest first, each check starting where the one up stopped. The finest
    /// tile is checked even where a coarser one holds the ray, so that the rays after it take
    /// the finest tile's count at once.
    #[cold]
    fn check_levels(
        &self,
        grid: &GridSpec,
        tile: &Tile,
        safe: &impl Fn(Range<usize>) -> bool,
    ) -> u32 {
        let mut layers = 0;
        for (level, &n) in LEVELS.iter().enumerate() {
            let shrink = (FINEST / n).trailing_zeros();
            let at = Tile {
                iu: tile.iu >> shrink,
                iv: tile.iv >> shrink,
                n,
                ..*tile
            };
            layers = self.safe_layers(grid, level, &at, layers, safe);
        }
        layers
    }

    /// The safe layers of `tile` of level `level`, checked now unless known; all before `from`
    /// are known safe (those of the tile holding it one level up), and all are when the tile
    /// holding it is whole.
    fn safe_layers(
        &self,
        grid: &GridSpec,
        level: usize,
        tile: &Tile,
        from: u32,
        safe: &impl Fn(Range<usize>) -> bool,
    ) -> u32 {
        let slot = &self.levels[level][tile.index()];
        match slot.load(Ordering::Relaxed) {
            UNCHECKED => {
                let layers = match from {
                    WHOLE => WHOLE,
                    from => self.check(grid, tile, from, safe),
                };
                slot.store(layers, Ordering::Relaxed);
                layers
            }
            layers => layers,
        }
    }

    /// Counts the safe layers of `tile` outwards from the origin's, starting at layer `from`.
    fn check(
        &self,
        grid: &GridSpec,
        tile: &Tile,
        from: u32,
        safe: &impl Fn(Range<usize>) -> bool,
    ) -> u32 {
        let k = tile.axis;
        let (ka, kb) = ((k + 1) % 3, (k + 2) % 3);
        let edge = |i: usize| -1.0 + 2.0 * i as f64 / tile.n as f64;
        // Per lateral axis: the slopes of the tile's two edges.
        let lateral = [
            (ka, edge(tile.iu), edge(tile.iu + 1)),
            (kb, edge(tile.iv), edge(tile.iv + 1)),
        ];
        let origin = self.origin.coords();
        let o = origin[k];
        let mut layers = from;
        loop {
            let m = self.layer[k] + i64::from(layers) * tile.sign();
            if m < 0 || m >= grid.dims[k] as i64 {
                return WHOLE;
            }
            // The depths (distances from the origin along k) the layer spans.
            let (near, far) = if tile.negative {
                ((o - (m + 1) as f64).max(0.0), o - m as f64)
            } else {
                ((m as f64 - o).max(0.0), (m + 1) as f64 - o)
            };
            let mut range = [(m as usize, m as usize); 3];
            for (a, low, high) in lateral {
                // The depths are ordered and not negative: an edge's extreme is at the near
                // depth or the far one by its sign (the products' min and max, without their
                // NaN cases).
                let lo = origin[a] + low * if low < 0.0 { far } else { near };
                let hi = origin[a] + high * if high > 0.0 { far } else { near };
                match voxel_span(lo, hi, grid.dims[a] as i64 - 1) {
                    Some(span) => range[a] = span,
                    // Beyond this layer the pyramid lies outside the grid along `a`.
                    None => return WHOLE,
                }
            }
            if !all_runs_in(grid, range, safe) {
                return layers;
            }
            layers += 1;
        }
    }
}

/// One tile of the cube map: face `(axis, negative)`, index `(iu, iv)` of `n` per edge.
#[derive(Clone, Copy, Debug)]
struct Tile {
    axis: usize,
    negative: bool,
    iu: usize,
    iv: usize,
    n: usize,
}

impl Tile {
    /// The tile of `n` per edge holding direction `w`, whose largest component is along `axis`.
    fn of(axis: usize, w: [f64; 3], n: usize) -> Tile {
        let inv = 1.0 / w[axis].abs();
        let index = |x: f64| voxel_index((x * inv + 1.0) * (0.5 * n as f64), n as i64 - 1) as usize;
        Tile {
            axis,
            negative: w[axis] < 0.0,
            iu: index(w[(axis + 1) % 3]),
            iv: index(w[(axis + 2) % 3]),
            n,
        }
    }

    /// +1 or -1: which way the face looks along its axis.
    fn sign(&self) -> i64 {
        if self.negative { -1 } else { 1 }
    }

    fn index(&self) -> usize {
        let face = 2 * self.axis + usize::from(self.negative);
        (face * self.n + self.iv) * self.n + self.iu
    }
}

/// Walks `ray` as `walk` says, calling `visit` with each voxel's flat index.
#[inline]
pub(super) fn walk_ray(ray: &VoxelRay, walk: Walk, mut visit: impl FnMut(usize)) {
    match walk {
        Walk::Nothing => {}
        Walk::Full => ray.for_each_flat(|f| {
            visit(f);
            true
        }),
        Walk::Until { axis, bound } => ray.for_each_flat_until(axis, bound, visit),
    }
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::*;
    use crate::rng::Rng;

    /// A grid with a different voxel edge and count per axis, off the origin.
    fn odd_grid() -> GridSpec {
        GridSpec {
            min: [-8.0, -8.5, -2.0],
            voxel_size: [0.4, 0.5, 0.3],
            dims: [40, 34, 20],
        }
    }

    #[test]
    fn a_walk_leaves_out_only_marked_voxels_and_leaves_out_many() {
        let grid = odd_grid();
        let mut r = Rng::new(41);
        // Marked: the voxels within 4.5 m of the sensor, less some holes and a corner beside
        // it, and a slab under it.
        let sensor = DVec3::new(0.3, 0.1, 0.9);
        let marked: Vec<bool> = (0..grid.len())
            .map(|f| {
                let c = grid.voxel_center(grid.unflat(f));
                let corner = c.x < 0.0 && c.y < -0.3 && c.z > 0.8;
                let near = c.distance(sensor) < 4.5 && r.f64() > 0.02 && !corner;
                near || (c.z < -0.5 && c.x > 0.0)
            })
            .collect();
        let safe = |run: Range<usize>| marked[run].iter().all(|&m| m);
        let point = |p: DVec3| VoxelPoint::of(&grid, p);
        // A second sensor where nothing is marked: every walk is in full.
        let bare = DVec3::new(7.0, 7.0, 3.0);
        let covers = [
            (sensor, OriginCover::new(point(sensor))),
            (bare, OriginCover::new(point(bare))),
        ];
        let (mut walked, mut left_out) = (0, 0);
        let mut seen = [0; 3];
        for i in 0..24_000 {
            let (sensor, cover) = &covers[usize::from(i % 6 == 0)];
            // Points all around, some on faces and some outside the grid.
            let mut p = DVec3::new(
                r.range(-10.0, 10.0),
                r.range(-10.0, 10.0),
                r.range(-3.0, 5.0),
            );
            if i % 10 == 0 {
                p.x = (p.x / 0.4).round() * 0.4;
            }
            let ray = VoxelRay::new(&grid, p, *sensor);
            let mut full = Vec::new();
            ray.for_each_flat(|f| {
                full.push(f);
                true
            });
            let walk = cover.walk(&grid, point(p), &safe);
            let mut part = Vec::new();
            walk_ray(&ray, walk, |f| part.push(f));
            assert_eq!(part[..], full[..part.len()], "{p}: {walk:?} is a prefix");
            for &f in &full[part.len()..] {
                assert!(
                    marked[f],
                    "{p}: {walk:?} leaves out unmarked {:?}",
                    grid.unflat(f)
                );
            }
            walked += part.len();
            left_out += full.len() - part.len();
            seen[match walk {
                Walk::Nothing => 0,
                Walk::Full => 1,
                Walk::Until { .. } => 2,
            }] += 1;
        }
        assert!(
            seen.iter().all(|&n| n > 2000),
            "every kind of walk: {seen:?}"
        );
        assert!(
            left_out > walked / 2,
            "left out {left_out}, walked {walked}"
        );
    }

    #[test]
    fn a_tile_holds_every_direction_it_is_chosen_for() {
        // Directions on tile edges and corners, and along the axes, fall in a tile whose
        // pyramid holds them: within its corner slopes along both lateral axes.
        let mut r = Rng::new(7);
        for _ in 0..20_000 {
            let mut w = DVec3::new(r.range(-1.0, 1.0), r.range(-1.0, 1.0), r.range(-1.0, 1.0));
            if r.f64() < 0.3 {
                w = (w * 16.0).round() / 16.0;
            }
            let a = w.abs();
            let k = if a.x >= a.y && a.x >= a.z {
                0
            } else if a.y >= a.z {
                1
            } else {
                2
            };
            if a[k] == 0.0 {
                continue;
            }
            let tile = Tile::of(k, w.to_array(), FINEST);
            let edge = |i: usize| -1.0 + 2.0 * i as f64 / FINEST as f64;
            for (lateral, i) in [((k + 1) % 3, tile.iu), ((k + 2) % 3, tile.iv)] {
                let slope = w[lateral] / a[k];
                assert!(edge(i) <= slope && slope <= edge(i + 1), "{w}");
            }
            assert_eq!(tile.negative, w[k] < 0.0);
        }
    }
}
