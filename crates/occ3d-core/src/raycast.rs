//! Voxel traversal of a segment (the paper's Appendix, Algorithm 1): Amanatides-Woo DDA with the
//! paper's EPS nudge, clipped to the grid, as an allocation-free iterator.
//!
//! Semantics: the iterator yields, in order from `start` to `end`, every voxel of the grid whose
//! interior the closed segment passes through. Start and end points lying exactly on a voxel face
//! are nudged by `EPS` (in voxel units) along the ray, as in the paper, so a voxel that the
//! segment only touches at an endpoint is not yielded. Unlike Algorithm 1 the voxel holding the
//! start point is yielded too (callers such as LiDAR visibility, where that voxel is the hit, can
//! treat it as they need), and a ray starting outside the grid is clipped to it instead of ending
//! at once. A zero-length segment yields the voxel holding its point. Axes along which the ray
//! does not move are not nudged; a ray lying in a voxel face belongs to the voxel on the positive
//! side (the `floor` rule of the release).

use glam::DVec3;

use crate::grid::GridSpec;

/// The paper's nudge, in voxel units.
pub const EPS: f64 = 1e-9;

/// One voxel on a ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayVoxel {
    /// Voxel index `[i, j, k]`.
    pub ijk: [usize; 3],
    /// Flat C-order index.
    pub flat: usize,
    /// Segment parameter (0 = start, 1 = end) where the ray enters this voxel.
    pub t_enter: f64,
    /// Segment parameter where the ray leaves this voxel (or ends inside it).
    pub t_exit: f64,
}

/// Iterator over the voxels a segment passes through. See the module documentation.
#[derive(Clone, Debug)]
pub struct VoxelRay {
    cur: [usize; 3],
    flat: usize,
    step: [isize; 3],
    stride: [isize; 3],
    t_max: [f64; 3],
    t_delta: [f64; 3],
    remaining: [usize; 3],
    t: f64,
    t_end: f64,
    done: bool,
}

impl VoxelRay {
    /// The traversal of the segment `start -> end` (metric, in the grid's frame).
    /// Non-finite input gives an empty traversal.
    pub fn new(grid: &GridSpec, start: DVec3, end: DVec3) -> VoxelRay {
        let mut ray = VoxelRay::EMPTY;
        let segment = (VoxelPoint::of(grid, start), VoxelPoint::of(grid, end));
        VoxelRay::set_up_fan(grid, &[segment], std::array::from_mut(&mut ray));
        ray
    }

    /// Sets up `out[l]` as the traversal of `segments[l]` (`start -> end`, voxel units), each
    /// exactly [`VoxelRay::new`]'s, four at a time; `out` must hold as many rays as there are
    /// segments. The visibility passes set up a batch this way and then walk it: set-ups
    /// interleaved with walks slowed the walks by half. The rays are set up where they lie and
    /// the slots are kept from batch to batch: rays built elsewhere and moved in were copied
    /// twice over (a seventh of the set-up), and refilling the slots before each batch once more.
    pub fn set_up_each(
        grid: &GridSpec,
        segments: &[(VoxelPoint, VoxelPoint)],
        out: &mut [VoxelRay],
    ) {
        const FAN: usize = 4;
        let out = &mut out[..segments.len()];
        let mut fans = segments.chunks_exact(FAN);
        let mut slots = out.chunks_exact_mut(FAN);
        for (fan, rays) in (&mut fans).zip(&mut slots) {
            let whole = "chunks of exactly FAN";
            VoxelRay::set_up_fan::<FAN>(
                grid,
                fan.try_into().expect(whole),
                rays.try_into().expect(whole),
            );
        }
        for (&segment, ray) in fans.remainder().iter().zip(slots.into_remainder()) {
            VoxelRay::set_up_fan(grid, &[segment], std::array::from_mut(ray));
        }
    }

