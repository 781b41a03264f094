//! A cloud's rays grouped by origin, for clouds whose points come in any order: a user's file
//! may interleave its sweeps, and only a sweep's rays in one run share the sweep's cover
//! ([`super::cover`]). A counting sort on the origins' exact bits, stable and by fixed-size
//! chunks, so that the grouped order (and with it the result) is the same whatever the thread
//! count; the groups come in the order their origins first appear. Grouping changes nothing
//! but speed: the traversed voxels and the points' hits are those of every ray, in any order.

use std::collections::HashMap;

use glam::Vec3;
use rayon::prelude::*;

use super::sweeps::MIN_COVERED_RAYS;
use super::{LidarRays, SCAN_CHUNK};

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

/// One chunk's distinct origins in order of first appearance and each point's index among them.
struct ChunkOrigins {
    keys: Vec<Key>,
    local: Vec<u16>,
}

fn chunk_origins(origins: &[Vec3]) -> Option<ChunkOrigins> {
    let mut index: HashMap<Key, u16> = HashMap::new();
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
    Some(ChunkOrigins { keys, local })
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
    let chunks: Vec<ChunkOrigins> = rays
        .origins
        .par_chunks(SCAN_CHUNK)
        .map(chunk_origins)
        .collect::<Option<_>>()?;
    // Global group ids in order of first appearance, and each chunk's local-to-global map.
    let mut global: HashMap<Key, u32> = HashMap::new();
    let to_global: Vec<Vec<u32>> = chunks
        .iter()
        .map(|c| {
            c.keys
                .iter()
                .map(|k| {
                    let next = global.len() as u32;
                    *global.entry(*k).or_insert(next)
                })
                .collect()
        })
        .collect();
    let groups = global.len();
    if groups * MIN_COVERED_RAYS > n {
        return None;
    }
    // Each chunk's points split by group, then the groups laid end to end, chunk after chunk.
    let per_chunk: Vec<Vec<Vec<usize>>> = chunks
        .par_iter()
        .zip(&to_global)
        .enumerate()
        .map(|(c, (chunk, map))| {
            let mut by_group: Vec<Vec<usize>> = vec![Vec::new(); groups];
            for (i, &l) in chunk.local.iter().enumerate() {
                by_group[map[l as usize] as usize].push(c * SCAN_CHUNK + i);
            }
            by_group
        })
        .collect();
    let order: Vec<usize> = (0..groups)
        .flat_map(|g| per_chunk.iter().flat_map(move |c| c[g].iter().copied()))
        .collect();
    Some(GroupedRays {
        points: order.par_iter().map(|&i| rays.points[i]).collect(),
        origins: order.par_iter().map(|&i| rays.origins[i]).collect(),
        labels: order.par_iter().map(|&i| rays.labels[i]).collect(),
    })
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
    fn interleaved_origins_are_grouped_stably_in_order_of_first_appearance() {
        // Three origins in turn over more than two scan chunks; the third first appears last.
        let n = 2 * SCAN_CHUNK + 5000;
        let origin = |i: usize| match i % 3 {
            _ if i == n - 1 => Vec3::new(9.0, 0.0, 1.8),
            0 => Vec3::new(1.0, 0.0, 1.8),
            1 => Vec3::new(-2.0, 0.5, 1.8),
            _ => Vec3::new(1.0, 0.0, 1.8 + f32::EPSILON),
        };
        let c = cloud(n, origin);
        let g = group_by_origin(rays(&c)).expect("interleaved origins are grouped");
        // Brute force: a stable sort on the first appearance of each origin's bits.
        let mut first: Vec<Key> = Vec::new();
        for &o in &c.1 {
            if !first.contains(&key(o)) {
                first.push(key(o));
            }
        }
        let rank = |o: Vec3| first.iter().position(|&k| k == key(o)).unwrap();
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
