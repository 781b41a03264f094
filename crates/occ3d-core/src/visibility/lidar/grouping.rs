//! A cloud's rays grouped by origin, for clouds whose points come in any order: a user's file
//! may interleave its sweeps, and only a sweep's rays in one run share the sweep's cover
//! ([`super::cover`]). A counting sort on the origins' exact bits, stable and by fixed-size
//! chunks, so that the grouped order (and with it the result) is the same whatever the thread
//! count. The groups come in the order of a walk from each origin to the nearest one left, as
//! the sweeps of a drive come, so that a sweep's cover finds the space near its origin marked
//! by the sweeps before it. Grouping changes nothing but speed: the traversed voxels and the
//! points' hits are those of every ray, in any order.

use glam::Vec3;
use rayon::prelude::*;
use rustc_hash::FxHashMap;

use super::LidarRays;
use super::sweeps::MIN_COVERED_RAYS;
use crate::par_scan::SCAN_CHUNK;

/// Distinct origins one chunk may hold before the cloud counts as having too many to group.
const MAX_CHUNK_ORIGINS: usize = 4096;

/// Points, origins and labels of a grouped cloud.
pub(super) struct GroupedRays {
    points: Vec<Vec3>,
    origins: Vec<Vec3>,
    labels: Vec<u8>,
}

impl GroupedRays {
    /// The grouped rays, borrowed.
    pub(super) fn rays(&self) -> LidarRays<'_> {
        LidarRays {
            points: &self.points,
            origins: &self.origins,
            labels: &self.labels,
        }
    }
}

/// An origin's exact bits.
type Key = [u32; 3];

fn key(o: Vec3) -> Key {
    [o.x.to_bits(), o.y.to_bits(), o.z.to_bits()]
}

/// The origin whose bits `k` holds.
fn origin_of(k: Key) -> Vec3 {
    Vec3::from_array(k.map(f32::from_bits))
}

/// One chunk's distinct origins in order of first appearance, how many of its points each
/// holds, and each point's origin as an index into `keys`.
struct ChunkGroups {
    keys: Vec<Key>,
    counts: Vec<usize>,
    local: Vec<u16>,
}

/// The [`ChunkGroups`] of a chunk of `origins`, or `None` when it holds more than
/// [`MAX_CHUNK_ORIGINS`] origins.
fn chunk_groups(origins: &[Vec3]) -> Option<ChunkGroups> {
    let mut index: FxHashMap<Key, u16> = FxHashMap::default();
    let mut keys = Vec::new();
    let mut last: Option<(Key, u16)> = None;
    let mut local = Vec::with_capacity(origins.len());
    for &o in origins {
        let k = key(o);
        let id = match last {
            Some((at, id)) if at == k => id,
            _ => {
                let id = match index.get(&k) {
                    Some(&id) => id,
                    None if keys.len() == MAX_CHUNK_ORIGINS => return None,
                    None => {
                        let id = keys.len() as u16;
                        keys.push(k);
                        index.insert(k, id);
                        id
                    }
                };
                last = Some((k, id));
                id
            }
        };
        local.push(id);
    }
    let mut counts = vec![0; keys.len()];
    for &l in &local {
        counts[l as usize] += 1;
    }
    Some(ChunkGroups {
        keys,
        counts,
        local,
    })
}

