//! Per-frame statistics the inspector shows (class histogram, occupied and observed counts,
//! general-object instances): computed in one pass when a frame loads, then kept up to date from
//! each edit's sparse delta, so no panel walks the grid on a repaint.

use std::collections::BTreeMap;

use glam::DVec3;
use rayon::prelude::*;

use super::instances::InstanceInfo;
use crate::edit::delta::{Delta, Field};
use crate::grid::GridSpec;
use crate::label::OccLabel;

/// Voxel count and index sums of one general-object instance.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct InstanceSums {
    voxels: u64,
    index_sum: [u64; 3],
}

/// The statistics of one label.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameStats {
    grid: GridSpec,
    free: u8,
    /// Voxels per class id (all 256 ids, so no edit can index past it).
    classes: Vec<u64>,
    lidar_observed: u64,
    camera_observed: u64,
    instances: BTreeMap<u16, InstanceSums>,
}

impl FrameStats {
    /// The statistics of `label`: the class histogram and mask counts in parallel (integer
    /// sums, the same whatever the thread count), the instances' sums in voxel order.
    pub fn of(label: &OccLabel) -> FrameStats {
        let histogram = |chunk: &[u8]| {
            let mut h = vec![0u64; 256];
            for &s in chunk {
                h[s as usize] += 1;
            }
            h
        };
        let add = |mut a: Vec<u64>, b: Vec<u64>| {
            a.iter_mut().zip(&b).for_each(|(x, y)| *x += y);
            a
        };
        let (classes, (lidar_observed, camera_observed)) = rayon::join(
            || {
                label
                    .semantics
                    .as_slice()
                    .par_chunks(1 << 20)
                    .map(histogram)
                    .reduce(|| vec![0u64; 256], add)
            },
            || {
                rayon::join(
                    || label.mask_lidar.count_nonzero() as u64,
                    || label.mask_camera.count_nonzero() as u64,
                )
            },
        );
        let mut stats = FrameStats {
            grid: label.grid,
            free: label.taxonomy().free_id(),
            classes,
            lidar_observed,
            camera_observed,
            instances: BTreeMap::new(),
        };
        if let Some(ids) = &label.go_instances {
            for (f, &id) in ids.as_slice().iter().enumerate() {
                if id != 0 {
                    stats.move_instance_voxel(f, 0, id);
                }
            }
        }
        stats
    }

    /// Follows `delta` applied forwards (an apply or redo) or backwards (an undo).
    pub fn follow(&mut self, delta: &Delta, forwards: bool) {
        for c in &delta.changes {
            let (from, to) = if forwards {
                (c.before, c.after)
            } else {
                (c.after, c.before)
            };
            let flag = |v: u16| u64::from(v != 0);
            match c.field {
                Field::Semantics => {
                    self.classes[from as usize] -= 1;
                    self.classes[to as usize] += 1;
                }
                Field::MaskLidar => {
                    self.lidar_observed = self.lidar_observed + flag(to) - flag(from);
                }
                Field::MaskCamera => {
                    self.camera_observed = self.camera_observed + flag(to) - flag(from);
                }
                Field::GoInstances => self.move_instance_voxel(c.voxel as usize, from, to),
            }
        }
    }

    fn move_instance_voxel(&mut self, flat: usize, from: u16, to: u16) {
        let ijk = self.grid.unflat(flat).map(|v| v as u64);
        if from != 0
            && let Some(s) = self.instances.get_mut(&from)
        {
            s.voxels -= 1;
            (0..3).for_each(|a| s.index_sum[a] -= ijk[a]);
            if s.voxels == 0 {
                self.instances.remove(&from);
            }
        }
        if to != 0 {
            let s = self.instances.entry(to).or_default();
            s.voxels += 1;
            (0..3).for_each(|a| s.index_sum[a] += ijk[a]);
        }
    }

    /// Voxels per class id, for ids `0..n`.
    pub fn class_counts(&self, n: usize) -> &[u64] {
        &self.classes[..n]
    }

