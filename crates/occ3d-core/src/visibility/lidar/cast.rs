//! Casting the rays of some sweeps into a mark map, each point also counted in its voxel
//! ([`Hits`]). Each point is converted to voxel units once, for its own voxel and its ray; a
//! run of points from one origin converts the origin once; the rays that must be walked are set
//! up in batches ([`VoxelRay::set_up_each`]) and then walked, each as far as its sweep's cover
//! requires.

use std::ops::Range;

use super::LidarRays;
use super::cover::{OriginCover, Walk, walk_ray};
use super::hits::Hits;
use super::shared_marks::SharedMarks;
use crate::grid::GridSpec;
use crate::raycast::{VoxelPoint, VoxelRay};
use crate::visibility::blocks_in_order;

/// Rays set up and walked together.
const BATCH: usize = 256;

/// Some points: one covered sweep with its cover, or any run of points walked in full.
pub(super) struct SweepRays {
    pub points: Range<usize>,
    pub cover: Option<OriginCover>,
}

/// Casts the rays of `sweeps`, which split the points in order, into `marks`, in parallel
/// blocks taken in order (so that a sweep's cover sees the marks of the sweeps before it);
/// returns each block's hit entries.
pub(super) fn cast<M: SharedMarks>(
    grid: &GridSpec,
    rays: LidarRays<'_>,
    outside_too: bool,
    sweeps: &[SweepRays],
    marks: &M,
) -> Vec<Vec<u64>> {
    let n_points = sweeps.last().map_or(0, |s| s.points.end);
    let (_, hits) = blocks_in_order(
        n_points,
        || (),
        |block, _| {
            let mut cast = BlockCast {
                grid,
                rays,
                outside_too,
                marks,
                hits: Hits::new(grid.len(), block.len() / 4),
                batch: Batch::new(),
            };
            let first = sweeps.partition_point(|s| s.points.end <= block.start);
            for sweep in sweeps[first..]
                .iter()
                .take_while(|s| s.points.start < block.end)
            {
                let points = sweep.points.start.max(block.start)..sweep.points.end.min(block.end);
                match &sweep.cover {
                    Some(cover) => cast.covered(points, cover),
                    None => cast.in_full(points),
                }
            }
            cast.batch.flush(grid, marks);
            cast.hits.into_entries()
        },
    );
    hits
}

/// The casting of one block: its points' hits and its rays waiting to be walked.
struct BlockCast<'a, M> {
    grid: &'a GridSpec,
    rays: LidarRays<'a>,
    outside_too: bool,
    marks: &'a M,
    hits: Hits,
    batch: Batch,
}

impl<M: SharedMarks> BlockCast<'_, M> {
    /// Point `i` in voxel units, counted in its voxel; `None` where its ray is not cast.
    #[inline(always)]
    fn point(&mut self, i: usize) -> Option<VoxelPoint> {
        let p = VoxelPoint::of(self.grid, self.rays.points[i].as_dvec3());
        match p.voxel(self.grid) {
            Some(ijk) => self.hits.push(self.grid.flat(ijk), self.rays.labels[i]),
            None if !self.outside_too => return None,
            None => {}
        }
        Some(p)
    }

    /// The points of a covered sweep: one origin, converted with the cover.
    fn covered(&mut self, points: Range<usize>, cover: &OriginCover) {
        let marks = self.marks;
        let safe = |run| marks.all_marked(run);
        for i in points {
            let Some(p) = self.point(i) else { continue };
            let walk = cover.walk(self.grid, p, &safe);
            if walk != Walk::Nothing {
                self.batch.push(self.grid, (p, cover.origin()), walk, marks);
            }
        }
    }

    /// Points whose origin may change from one to the next, walked in full: the last origin
    /// converted is kept.
    fn in_full(&mut self, points: Range<usize>) {
        let mut origin = None;
        for i in points {
            let Some(p) = self.point(i) else { continue };
            let o = self.rays.origins[i];
            let end = match origin {
                Some((at, end)) if at == o => end,
                _ => {
                    let end = VoxelPoint::of(self.grid, o.as_dvec3());
                    origin = Some((o, end));
                    end
                }
            };
            self.batch.push(self.grid, (p, end), Walk::Full, self.marks);
        }
    }
}

/// Rays waiting to be set up and walked, with what each walk must visit; the set-up slots are
/// kept between batches so that no batch allocates or refills them.
struct Batch {
    segments: Vec<(VoxelPoint, VoxelPoint)>,
    walks: Vec<Walk>,
    set_up: Vec<VoxelRay>,
}

impl Batch {
    fn new() -> Batch {
        Batch {
            segments: Vec::with_capacity(BATCH),
            walks: Vec::with_capacity(BATCH),
            set_up: vec![VoxelRay::EMPTY; BATCH],
        }
    }

    fn push<M: SharedMarks>(
        &mut self,
        grid: &GridSpec,
        segment: (VoxelPoint, VoxelPoint),
        walk: Walk,
        marks: &M,
    ) {
        self.segments.push(segment);
        self.walks.push(walk);
        if self.segments.len() == BATCH {
            self.flush(grid, marks);
        }
    }

    /// Sets up and walks the rays waiting, marking every voxel they visit.
    fn flush<M: SharedMarks>(&mut self, grid: &GridSpec, marks: &M) {
        VoxelRay::set_up_each(grid, &self.segments, &mut self.set_up);
        for (ray, &walk) in self.set_up.iter().zip(&self.walks) {
            walk_ray(ray, walk, |f| marks.mark(f));
        }
        self.segments.clear();
        self.walks.clear();
    }
}
