//! Stage 3, KNN label assignment: a point without a label takes the majority label of its `k`
//! nearest labelled points within `knn.max_distance` (ties go to the lowest class id). The search
//! is exact: labelled points are bucketed in a hash grid of cells a quarter of the cap wide, and
//! shells of cells around the query are visited outwards until the `k`-th neighbour found is
//! nearer than any unvisited cell can be (than the faces of the block of cells visited, from
//! the query's place in its own cell), or the cap is reached; in each column of cells only the
//! z range that holds points is looked up (ground points fill a thin slab). A query whose 27
//! surrounding cells of the cap's width hold no labelled point has none within the cap and is
//! answered without visiting the fine cells (the common case far from labelled sweeps). Where
//! those 27 cells hold points of one label only, a vote needs just one point within the cap, not
//! the `k` nearest (ground and wall samples mostly lie in such regions). Equal distances are
//! ordered by point index, which makes the answer independent of the thread count.

use glam::Vec3;
use rayon::prelude::*;
use rustc_hash::FxHashMap;

use super::split::UNLABELLED;

/// Cells per cap length.
const CELLS_PER_CAP: f32 = 4.0;

/// Labelled points bucketed for radius-capped k-nearest-neighbour queries.
pub struct LabelIndex<'a> {
    points: &'a [Vec3],
    labels: &'a [u8],
    cell: f32,
    max_d2: f32,
    /// Shells needed to cover the cap.
    shells: i32,
    /// Point indices sorted by cell.
    order: Vec<u32>,
    /// Cell key -> range in `order`.
    cells: FxHashMap<u64, (u32, u32)>,
    /// Column key (the cell's x and y, z = 0) -> the lowest and highest z of its non-empty
    /// cells: a shell's walk looks up only the cells of a column that can hold points.
    columns: FxHashMap<u64, (i32, i32)>,
    /// Width of the coarse cells: a little over the cap, so that rounding in the cell
    /// arithmetic cannot put a point within the cap two coarse cells away.
    coarse_cell: f32,
    /// Keys of the coarse cells with a non-empty cell among their 27 (themselves included),
    /// with the one label of the points in those 27 (`None` where they hold several): one
    /// lookup answers whether any point may be within the cap, and which label it must have.
    coarse: FxHashMap<u64, Option<u8>>,
}

fn cell_of(p: Vec3, cell: f32) -> [i32; 3] {
    let c = (p / cell).floor();
    [c.x as i32, c.y as i32, c.z as i32]
}

fn key(c: [i32; 3]) -> u64 {
    let k = |v: i32| (v as u32 as u64) & 0x1f_ffff;
    (k(c[0]) << 42) | (k(c[1]) << 21) | k(c[2])
}

