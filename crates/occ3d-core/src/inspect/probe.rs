//! What the hover/click inspector says about one voxel, and for the clicked one, why each
//! camera observes it or not and which pixel rays reach it (the library's camera visibility
//! rays, [`explain_cameras`]).

use glam::DVec3;

use super::frame::LoadedFrame;
use crate::visibility::explain::{CameraVerdict, explain_cameras};

/// Lines of [`CameraReport::lines`] kept at most (nuScenes has six cameras).
pub const MAX_CAMERA_LINES: usize = 6;

/// A camera whose pixel rays reach a voxel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SeenBy {
    /// Index into the frame's cameras.
    pub camera: usize,
    /// The first pixel (in row-major order) whose ray reaches the voxel, as (column, row).
    pub pixel: (u32, u32),
    /// How many sampled pixel rays reach it.
    pub rays: usize,
}

/// Why the cameras of a frame observe a voxel or not.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CameraReport {
    /// One line per camera.
    pub lines: Vec<String>,
    /// The cameras that see it, with their rays (drawn by the inspector).
    pub seen: Vec<SeenBy>,
}

/// Why each camera of `frame` observes voxel `flat` or not, with pixel rays sampled every
/// `stride` pixels (as the label's camera mask was made).
pub fn camera_report(frame: &LoadedFrame, flat: usize, stride: u32) -> CameraReport {
    let label = &frame.label;
    let tax = label.taxonomy();
    let cameras: Vec<_> = frame.cameras.iter().map(|c| c.camera.clone()).collect();
    let explained = explain_cameras(
        &label.grid,
        &label.semantics,
        tax.free_id(),
        &cameras,
        stride,
        flat,
    );
    let seen = explained
        .iter()
        .enumerate()
        .filter_map(|(camera, e)| match e.verdict {
            CameraVerdict::Seen {
                rays,
                pixel: (row, column),
            } => Some(SeenBy {
                camera,
                pixel: (column, row),
                rays,
            }),
            _ => None,
        })
        .collect();
    let lines = explained
        .iter()
        .take(MAX_CAMERA_LINES)
        .map(|e| match e.verdict {
            CameraVerdict::Seen { rays, .. } => format!("{}: seen by {rays} pixel rays", e.camera),
            CameraVerdict::OutOfView => format!("{}: out of view", e.camera),
            CameraVerdict::Occluded { by } => {
                let [i, j, k] = label.grid.unflat(by);
                let class = tax.name(label.semantics.as_slice()[by]);
                format!("{}: occluded first by [{i}, {j}, {k}] ({class})", e.camera)
            }
            CameraVerdict::Missed => {
                format!("{}: in view, between sampled rays", e.camera)
            }
        })
        .collect();
    CameraReport { lines, seen }
}

/// The facts of one voxel.
#[derive(Clone, Debug, PartialEq)]
pub struct VoxelFacts {
    /// Grid index.
    pub ijk: [usize; 3],
    /// Metric centre (ego frame).
    pub center: DVec3,
    /// Class name.
    pub class: &'static str,
    /// Observed by the LiDAR.
    pub lidar: bool,
    /// Observed by the cameras.
    pub camera: bool,
    /// General-object instance (0 = none), when the file has instances.
    pub go_instance: Option<u16>,
    /// Truth class name, when truth is loaded.
    pub truth: Option<&'static str>,
    /// Prediction class name, when a prediction is loaded.
    pub prediction: Option<&'static str>,
    /// Flow `[vx, vy]` (m/s), when the label has flow.
    pub flow: Option<[f32; 2]>,
}

impl VoxelFacts {
    /// The facts of voxel `flat` of `frame`.
    pub fn of(frame: &LoadedFrame, flat: usize) -> VoxelFacts {
        let label = &frame.label;
        let tax = label.taxonomy();
        let ijk = label.grid.unflat(flat);
        VoxelFacts {
            ijk,
            center: label.grid.voxel_center(ijk),
            class: tax.name(label.semantics.as_slice()[flat]),
            lidar: label.mask_lidar.as_slice()[flat] != 0,
            camera: label.mask_camera.as_slice()[flat] != 0,
            go_instance: label.go_instances.as_ref().map(|g| g.as_slice()[flat]),
            truth: frame
                .truth
                .as_ref()
                .map(|t| tax.name(t.semantics.as_slice()[flat])),
            prediction: frame
                .prediction
                .as_ref()
                .map(|p| tax.name(p.as_slice()[flat])),
            flow: label.flow.as_ref().map(|f| f[flat]),
        }
    }

    /// The most lines [`VoxelFacts::lines`] gives, so that a panel can keep their room.
    pub const MAX_LINES: usize = 8;

    /// Lines of text for the inspector panel.
    pub fn lines(&self) -> Vec<String> {
        let yes = |b: bool| if b { "observed" } else { "unobserved" };
        let mut out = vec![
            format!("voxel [{}, {}, {}]", self.ijk[0], self.ijk[1], self.ijk[2]),
            format!(
                "centre ({:.2}, {:.2}, {:.2}) m",
                self.center.x, self.center.y, self.center.z
            ),
            format!("class {}", self.class),
            format!("LiDAR {}, camera {}", yes(self.lidar), yes(self.camera)),
        ];
        if let Some(id) = self.go_instance {
            out.push(if id == 0 {
                "GO instance: none".into()
            } else {
                format!("GO instance {id}")
            });
        }
        if let Some(t) = self.truth {
            out.push(format!("truth {t}"));
        }
        if let Some(p) = self.prediction {
            out.push(format!("prediction {p}"));
        }
        if let Some([vx, vy]) = self.flow {
            let heading = vy.atan2(vx).to_degrees();
            out.push(format!(
                "flow {:.2} m/s toward {heading:.0}° (vx {vx:.2}, vy {vy:.2})",
                vx.hypot(vy)
            ));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_voxel_with_every_fact_fills_the_room_kept_for_it() {
        let facts = VoxelFacts {
            ijk: [1, 2, 3],
            center: DVec3::ZERO,
            class: "car",
            lidar: true,
            camera: false,
            go_instance: Some(2),
            truth: Some("car"),
            prediction: Some("truck"),
            flow: Some([0.0, -2.0]),
        };
        assert_eq!(facts.lines().len(), VoxelFacts::MAX_LINES);
        let fewer = VoxelFacts {
            go_instance: None,
            truth: None,
            prediction: None,
            flow: None,
            ..facts
        };
        assert_eq!(fewer.lines().len(), VoxelFacts::MAX_LINES - 4);
        assert_eq!(
            facts.lines().last().unwrap(),
            "flow 2.00 m/s toward -90° (vx 0.00, vy -2.00)"
        );
    }
}