    /// Sets up `rays[l]` as the traversal of segment `segments[l]` (`start -> end`), each exactly
    /// [`VoxelRay::new`]'s, side by side: the stages of a set-up are long chains of divisions,
    /// and with several independent rays per stage the processor overlaps them. The points come
    /// in voxel units so that a caller can convert a shared point once (a camera centre, a LiDAR
    /// origin) and look up a point's own voxel without converting it again.
    fn set_up_fan<const N: usize>(
        grid: &GridSpec,
        segments: &[(VoxelPoint, VoxelPoint); N],
        rays: &mut [VoxelRay; N],
    ) {
        let dims = grid.dims;
        let s: [[f64; 3]; N] = segments.map(|(start, _)| start.0);
        let e: [[f64; 3]; N] = segments.map(|(_, end)| end.0);
        let d: [[f64; 3]; N] = std::array::from_fn(|l| std::array::from_fn(|k| e[l][k] - s[l][k]));
        let inv_d: [[f64; 3]; N] = std::array::from_fn(|l| std::array::from_fn(|k| 1.0 / d[l][k]));
        // Clip to the box [0, dims] (Liang-Barsky); a ray parallel to an axis must lie in the
        // half-open slab [0, dims) of that axis.
        let mut inside = [!grid.is_empty(); N];
        let mut t0 = [0.0f64; N];
        let mut t1 = [1.0f64; N];
        for l in 0..N {
            let s = s[l];
            // Every coordinate at once: an iterator chain stayed a loop.
            inside[l] &= (0..3).fold(true, |all, k| all & s[k].is_finite() & e[l][k].is_finite());
            for k in 0..3 {
                let n = dims[k] as f64;
                if d[l][k] == 0.0 {
                    inside[l] &= s[k] >= 0.0 && s[k] < n;
                } else {
                    let ta = -s[k] * inv_d[l][k];
                    let tb = (n - s[k]) * inv_d[l][k];
                    t0[l] = t0[l].max(ta.min(tb));
                    t1[l] = t1[l].min(ta.max(tb));
                }
            }
            inside[l] &= t0[l] <= t1[l];
        }
        // The in-grid part is nudged inwards by EPS voxel lengths along the ray, at both ends.
        // Nudging each axis by EPS instead would invert an axis that the ray crosses by less
        // than 2 EPS (a direction component of 1e-12, or the 6e-17 of cos 90 deg) and lose a
        // ray that crosses hundreds of voxels along another axis.
        let (t_start, t_stop) = (t0, t1);
        for l in 0..N {
            let length = d[l].iter().map(|v| v * v).sum::<f64>().sqrt();
            if length > 0.0 {
                let nudge = EPS / length;
                // Less than 2 EPS of the segment inside the grid: it only touches a face.
                inside[l] &= t1[l] - t0[l] >= 2.0 * nudge;
                t0[l] += nudge;
                t1[l] -= nudge;
            }
        }
        let stride = [(dims[1] * dims[2]) as isize, dims[2] as isize, 1];
        for (l, ray) in rays.iter_mut().enumerate() {
            if !inside[l] {
                *ray = VoxelRay::EMPTY;
                continue;
            }
            let (s, d, inv_d) = (s[l], d[l], inv_d[l]);
            let step: [isize; 3] = std::array::from_fn(|k| if d[k] >= 0.0 { 1 } else { -1 });
            let mut cur = [0usize; 3];
            let mut remaining = [0usize; 3];
            let mut t_max = [f64::INFINITY; 3];
            let mut t_delta = [f64::INFINITY; 3];
            for k in 0..3 {
                // Whole voxel indices: one conversion each and integer clamps, where float
                // floors, clamps and unsigned conversions measured a third of the set-up.
                let last_index = dims[k] as i64 - 1;
                let first = voxel_index(s[k] + t0[l] * d[k], last_index);
                let last = voxel_index(s[k] + t1[l] * d[k], last_index);
                cur[k] = first as usize;
                let span = if step[k] > 0 {
                    last - first
                } else {
                    first - last
                };
                remaining[k] = span.max(0) as usize;
                if remaining[k] > 0 {
                    t_delta[k] = inv_d[k].abs();
                    let boundary = if step[k] > 0 { first + 1 } else { first };
                    t_max[k] = (boundary as f64 - s[k]) * inv_d[k];
                }
            }
            *ray = VoxelRay {
                cur,
                flat: grid.flat(cur),
                step,
                stride: std::array::from_fn(|k| stride[k] * step[k]),
                t_max,
                t_delta,
                remaining,
                t: t_start[l],
                t_end: t_stop[l],
                done: false,
            };
        }
    }