impl<'a> LabelIndex<'a> {
    /// Indexes `points` with their `labels`; neighbours farther than `max_distance` are never
    /// returned.
    pub fn new(points: &'a [Vec3], labels: &'a [u8], max_distance: f64) -> LabelIndex<'a> {
        let cap = max_distance as f32;
        let cell = cap / CELLS_PER_CAP;
        let mut keyed: Vec<(u64, u32)> = points
            .par_iter()
            .enumerate()
            .map(|(i, p)| (key(cell_of(*p, cell)), i as u32))
            .collect();
        keyed.par_sort_unstable();
        let coarse_cell = cap * 1.01;
        let mut occupied: FxHashMap<[i32; 3], Option<u8>> = FxHashMap::default();
        for (p, &l) in points.iter().zip(labels) {
            occupied
                .entry(cell_of(*p, coarse_cell))
                .and_modify(|u| *u = u.filter(|&v| v == l))
                .or_insert(Some(l));
        }
        let mut coarse: FxHashMap<u64, Option<u8>> = FxHashMap::default();
        coarse.reserve(occupied.len() * 4);
        for (c, label) in occupied {
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        coarse
                            .entry(key([c[0] + dx, c[1] + dy, c[2] + dz]))
                            .and_modify(|u| *u = u.filter(|&v| Some(v) == label))
                            .or_insert(label);
                    }
                }
            }
        }
        let mut cells = FxHashMap::default();
        cells.reserve(keyed.len() / 4);
        let mut columns: FxHashMap<u64, (i32, i32)> = FxHashMap::default();
        let mut start = 0;
        for run in keyed.chunk_by(|a, b| a.0 == b.0) {
            cells.insert(run[0].0, (start, start + run.len() as u32));
            start += run.len() as u32;
            let c = cell_of(points[run[0].1 as usize], cell);
            let z = columns.entry(key([c[0], c[1], 0])).or_insert((c[2], c[2]));
            *z = (z.0.min(c[2]), z.1.max(c[2]));
        }
        LabelIndex {
            points,
            labels,
            cell,
            max_d2: cap * cap,
            shells: CELLS_PER_CAP as i32,
            order: keyed.into_iter().map(|(_, i)| i).collect(),
            cells,
            columns,
            coarse_cell,
            coarse,
        }
    }

    /// `q`'s coarse cell in the grown set: absent when no indexed point may lie within the cap
    /// of `q` (none of the 27 coarse cells around it holds one), else the one label of those
    /// cells' points, if one.
    fn coarse_of(&self, q: Vec3) -> Option<Option<u8>> {
        self.coarse.get(&key(cell_of(q, self.coarse_cell))).copied()
    }

    /// Whether some indexed point lies within the cap of `q`.
    fn any_within(&self, q: Vec3) -> bool {
        let c = cell_of(q, self.cell);
        let mut found = false;
        for r in 0..=self.shells {
            self.shell(c, r, |_, p| found |= p.distance_squared(q) <= self.max_d2);
            if found {
                return true;
            }
        }
        false
    }

    /// Visits the points of the cells at Chebyshev distance `r` from cell `c`, column by column
    /// and upwards in each (the order does not depend on which cells are empty).
    fn shell(&self, c: [i32; 3], r: i32, mut visit: impl FnMut(u32, Vec3)) {
        for dx in -r..=r {
            for dy in -r..=r {
                let Some(&(lo, hi)) = self.columns.get(&key([c[0] + dx, c[1] + dy, 0])) else {
                    continue;
                };
                let edge = dx.abs() == r || dy.abs() == r;
                let step = if edge { 1 } else { (2 * r).max(1) };
                let mut dz = -r;
                while dz <= r {
                    let z = c[2] + dz;
                    if (lo..=hi).contains(&z)
                        && let Some(&(s, e)) = self.cells.get(&key([c[0] + dx, c[1] + dy, z]))
                    {
                        for &i in &self.order[s as usize..e as usize] {
                            visit(i, self.points[i as usize]);
                        }
                    }
                    dz += step;
                }
            }
        }
    }

    /// Every indexed point within the cap of `q`, in index order.
    pub fn within(&self, q: Vec3, out: &mut Vec<u32>) {
        out.clear();
        if self.coarse_of(q).is_none() {
            return;
        }
        let c = cell_of(q, self.cell);
        for r in 0..=self.shells {
            self.shell(c, r, |i, p| {
                if p.distance_squared(q) <= self.max_d2 {
                    out.push(i);
                }
            });
        }
        out.sort_unstable();
    }

    /// The `k` nearest indexed points within the cap as `(squared distance, index)`, nearest
    /// first (ties by index), into an empty `out`; the caller has looked up that a point may be
    /// near.
    fn nearest(&self, q: Vec3, k: usize, out: &mut Vec<(f32, u32)>) {
        let c = cell_of(q, self.cell);
        let to_faces = self.distance_to_cell_faces(q, c);
        for r in 0..=self.shells {
            self.shell(c, r, |i, p| {
                let d2 = p.distance_squared(q);
                if d2 > self.max_d2 {
                    return;
                }
                let cand = (d2, i);
                if out.len() == k && cand >= out[k - 1] {
                    return;
                }
                let at = out.partition_point(|x| *x < cand);
                if out.len() == k {
                    out.pop();
                }
                out.insert(at, cand);
            });
            // A point of a later shell lies outside the block of cells visited so far, which
            // holds the query `to_faces` inside its own cell's faces and r cells more.
            let reach = r as f32 * self.cell + to_faces;
            if out.len() == k && out[k - 1].0 < reach * reach {
                return;
            }
        }
    }

    /// How far `q` lies inside the faces of its cell `c`, less a slack far above the rounding
    /// of `cell_of` (a point that it puts in another cell may lie a few ulps inside this one).
    fn distance_to_cell_faces(&self, q: Vec3, c: [i32; 3]) -> f32 {
        let slack = 1e-3 * self.cell;
        let inside = (0..3)
            .map(|k| {
                let lo = c[k] as f32 * self.cell;
                (q[k] - lo).min(lo + self.cell - q[k])
            })
            .fold(f32::INFINITY, f32::min);
        (inside - slack).max(0.0)
    }

    /// The majority label of the `k` nearest points of `q`, or [`UNLABELLED`] when none is
    /// within the cap.
    pub fn vote(&self, q: Vec3, k: usize, scratch: &mut Vec<(f32, u32)>) -> u8 {
        match self.coarse_of(q) {
            None => UNLABELLED,
            Some(Some(label)) => match self.any_within(q) {
                true => label,
                false => UNLABELLED,
            },
            Some(None) => {
                scratch.clear();
                self.nearest(q, k, scratch);
                majority(scratch.iter().map(|&(_, i)| self.labels[i as usize]))
            }
        }
    }

    /// [`LabelIndex::vote`] for every query, in parallel.
    pub fn vote_all(&self, queries: &[Vec3], k: usize) -> Vec<u8> {
        queries
            .par_iter()
            .map_init(Vec::new, |scratch, &q| self.vote(q, k, scratch))
            .collect()
    }
}

