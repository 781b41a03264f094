//! What is probed: the voxel under the pointer and the clicked voxel (their facts), for the
//! clicked voxel why each camera observes it or not (the viewport and the camera strip draw the
//! rays of those that do) and, on generated roots, what the LiDAR rays make of it (counted on
//! the loader's LiDAR worker), its height above the ground and its distance from the voxel
//! clicked before it. The viewport's hover and click actions set it; the probe panel
//! (`panels/probe.rs`), the viewport and the camera strip read it.

use occ3d_core::inspect::lidar_probe::LidarReport;
use occ3d_core::inspect::measure::{Distance, Height, distance};
use occ3d_core::inspect::probe::{CameraReport, SeenBy, VoxelFacts};

/// What the LiDAR makes of the clicked voxel.
#[derive(Default)]
pub enum Lidar {
    /// Nothing to say (no click, or not a generated keyframe).
    #[default]
    Nothing,
    /// Asked the worker about this voxel (flat index).
    Waiting(usize),
    /// The answer.
    Report(LidarReport),
    /// The rays could not be rebuilt.
    Failed(String),
}

/// The voxel under the pointer and the clicked one.
#[derive(Default)]
pub struct Probe {
    hover: Option<VoxelFacts>,
    selected: Option<VoxelFacts>,
    /// The voxel clicked before the clicked one: distances are measured from it.
    previous: Option<VoxelFacts>,
    /// The clicked voxel's height above the ground, when there is ground near it.
    pub height: Option<Height>,
    /// Why each camera observes the clicked voxel or not, and the rays of those that do.
    pub cameras: CameraReport,
    /// What the LiDAR makes of it.
    pub lidar: Lidar,
}

impl Probe {
    /// What the pointer is over now.
    pub fn hovered(&mut self, facts: Option<VoxelFacts>) {
        self.hover = facts;
    }

    /// A click: the voxel under the pointer becomes the clicked one, with what each camera
    /// makes of it; `lidar_asked` is the voxel the LiDAR worker was asked about, if it was.
    pub fn click(
        &mut self,
        cameras: CameraReport,
        lidar_asked: Option<usize>,
        height: Option<Height>,
    ) {
        if self.hover.is_some() {
            self.previous = self.selected.take();
        }
        self.selected = self.hover.clone();
        self.height = height;
        self.cameras = cameras;
        self.lidar = lidar_asked.map_or(Lidar::Nothing, Lidar::Waiting);
    }

    /// The LiDAR worker's answer: kept when it is about the voxel asked for last.
    pub fn lidar_answered(&mut self, answer: Result<Option<LidarReport>, String>) {
        let Lidar::Waiting(flat) = self.lidar else {
            return;
        };
        self.lidar = match answer {
            Ok(Some(report)) if report.flat == flat => Lidar::Report(report),
            Ok(Some(_)) => return,
            Ok(None) => Lidar::Nothing,
            Err(e) => Lidar::Failed(e),
        };
    }

    /// What the LiDAR rays make of the clicked voxel, once known.
    pub fn lidar(&self) -> Option<&LidarReport> {
        match &self.lidar {
            Lidar::Report(r) => Some(r),
            _ => None,
        }
    }

    /// A new frame: nothing is under the pointer or clicked.
    pub fn clear(&mut self) {
        *self = Probe::default();
    }

    /// The voxel under the pointer.
    pub fn hover(&self) -> Option<&VoxelFacts> {
        self.hover.as_ref()
    }

    /// The clicked voxel.
    pub fn selected(&self) -> Option<&VoxelFacts> {
        self.selected.as_ref()
    }

    /// The distance from the voxel clicked before to the clicked one, and both.
    pub fn measured(&self) -> Option<(Distance, &VoxelFacts, &VoxelFacts)> {
        let (a, b) = (self.previous.as_ref()?, self.selected.as_ref()?);
        Some((distance(a.center, b.center), a, b))
    }

    /// The cameras whose pixel rays reach the clicked voxel.
    pub fn seen_by(&self) -> &[SeenBy] {
        &self.cameras.seen
    }
}