/// `rays` with the points of each origin together, or `None` where grouping cannot help: the
/// cloud's runs of one origin already average as many rays as a cover needs (a cloud grouped
/// by sweep, as the pipeline aggregates it, is told by this one cheap scan, before any origin
/// is hashed), or its origins are so many that a group would average fewer.
pub(super) fn group_by_origin(rays: LidarRays<'_>) -> Option<GroupedRays> {
    let n = rays.origins.len();
    if runs(rays.origins) * MIN_COVERED_RAYS <= n {
        return None;
    }
    let chunks: Vec<ChunkGroups> = rays
        .origins
        .par_chunks(SCAN_CHUNK)
        .map(chunk_groups)
        .collect::<Option<_>>()?;
    // Global group ids in order of first appearance, and where each chunk holds each group.
    let mut keys: Vec<Key> = Vec::new();
    let mut global: FxHashMap<Key, usize> = FxHashMap::default();
    let mut in_chunks: Vec<Vec<(usize, usize)>> = Vec::new();
    for (c, chunk) in chunks.iter().enumerate() {
        for (l, k) in chunk.keys.iter().enumerate() {
            let g = *global.entry(*k).or_insert_with(|| {
                keys.push(*k);
                in_chunks.push(Vec::new());
                keys.len() - 1
            });
            in_chunks[g].push((c, l));
        }
    }
    if keys.len() * MIN_COVERED_RAYS > n {
        return None;
    }
    // Zeroed by the kernel, page by page as the parallel copies first touch them.
    let mut grouped = GroupedRays {
        points: bytemuck::zeroed_vec(n),
        origins: bytemuck::zeroed_vec(n),
        labels: vec![0; n],
    };
    // The pieces (a group's points in one chunk) in their final order, each with the part of
    // the output it fills, handed to its chunk: disjoint slices, so that the chunks scatter
    // their points in parallel, each reading its own points in order.
    let mut per_chunk: Vec<Vec<Option<Piece<'_>>>> = chunks
        .iter()
        .map(|c| (0..c.keys.len()).map(|_| None).collect())
        .collect();
    let (mut points, mut origins, mut labels) = (
        &mut grouped.points[..],
        &mut grouped.origins[..],
        &mut grouped.labels[..],
    );
    for g in nearest_neighbour_chain(&keys) {
        for &(c, l) in &in_chunks[g] {
            let k = chunks[c].counts[l];
            let (p, p_rest) = std::mem::take(&mut points).split_at_mut(k);
            let (o, o_rest) = std::mem::take(&mut origins).split_at_mut(k);
            let (lb, l_rest) = std::mem::take(&mut labels).split_at_mut(k);
            per_chunk[c][l] = Some(Piece {
                points: p,
                origins: (o, origin_of(keys[g])),
                labels: lb,
                filled: 0,
            });
            (points, origins, labels) = (p_rest, o_rest, l_rest);
        }
    }
    chunks
        .par_iter()
        .zip(per_chunk)
        .enumerate()
        .for_each(|(c, (chunk, pieces))| {
            let mut pieces: Vec<Piece<'_>> = pieces
                .into_iter()
                .map(|p| p.expect("every origin of a chunk is in the chain"))
                .collect();
            for piece in &mut pieces {
                let (origins, origin) = &mut piece.origins;
                origins.fill(*origin);
            }
            for (k, &l) in chunk.local.iter().enumerate() {
                let i = c * SCAN_CHUNK + k;
                let piece = &mut pieces[l as usize];
                piece.points[piece.filled] = rays.points[i];
                piece.labels[piece.filled] = rays.labels[i];
                piece.filled += 1;
            }
        });
    Some(grouped)
}

/// The part of the grouped output that one origin's points in one chunk fill, in their order.
struct Piece<'a> {
    points: &'a mut [Vec3],
    /// Its part of the origins, all the one origin.
    origins: (&'a mut [Vec3], Vec3),
    labels: &'a mut [u8],
    filled: usize,
}

/// Origins beyond which the groups keep the order their origins first appear in: chaining them
/// costs the square of their count.
const MAX_CHAINED: usize = 4096;

/// The groups in the order of a walk from the first origin to the nearest one not yet visited,
/// and so on (ties to the origin that appeared first): consecutive sweeps then come from nearby
/// origins, as along a drive, so that a sweep's cover finds the space near its origin marked by
/// the sweeps cast before it.
fn nearest_neighbour_chain(keys: &[Key]) -> Vec<usize> {
    if keys.len() > MAX_CHAINED {
        return (0..keys.len()).collect();
    }
    let at: Vec<Vec3> = keys.iter().map(|&k| origin_of(k)).collect();
    let mut left: Vec<usize> = (1..keys.len()).collect();
    let mut chain = Vec::with_capacity(keys.len());
    chain.extend((!keys.is_empty()).then_some(0));
    let mut here = 0;
    while !left.is_empty() {
        let (i, _) = left
            .iter()
            .enumerate()
            .map(|(i, &g)| (i, at[g].distance_squared(at[here])))
            .fold(
                (0, f32::INFINITY),
                |best, c| if c.1 < best.1 { c } else { best },
            );
        here = left.remove(i);
        chain.push(here);
    }
    chain
}

