//! The general-object instances of a label as the GO list shows them (size, centroid and
//! distance to the ego; [`super::stats::FrameStats`] keeps them up to date), the viewport
//! highlight of one, and which cameras see it.

use glam::DVec3;

use crate::geometry::PinholeCamera;
use crate::grid::{Dense3, GridSpec};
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

/// The viewport highlight of instance `id`: 1 on its voxels, 0 elsewhere; `None` when the label
/// has no instances or `id` is 0 (no instance).
pub fn highlight_mask(label: &OccLabel, id: u16) -> Option<Dense3<u8>> {
    let ids = label.go_instances.as_ref().filter(|_| id != 0)?;
    Some(ids.map(|v| u8::from(v == id)))
}

/// For each camera, whether it sees a voxel of `mask` (non-zero): the voxel's centre lies in
/// front of it and projects inside its image. Occlusion is not considered: a camera that would
/// see the object but for something in front still counts.
pub fn cameras_seeing(grid: &GridSpec, mask: &Dense3<u8>, cameras: &[PinholeCamera]) -> Vec<bool> {
    let mut out = vec![false; cameras.len()];
    for (flat, _) in mask.as_slice().iter().enumerate().filter(|(_, m)| **m != 0) {
        let centre = grid.voxel_center(grid.unflat(flat));
        for (seen, cam) in out.iter_mut().zip(cameras).filter(|(s, _)| !**s) {
            let p = cam.project(centre);
            *seen = p.z > 0.0
                && (0.0..cam.width as f64).contains(&p.x)
                && (0.0..cam.height as f64).contains(&p.y);
        }
        if out.iter().all(|s| *s) {
            break;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::edit::EditCommand;
    use crate::edit::command::split_by_box;
    use crate::edit::voxel_box::VoxelBox;
    use crate::grid::GridSpec;
    use crate::label::Flavour;

    /// Instance 2 on voxels (5..=9, 3, 1), instance 1 on (0, 0, 0).
    fn label() -> OccLabel {
        let mut l = OccLabel::empty(GridSpec::OCC3D_NUSCENES, Flavour::Nuscenes);
        let mut ids = Dense3::from_vec(l.grid.dims, vec![0u16; l.grid.len()]).unwrap();
        for i in 5..=9 {
            let f = l.grid.flat([i, 3, 1]);
            ids.as_mut_slice()[f] = 2;
            l.semantics.as_mut_slice()[f] = 0;
        }
        ids.as_mut_slice()[0] = 1;
        l.go_instances = Some(ids);
        l
    }

    #[test]
    fn highlight_marks_exactly_the_instance() {
        let l = label();
        let h = highlight_mask(&l, 2).unwrap();
        let marked: Vec<usize> = (0..l.grid.len())
            .filter(|&f| h.as_slice()[f] == 1)
            .collect();
        let want: Vec<usize> = (5..=9).map(|i| l.grid.flat([i, 3, 1])).collect();
        assert_eq!(marked, want);
        assert!(highlight_mask(&l, 0).is_none());
    }

    #[test]
    fn split_by_box_takes_the_instance_voxels_inside_the_box_only() {
        let l = label();
        let region = VoxelBox {
            min: [0, 0, 0],
            max: [6, 10, 2],
        };
        let want = vec![l.grid.flat([5, 3, 1]) as u32, l.grid.flat([6, 3, 1]) as u32];
        assert_eq!(
            split_by_box(&l, 2, &region),
            EditCommand::SplitInstance {
                instance: 2,
                voxels: want
            }
        );
    }

    #[test]
    fn the_front_camera_sees_an_object_ahead_and_the_back_one_does_not() {
        let cameras: Vec<PinholeCamera> = [
            ("CAM_FRONT", 0.0),
            ("CAM_BACK_RIGHT", -110.0),
            ("CAM_BACK", 180.0),
            ("CAM_BACK_LEFT", 110.0),
        ]
        .iter()
        .map(|&(name, yaw)| {
            PinholeCamera::level(name, [160, 90], DVec3::new(1.0, 0.0, 1.5), yaw, 126.0)
        })
        .collect();
        let grid = GridSpec::OCC3D_NUSCENES;
        let mut mask = Dense3::filled(grid.dims, 0u8);
        // A voxel 10 m ahead of the ego at camera height.
        mask.set(grid.voxel_of(DVec3::new(10.0, 0.0, 1.5)).unwrap(), 1);
        let seen = cameras_seeing(&grid, &mask, &cameras);
        for (cam, s) in cameras.iter().zip(&seen) {
            match cam.name.as_str() {
                "CAM_FRONT" => assert!(s, "straight ahead of CAM_FRONT"),
                "CAM_BACK" | "CAM_BACK_LEFT" | "CAM_BACK_RIGHT" => {
                    assert!(!s, "{} faces away", cam.name)
                }
                _ => {}
            }
        }
        assert!(seen.iter().any(|s| *s));
        assert_eq!(
            cameras_seeing(&grid, &Dense3::filled(grid.dims, 0), &cameras),
            vec![false; cameras.len()]
        );
    }
}