    /// Occupied (non-free) voxels.
    pub fn occupied(&self) -> u64 {
        self.classes.iter().sum::<u64>() - self.classes[self.free as usize]
    }

    /// Voxels with `mask_lidar` set.
    pub fn lidar_observed(&self) -> u64 {
        self.lidar_observed
    }

    /// Voxels with `mask_camera` set.
    pub fn camera_observed(&self) -> u64 {
        self.camera_observed
    }

    /// The general-object instances, by id.
    pub fn instances(&self) -> Vec<InstanceInfo> {
        self.instances
            .iter()
            .map(|(&id, s)| {
                let n = s.voxels as f64;
                let centroid = DVec3::from_array(std::array::from_fn(|a| {
                    self.grid.min[a] + (s.index_sum[a] as f64 / n + 0.5) * self.grid.voxel_size[a]
                }));
                InstanceInfo {
                    id,
                    voxels: s.voxels as usize,
                    centroid,
                    distance: centroid.truncate().length(),
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::edit::EditCommand;
    use crate::edit::EditSession;
    use crate::grid::Dense3;
    use crate::label::Flavour;
    use crate::rng::Rng;

    #[test]
    fn following_the_deltas_of_random_edits_equals_recomputing() {
        let mut r = Rng::new(5);
        let mut label = OccLabel::empty(GridSpec::OCC3D_NUSCENES, Flavour::Nuscenes);
        let n = label.grid.len();
        let mut ids = vec![0u16; n];
        for (f, id) in ids.iter_mut().enumerate() {
            if r.f64() < 0.05 {
                label.semantics.as_mut_slice()[f] = r.below(17) as u8;
                label.mask_lidar.as_mut_slice()[f] = 1;
            }
            if label.semantics.as_slice()[f] == 0 {
                *id = 1 + r.below(4) as u16;
            }
        }
        label.go_instances = Some(Dense3::from_vec(label.grid.dims, ids).unwrap());
        let mut stats = FrameStats::of(&label);
        let mut session = EditSession::new();
        for step in 0..40 {
            let voxels: Vec<u32> = (0..200).map(|_| r.below(n as u64) as u32).collect();
            let command = match step % 4 {
                0 => EditCommand::SetClass {
                    voxels,
                    class: r.below(18) as u8,
                },
                1 => EditCommand::SetMask {
                    voxels,
                    mask: crate::edit::Mask::Camera,
                    value: r.f64() < 0.5,
                },
                2 => EditCommand::MergeInstances {
                    keep: 1,
                    merge: 2 + r.below(3) as u16,
                },
                _ => EditCommand::RelabelInstance {
                    instance: 1 + r.below(4) as u16,
                    class: r.below(17) as u8,
                },
            };
            if session.apply(&mut label, "test", command).is_ok() {
                stats.follow(&session.history().last().unwrap().delta, true);
            }
            if step % 3 == 2 && session.undo(&mut label) {
                stats.follow(&session.redoable().last().unwrap().delta, false);
            }
            assert_eq!(stats.classes, FrameStats::of(&label).classes, "step {step}");
            assert_eq!(stats, FrameStats::of(&label), "step {step}");
        }
        // The instances against sums of voxel centres taken straight from the final label.
        let label = &label;
        let mut want: BTreeMap<u16, (usize, DVec3)> = BTreeMap::new();
        let ids = label.go_instances.as_ref().unwrap();
        for (f, &id) in ids
            .as_slice()
            .iter()
            .enumerate()
            .filter(|(_, id)| **id != 0)
        {
            let e = want.entry(id).or_insert((0, DVec3::ZERO));
            e.0 += 1;
            e.1 += label.grid.voxel_center(label.grid.unflat(f));
        }
        let got = stats.instances();
        assert_eq!(got.len(), want.len());
        for (info, (&id, &(n, sum))) in got.iter().zip(&want) {
            assert_eq!((info.id, info.voxels), (id, n));
            assert!((info.centroid - sum / n as f64).length() < 1e-9, "GO {id}");
        }
    }
}