    /// A traversal that visits no voxel.
    pub const EMPTY: VoxelRay = VoxelRay {
        cur: [0; 3],
        flat: 0,
        step: [1; 3],
        stride: [0; 3],
        t_max: [f64::INFINITY; 3],
        t_delta: [f64::INFINITY; 3],
        remaining: [0; 3],
        t: 0.0,
        t_end: 0.0,
        done: true,
    };
}

/// A point in a grid's voxel units, `(p - min) / voxel_size` per axis, as a traversal's set-up
/// computes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VoxelPoint([f64; 3]);

impl VoxelPoint {
    /// `p` (metric, in the grid's frame) in `grid`'s voxel units.
    #[inline]
    pub fn of(grid: &GridSpec, p: DVec3) -> VoxelPoint {
        VoxelPoint(std::array::from_fn(|k| {
            (p[k] - grid.min[k]) / grid.voxel_size[k]
        }))
    }

    /// The coordinates, voxel units.
    pub fn coords(&self) -> [f64; 3] {
        self.0
    }

    /// The voxel holding the point: [`GridSpec::voxel_of`] of the metric point, without
    /// converting it again.
    #[inline]
    pub fn voxel(&self, grid: &GridSpec) -> Option<[usize; 3]> {
        let mut ijk = [0usize; 3];
        for (k, index) in ijk.iter_mut().enumerate() {
            let x = self.0[k];
            // Below 0 (and NaN) no voxel holds it; from 0 up the floor is the truncation, one
            // conversion, which saturates far above any axis.
            if x.is_nan() || x < 0.0 {
                return None;
            }
            let i = x as i64;
            if i >= grid.dims[k] as i64 {
                return None;
            }
            *index = i as usize;
        }
        Some(ijk)
    }
}

/// The voxel holding coordinate `x` (voxel units) along an axis whose last voxel is `last`:
/// `x.floor().clamp(0.0, last as f64)` as a whole number (NaN gives 0), with one conversion.
#[inline]
pub(crate) fn voxel_index(x: f64, last: i64) -> i64 {
    whole_floor(x).clamp(0, last)
}

/// `x.floor()` as a whole number with one conversion: truncation, less one where it rounded up.
/// Saturates at the ends of `i64` (infinities included); NaN gives 0.
#[inline]
pub(crate) fn whole_floor(x: f64) -> i64 {
    let t = x as i64;
    t.saturating_sub(i64::from(t as f64 > x))
}

/// A traversal's state before its first step: what [`VoxelRay::for_each_flat`] steps through,
/// so that the same steps can run elsewhere (the GPU pass of camera visibility) and give the
/// same voxels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RaySteps {
    /// Flat index of the first voxel.
    pub flat: usize,
    /// Signed change of the flat index for a step along each axis.
    pub stride: [isize; 3],
    /// Segment parameter of the next face along each axis (infinite where no step remains).
    pub t_max: [f64; 3],
    /// Segment parameter between faces along each axis (infinite where no step remains).
    pub t_delta: [f64; 3],
    /// Steps left along each axis.
    pub remaining: [usize; 3],
}

impl VoxelRay {
    /// The steps of this traversal, `None` when it visits no voxel.
    pub fn steps(&self) -> Option<RaySteps> {
        (!self.done).then_some(RaySteps {
            flat: self.flat,
            stride: self.stride,
            t_max: self.t_max,
            t_delta: self.t_delta,
            remaining: self.remaining,
        })
    }

    /// Skips the voxels this traversal leaves before segment parameter `t`: it takes every face
    /// crossing whose parameter is below `t`, axis by axis. The traversal takes crossings in
    /// order of their parameters, so those below `t` come before all others whatever the order
    /// among them: the state reached is one the traversal passes through, and it goes on from
    /// there exactly as it would have (at the voxel it is in at `t`). The parameters are the
    /// traversal's own sums, so no rounding can tell the two apart.
    pub fn skip_before(&mut self, t: f64) {
        if self.done {
            return;
        }
        // Axis by axis in registers: a crossing is then one addition, where the fields in
        // memory (the rays of a batch are set up and skipped where they lie) made it a chain
        // of stores and loads.
        for k in 0..3 {
            let (mut t_max, remaining, t_delta) =
                (self.t_max[k], self.remaining[k], self.t_delta[k]);
            let mut taken = 0;
            let mut last = self.t;
            while taken < remaining && t_max < t {
                last = t_max;
                t_max += t_delta;
                taken += 1;
            }
            if taken == 0 {
                continue;
            }
            self.t = self.t.max(last);
            self.cur[k] = (self.cur[k] as isize + self.step[k] * taken as isize) as usize;
            self.flat = (self.flat as isize + self.stride[k] * taken as isize) as usize;
            self.remaining[k] = remaining - taken;
            // No face is left along the axis once its last step is taken.
            self.t_max[k] = if taken == remaining {
                f64::INFINITY
            } else {
                t_max
            };
        }
    }