/// The most frequent label (ties: lowest id); [`UNLABELLED`] for no labels.
pub fn majority(labels: impl Iterator<Item = u8>) -> u8 {
    let mut counts = [0u16; 256];
    let mut any = false;
    for l in labels {
        counts[l as usize] += 1;
        any = true;
    }
    if !any {
        return UNLABELLED;
    }
    let mut best = 0;
    for l in 1..256 {
        if counts[l] > counts[best] {
            best = l;
        }
    }
    best as u8
}

/// Labels every [`UNLABELLED`] entry of `labels` from the labelled ones (in place); returns how
/// many stayed unlabelled.
pub fn assign_labels(points: &[Vec3], labels: &mut [u8], k: usize, max_distance: f64) -> usize {
    let (ref_points, ref_labels): (Vec<Vec3>, Vec<u8>) = points
        .iter()
        .zip(labels.iter())
        .filter(|(_, l)| **l != UNLABELLED)
        .map(|(p, l)| (*p, *l))
        .unzip();
    let queries: Vec<usize> = (0..points.len())
        .filter(|&i| labels[i] == UNLABELLED)
        .collect();
    if queries.is_empty() {
        return 0;
    }
    let index = LabelIndex::new(&ref_points, &ref_labels, max_distance);
    let query_points: Vec<Vec3> = queries.iter().map(|&i| points[i]).collect();
    let votes = index.vote_all(&query_points, k);
    for (&i, v) in queries.iter().zip(votes) {
        labels[i] = v;
    }
    labels.iter().filter(|&&l| l == UNLABELLED).count()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    fn brute(points: &[Vec3], labels: &[u8], q: Vec3, k: usize, cap: f32) -> u8 {
        let mut d: Vec<(f32, u32)> = points
            .iter()
            .enumerate()
            .map(|(i, p)| (p.distance_squared(q), i as u32))
            .filter(|(d2, _)| *d2 <= cap * cap)
            .collect();
        d.sort_by(|a, b| a.partial_cmp(b).unwrap());
        d.truncate(k);
        majority(d.iter().map(|&(_, i)| labels[i as usize]))
    }

    #[test]
    fn votes_match_brute_force() {
        // Dense, sparse enough that most queries have no labelled point within the cap, and a
        // thin slab below z = 0 (as ground points lie) with queries above and below it.
        for (n, z0, dz) in [(3000, 0.0, 3.0), (150, 0.0, 3.0), (3000, -0.3, 0.2)] {
            let mut r = Rng::new(7);
            let mut points: Vec<Vec3> = (0..n)
                .map(|_| {
                    Vec3::new(
                        r.f64() as f32 * 20.0 - 10.0,
                        r.f64() as f32 * 20.0 - 10.0,
                        r.f64() as f32 * dz + z0,
                    )
                })
                .collect();
            // And points right at the cap from a query on the coarse cells' edges.
            points.extend([Vec3::new(0.8, 0.0, 0.5), Vec3::new(-0.808, 4.04, 0.5)]);
            let labels: Vec<u8> = (0..points.len()).map(|_| (r.f64() * 4.0) as u8).collect();
            let index = LabelIndex::new(&points, &labels, 0.8);
            let mut scratch = Vec::new();
            let mut none = 0;
            let queries = (0..2000)
                .map(|_| {
                    Vec3::new(
                        r.f64() as f32 * 22.0 - 11.0,
                        r.f64() as f32 * 22.0 - 11.0,
                        r.f64() as f32 * (dz + 1.6) + z0 - 0.8,
                    )
                })
                .chain([Vec3::new(0.0, 0.0, 0.5), Vec3::new(0.0, 4.04, 0.5)]);
            for q in queries {
                for k in [1, 3, 5] {
                    let want = brute(&points, &labels, q, k, 0.8);
                    none += usize::from(want == UNLABELLED);
                    assert_eq!(index.vote(q, k, &mut scratch), want, "{q:?}");
                }
            }
            if n == 150 {
                assert!(none > 3000, "only {none} queries without neighbours");
            }
        }
    }

    #[test]
    fn votes_in_regions_of_one_label_match_brute_force() {
        // Labels by region (quadrants, with a strip of mixed labels along x = 0), so that most
        // queries take the one-label answer and some lie on the regions' borders.
        let mut r = Rng::new(11);
        let points: Vec<Vec3> = (0..4000)
            .map(|_| {
                Vec3::new(
                    r.f64() as f32 * 20.0 - 10.0,
                    r.f64() as f32 * 20.0 - 10.0,
                    r.f64() as f32 * 0.4,
                )
            })
            .collect();
        let labels: Vec<u8> = points
            .iter()
            .map(|p| match p.x.abs() < 0.5 {
                true => (r.f64() * 3.0) as u8,
                false => u8::from(p.x > 0.0) * 2 + u8::from(p.y > 0.0) + 3,
            })
            .collect();
        let index = LabelIndex::new(&points, &labels, 0.8);
        let uniform = (0..3000)
            .map(|_| {
                Vec3::new(
                    r.f64() as f32 * 24.0 - 12.0,
                    r.f64() as f32 * 24.0 - 12.0,
                    r.f64() as f32 * 2.4 - 1.0,
                )
            })
            .filter(|&q| {
                for k in [1, 4] {
                    let want = brute(&points, &labels, q, k, 0.8);
                    assert_eq!(index.vote(q, k, &mut Vec::new()), want, "{q:?} k {k}");
                }
                matches!(index.coarse_of(q), Some(Some(_)))
            })
            .count();
        assert!(
            uniform > 1000,
            "only {uniform} queries took the one-label answer"
        );
    }

    #[test]
    fn majority_ties_go_to_the_lowest_id_and_far_points_do_not_vote() {
        assert_eq!(majority([4u8, 2, 4, 2].into_iter()), 2);
        assert_eq!(majority(std::iter::empty()), UNLABELLED);
        let points = [
            Vec3::ZERO,
            Vec3::new(0.1, 0.0, 0.0),
            Vec3::new(5.0, 0.0, 0.0),
            Vec3::new(0.0, 3.0, 0.0),
        ];
        let mut labels = [7, UNLABELLED, 9, UNLABELLED];
        assert_eq!(assign_labels(&points, &mut labels, 3, 1.0), 1);
        assert_eq!(labels, [7, 7, 9, UNLABELLED]);
    }
}
