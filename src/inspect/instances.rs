//! The general-object instances of a label, summarised for the GO list: size, centroid and
//! distance to the ego.

use glam::DVec3;

use crate::label::OccLabel;

/// One general-object instance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InstanceInfo {
    /// Instance id (1..).
    pub id: u16,
    /// Voxels in it.
    pub voxels: usize,
    /// Mean voxel centre (ego frame).
    pub centroid: DVec3,
    /// Horizontal distance of the centroid to the ego origin, metres.
    pub distance: f64,
}

/// Every instance of `label`, by id.
pub fn instances(label: &OccLabel) -> Vec<InstanceInfo> {
    let Some(ids) = &label.go_instances else {
        return Vec::new();
    };
    let mut acc: std::collections::BTreeMap<u16, (usize, DVec3)> = Default::default();
    for (f, &id) in ids.as_slice().iter().enumerate() {
        if id != 0 {
            let e = acc.entry(id).or_insert((0, DVec3::ZERO));
            e.0 += 1;
            e.1 += label.grid.voxel_center(label.grid.unflat(f));
        }
    }
    acc.into_iter()
        .map(|(id, (n, sum))| {
            let centroid = sum / n as f64;
            InstanceInfo {
                id,
                voxels: n,
                centroid,
                distance: centroid.truncate().length(),
            }
        })
        .collect()
}