/// Runs of consecutive points with one origin (bit for bit).
fn runs(origins: &[Vec3]) -> usize {
    let changes: usize = (1..origins.len().max(1))
        .into_par_iter()
        .with_min_len(SCAN_CHUNK)
        .filter(|&i| key(origins[i]) != key(origins[i - 1]))
        .count();
    usize::from(!origins.is_empty()) + changes
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::GridSpec;
    use crate::rng::Rng;
    use crate::taxonomy::OCC3D_NUSCENES;
    use crate::visibility::lidar::lidar_visibility;

    /// `n` points around origins `o(i)`, with labels from their index.
    fn cloud(n: usize, origin: impl Fn(usize) -> Vec3) -> (Vec<Vec3>, Vec<Vec3>, Vec<u8>) {
        let mut r = Rng::new(5);
        let points = (0..n)
            .map(|_| {
                let mut c = |lo, hi| r.range(lo, hi) as f32;
                Vec3::new(c(-45.0, 45.0), c(-45.0, 45.0), c(-1.5, 6.0))
            })
            .collect();
        let origins = (0..n).map(origin).collect();
        let labels = (0..n).map(|i| (i * 7 % 17) as u8).collect();
        (points, origins, labels)
    }

    fn rays<'a>(c: &'a (Vec<Vec3>, Vec<Vec3>, Vec<u8>)) -> LidarRays<'a> {
        LidarRays {
            points: &c.0,
            origins: &c.1,
            labels: &c.2,
        }
    }

    #[test]
    fn interleaved_origins_are_grouped_stably_nearest_origin_after_nearest() {
        // Three origins in turn over more than two scan chunks; a fourth, far away, appears last.
        let n = 2 * SCAN_CHUNK + 5000;
        let origin = |i: usize| match i % 3 {
            _ if i == n - 1 => Vec3::new(9.0, 0.0, 1.8),
            0 => Vec3::new(1.0, 0.0, 1.8),
            1 => Vec3::new(-2.0, 0.5, 1.8),
            _ => Vec3::new(1.0, 0.0, 1.8 + f32::EPSILON),
        };
        let c = cloud(n, origin);
        let g = group_by_origin(rays(&c)).expect("interleaved origins are grouped");
        // By hand: from the first origin, the nearest is the third (one float step above it),
        // then the second (3.04 m away), then the last (8 m from the first); within an origin
        // the points keep their order (a stable sort).
        let rank = |o: Vec3| match (o.x, o.z) {
            (1.0, 1.8) => 0,
            (1.0, _) => 1,
            (-2.0, _) => 2,
            _ => 3,
        };
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by_key(|&i| rank(c.1[i]));
        let want: Vec<Vec3> = order.iter().map(|&i| c.0[i]).collect();
        assert_eq!(g.points, want);
        assert_eq!(g.origins, order.iter().map(|&i| c.1[i]).collect::<Vec<_>>());
        assert_eq!(g.labels, order.iter().map(|&i| c.2[i]).collect::<Vec<_>>());
        assert_eq!(runs(&g.origins), 4);
    }

    #[test]
    fn grouped_clouds_and_clouds_of_many_origins_are_left_as_they_are() {
        let n = 3 * SCAN_CHUNK;
        let grouped = cloud(n, |i| Vec3::new((i / 5000) as f32, 0.0, 1.8));
        assert!(group_by_origin(rays(&grouped)).is_none());
        // A moving sensor: an origin per point, no group would reach a cover's size.
        let moving = cloud(n, |i| Vec3::new(i as f32 * 1e-4, 0.0, 1.8));
        assert!(group_by_origin(rays(&moving)).is_none());
        assert!(group_by_origin(rays(&cloud(0, |_| Vec3::ZERO))).is_none());
    }

    #[test]
    fn a_shuffled_cloud_gives_the_masks_of_the_grouped_one_bit_for_bit() {
        let n = 60_000;
        let c = cloud(n, |i| Vec3::new((i / 6000) as f32 * 0.7 - 3.0, 0.2, 1.8));
        let mut order: Vec<usize> = (0..n).collect();
        Rng::new(11).shuffle(&mut order);
        let pick = |v: &[Vec3]| order.iter().map(|&i| v[i]).collect::<Vec<_>>();
        let s = (
            pick(&c.0),
            pick(&c.1),
            order.iter().map(|&i| c.2[i]).collect(),
        );
        assert!(group_by_origin(rays(&s)).is_some());
        let grid = GridSpec::OCC3D_NUSCENES;
        let cast = |r| lidar_visibility(&grid, &OCC3D_NUSCENES, r, Default::default()).unwrap();
        let (a, b) = (cast(rays(&c)), cast(rays(&s)));
        assert!(a == b, "the shuffled cloud's masks differ");
        assert!(a.state.as_slice().iter().filter(|&&v| v == 1).count() > 10_000);
    }
}