    /// Takes the next face crossing along `axis`: into the neighbouring voxel, with one step
    /// fewer left along that axis (and none: its next face at infinity).
    #[inline]
    fn cross(&mut self, axis: usize) {
        self.cur[axis] = (self.cur[axis] as isize + self.step[axis]) as usize;
        self.flat = (self.flat as isize + self.stride[axis]) as usize;
        self.remaining[axis] -= 1;
        self.t_max[axis] = if self.remaining[axis] > 0 {
            self.t_max[axis] + self.t_delta[axis]
        } else {
            f64::INFINITY
        };
    }

    /// Calls `visit` with the flat index of each voxel in order, stopping early when it returns
    /// `false`. The same voxels as the iterator, without the entry/exit parameters; this is the
    /// hot loop of the visibility passes.
    #[inline]
    pub fn for_each_flat(&self, visit: impl FnMut(usize) -> bool) {
        self.walk::<false>([0; 3], visit);
    }

    /// Calls `visit` with the flat index of each voxel in order, up to (and without) the first
    /// one whose index along `axis` reaches `bound`: is at or past it in the direction the
    /// traversal moves along that axis, which it does not turn back from. The voxels
    /// [`VoxelRay::for_each_flat`] visits before that one; all of them when it never gets there.
    #[inline]
    pub fn for_each_flat_until(&self, axis: usize, bound: usize, mut visit: impl FnMut(usize)) {
        let (at, left) = (self.cur[axis] as isize, self.remaining[axis] as isize);
        let (bound, step) = (bound as isize, self.step[axis]);
        let last = at + step * left;
        // How far `bound` lies ahead of the voxel now, and of the last voxel, along the axis.
        let (ahead, beyond_last) = ((bound - at) * step, (bound - last) * step);
        if self.done || ahead <= 0 {
            return;
        }
        // Reached once fewer than `1 - beyond_last` steps are left along the axis.
        let mut fewer_than = [0; 3];
        fewer_than[axis] = (1 - beyond_last).max(0) as usize;
        self.walk::<true>(fewer_than, |f| {
            visit(f);
            true
        });
    }

    /// The walk of [`VoxelRay::for_each_flat`]; when `BOUNDED`, it also stops before the first
    /// voxel entered along an axis with fewer than `fewer_than` of that axis' steps left.
    #[inline(always)]
    fn walk<const BOUNDED: bool>(
        &self,
        [qx, qy, qz]: [usize; 3],
        mut visit: impl FnMut(usize) -> bool,
    ) {
        if self.done {
            return;
        }
        // Scalars in registers and plain branches: a ray's step pattern is regular enough for
        // the branch predictor, which measured 4x faster here than a branch-free select.
        let [mut tx, mut ty, mut tz] = self.t_max;
        let [dx, dy, dz] = self.t_delta;
        let [sx, sy, sz] = self.stride;
        let [mut rx, mut ry, mut rz] = self.remaining;
        let mut flat = self.flat as isize;
        if !visit(flat as usize) {
            return;
        }
        for _ in 0..rx + ry + rz {
            if tx < ty && tx < tz {
                flat += sx;
                rx -= 1;
                if BOUNDED && rx < qx {
                    return;
                }
                tx = if rx == 0 { f64::INFINITY } else { tx + dx };
            } else if ty < tz {
                flat += sy;
                ry -= 1;
                if BOUNDED && ry < qy {
                    return;
                }
                ty = if ry == 0 { f64::INFINITY } else { ty + dy };
            } else {
                flat += sz;
                rz -= 1;
                if BOUNDED && rz < qz {
                    return;
                }
                tz = if rz == 0 { f64::INFINITY } else { tz + dz };
            }
            if !visit(flat as usize) {
                return;
            }
        }
    }
}

impl Iterator for VoxelRay {
    type Item = RayVoxel;

    #[inline]
    fn next(&mut self) -> Option<RayVoxel> {
        if self.done {
            return None;
        }
        // The axis whose next face comes first; ties go to the later axis, as in Algorithm 1.
        let axis = if self.t_max[0] < self.t_max[1] {
            if self.t_max[0] < self.t_max[2] { 0 } else { 2 }
        } else if self.t_max[1] < self.t_max[2] {
            1
        } else {
            2
        };
        let item = RayVoxel {
            ijk: self.cur,
            flat: self.flat,
            t_enter: self.t,
            t_exit: self.t_max[axis].min(self.t_end),
        };
        if self.remaining[axis] == 0 {
            self.done = true;
        } else {
            self.t = self.t_max[axis];
            self.cross(axis);
        }
        Some(item)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_grid(dims: [usize; 3]) -> GridSpec {
        GridSpec {
            min: [0.0; 3],
            voxel_size: [1.0; 3],
            dims,
        }
    }

    fn cells(g: &GridSpec, a: [f64; 3], b: [f64; 3]) -> Vec<[usize; 3]> {
        VoxelRay::new(g, DVec3::from(a), DVec3::from(b))
            .map(|v| v.ijk)
            .collect()
    }

    /// A grid with a different voxel edge and count per axis, off the origin.
    fn odd_grid() -> GridSpec {
        GridSpec {
            min: [-2.0, 1.0, -1.0],
            voxel_size: [0.4, 0.5, 0.3],
            dims: [12, 9, 7],
        }
    }

    /// A random point in and around [`odd_grid`].
    fn around_odd_grid(r: &mut crate::rng::Rng) -> DVec3 {
        DVec3::new(r.range(-4.0, 5.0), r.range(-1.0, 7.0), r.range(-2.0, 2.0))
    }

    #[test]
    fn a_batch_sets_up_each_ray_as_it_would_be_alone() {
        // Segments from one start (inside, outside, on a face) to ends of every kind: random,
        // along an axis, on faces, equal to the start, outside the grid, non-finite.
        let g = odd_grid();
        let mut r = crate::rng::Rng::new(17);
        for start in [
            DVec3::new(0.1, 3.0, 0.2),
            DVec3::new(-6.0, 3.0, 0.2),
            DVec3::new(0.0, 1.5, 0.2),
        ] {
            let specials = [
                start + DVec3::X * 3.0,
                start - DVec3::Z * 9.0,
                DVec3::new(2.8, 5.5, 1.1),
                start,
                DVec3::new(40.0, -30.0, 9.0),
                DVec3::new(f64::NAN, 0.0, 0.0),
                DVec3::new(0.0, f64::INFINITY, 0.0),
            ];
            let ends: Vec<DVec3> = specials
                .into_iter()
                .chain((0..2000).map(|_| around_odd_grid(&mut r)))
                .collect();
            // Batches of every length, so that rays run in fans of four and alone.
            for batch in ends.chunks(7) {
                let point = |p| VoxelPoint::of(&g, p);
                let segments: Vec<_> = batch.iter().map(|&e| (point(start), point(e))).collect();
                // Slots holding a ray of an earlier batch, one more than needed.
                let stale = VoxelRay::new(&g, DVec3::new(0.3, 0.2, 0.1), DVec3::new(3.9, 6.5, 1.5));
                let mut lanes = vec![stale; batch.len() + 1];
                VoxelRay::set_up_each(&g, &segments, &mut lanes);
                for (lane, &end) in lanes.into_iter().zip(batch) {
                    let alone = VoxelRay::new(&g, start, end);
                    // Every field, bit for bit (the debug form tells -0.0 from 0.0).
                    assert_eq!(
                        format!("{lane:?}"),
                        format!("{alone:?}"),
                        "{start} -> {end}"
                    );
                    let cells =
                        |ray: VoxelRay| ray.map(|v| (v.flat, v.t_enter)).collect::<Vec<_>>();
                    assert_eq!(cells(lane), cells(alone), "{start} -> {end}");
                }
            }
        }
    }

    #[test]
    fn walking_until_an_index_stops_where_the_full_walk_reaches_it() {
        // The voxels before the first whose index along the axis is at or past the bound in
        // the direction of travel (the sign of the segment along the axis, + for none).
        let g = odd_grid();
        let mut r = crate::rng::Rng::new(31);
        let mut stopped = 0;
        for i in 0..3000 {
            let start = around_odd_grid(&mut r);
            let end = if i % 7 == 0 {
                start + DVec3::Y * 2.0
            } else {
                around_odd_grid(&mut r)
            };
            let full: Vec<RayVoxel> = VoxelRay::new(&g, start, end).collect();
            let d = |k: usize| VoxelPoint::of(&g, end).0[k] - VoxelPoint::of(&g, start).0[k];
            for axis in 0..3 {
                let step: isize = if d(axis) >= 0.0 { 1 } else { -1 };
                for bound in 0..g.dims[axis] {
                    let reached =
                        |v: &RayVoxel| (v.ijk[axis] as isize - bound as isize) * step >= 0;
                    let until = full.iter().position(reached).unwrap_or(full.len());
                    let mut got = Vec::new();
                    VoxelRay::new(&g, start, end).for_each_flat_until(axis, bound, |f| got.push(f));
                    let want: Vec<usize> = full[..until].iter().map(|v| v.flat).collect();
                    assert_eq!(got, want, "{start} -> {end}, axis {axis}, bound {bound}");
                    stopped += usize::from(until > 0 && until < full.len());
                }
            }
        }
        assert!(stopped > 10_000, "{stopped} walks stopped part way");
    }

    #[test]
    fn skipping_leaves_the_rest_of_the_traversal_as_it_was() {
        // After `skip_before(t)` a traversal is the full one from the first voxel it leaves at
        // or after `t` (its last voxel when it leaves none), entry parameter included.
        let g = odd_grid();
        let mut r = crate::rng::Rng::new(29);
        let mut skipped = 0;
        for i in 0..3000 {
            let start = if i % 3 == 0 {
                DVec3::new(0.0, 1.5, 0.2)
            } else {
                around_odd_grid(&mut r)
            };
            let end = if i % 5 == 0 {
                start + DVec3::X * 3.0
            } else {
                around_odd_grid(&mut r)
            };
            let full: Vec<RayVoxel> = VoxelRay::new(&g, start, end).collect();
            let cuts = [r.range(-0.2, 1.2), f64::INFINITY, f64::NEG_INFINITY];
            let at_faces = full.iter().map(|v| v.t_exit);
            for t in cuts.into_iter().chain(at_faces) {
                let mut ray = VoxelRay::new(&g, start, end);
                ray.skip_before(t);
                let rest: Vec<RayVoxel> = ray.collect();
                let from = full
                    .iter()
                    .position(|v| v.t_exit >= t)
                    .unwrap_or(full.len().saturating_sub(1));
                assert_eq!(
                    rest,
                    full[from.min(full.len())..],
                    "{start} -> {end}, t {t}"
                );
                skipped += from;
            }
        }
        assert!(skipped > 10_000);
    }

    #[test]
    fn a_voxel_point_lies_in_the_grids_voxel() {
        let g = odd_grid();
        let mut r = crate::rng::Rng::new(31);
        let faces = (0..200).map(|i| {
            let k = i % 3;
            let mut p = DVec3::new(0.1, 2.3, 0.2);
            p[k] = g.min[k] + (i / 3 % 14) as f64 * g.voxel_size[k] - g.voxel_size[k];
            p
        });
        let random = (0..5000)
            .map(|_| DVec3::new(r.range(-5.0, 5.0), r.range(-1.0, 7.0), r.range(-3.0, 2.0)));
        let odd = [
            DVec3::new(f64::NAN, 2.0, 0.0),
            DVec3::new(0.0, f64::INFINITY, 0.0),
            DVec3::new(0.0, 2.0, f64::NEG_INFINITY),
            DVec3::new(-1e300, 2.0, 0.0),
            DVec3::new(1e300, 2.0, 0.0),
            DVec3::new(-2.0, 1.0, -1.0),
            DVec3::from(g.max()),
        ];
        for p in faces.chain(random).chain(odd) {
            assert_eq!(VoxelPoint::of(&g, p).voxel(&g), g.voxel_of(p), "{p}");
        }
    }

    #[test]
    fn a_voxel_index_is_the_clamped_floor() {
        let mut r = crate::rng::Rng::new(5);
        let wide: Vec<f64> = (0..20_000)
            .map(|i| {
                let x = r.range(-30.0, 230.0);
                [x, x.round(), x * 1e13, -x * 1e17][i % 4]
            })
            .collect();
        let special = [
            -0.0,
            0.5,
            -0.5,
            -1.0,
            -1.5,
            -2.0,
            199.0,
            199.999,
            200.0,
            1e-300,
            -1e-300,
            1e300,
            -1e300,
            9.3e18,
            -9.3e18,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for last in [0, 1, 199] {
            for x in wide.iter().copied().chain(special) {
                let want = x.floor().clamp(0.0, last as f64) as i64;
                assert_eq!(voxel_index(x, last), want, "{x} in [0, {last}]");
            }
            assert_eq!(voxel_index(f64::NAN, last), 0);
        }
    }

    #[test]
    fn end_on_a_face_stops_before_it() {
        let g = unit_grid([5, 5, 5]);
        assert_eq!(
            cells(&g, [0.5, 0.5, 0.5], [3.0, 0.5, 0.5]),
            vec![[0, 0, 0], [1, 0, 0], [2, 0, 0]]
        );
        assert_eq!(
            cells(&g, [3.0, 0.5, 0.5], [0.5, 0.5, 0.5]),
            vec![[2, 0, 0], [1, 0, 0], [0, 0, 0]]
        );
    }

    #[test]
    fn ray_in_a_face_takes_the_positive_side() {
        let g = unit_grid([5, 5, 5]);
        assert_eq!(
            cells(&g, [0.2, 1.0, 2.0], [2.5, 1.0, 2.0]),
            vec![[0, 1, 2], [1, 1, 2], [2, 1, 2]]
        );
        // On the max face of the grid it belongs to no voxel.
        assert!(cells(&g, [0.2, 5.0, 2.0], [2.5, 5.0, 2.0]).is_empty());
    }

    #[test]
    fn zero_length_and_outside() {
        let g = unit_grid([4, 4, 4]);
        assert_eq!(cells(&g, [1.5, 2.5, 3.5], [1.5, 2.5, 3.5]), vec![[1, 2, 3]]);
        assert!(cells(&g, [9.0, 9.0, 9.0], [9.0, 9.0, 9.0]).is_empty());
        assert!(cells(&g, [-1.0, 0.5, 0.5], [-0.5, 3.5, 0.5]).is_empty());
        assert!(cells(&g, [f64::NAN, 0.5, 0.5], [1.0, 1.0, 1.0]).is_empty());
        // Ending exactly on the grid's min face only touches it.
        assert!(cells(&g, [-1.0, 0.5, 0.5], [0.0, 0.5, 0.5]).is_empty());
        // Starting outside: clipped at the grid face.
        assert_eq!(
            cells(&g, [-3.0, 0.5, 0.5], [1.5, 0.5, 0.5]),
            vec![[0, 0, 0], [1, 0, 0]]
        );
    }

    #[test]
    fn diagonal_steps_are_face_neighbours() {
        let g = unit_grid([4, 4, 4]);
        let c = cells(&g, [0.5, 0.5, 0.5], [3.5, 3.5, 3.5]);
        assert_eq!(c.first(), Some(&[0, 0, 0]));
        assert_eq!(c.last(), Some(&[3, 3, 3]));
        assert_eq!(c.len(), 10);
    }

    #[test]
    fn t_values_are_monotone() {
        let g = unit_grid([8, 8, 8]);
        let v: Vec<_> =
            VoxelRay::new(&g, DVec3::new(0.3, 0.1, 0.7), DVec3::new(7.2, 5.9, 2.1)).collect();
        assert!((v[0].t_enter - 0.0).abs() < 1e-12);
        assert!((v.last().unwrap().t_exit - 1.0).abs() < 1e-12);
        for w in v.windows(2) {
            assert!(w[0].t_exit <= w[1].t_exit);
            assert!((w[0].t_exit - w[1].t_enter).abs() < 1e-12);
        }
    }
}
