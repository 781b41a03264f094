//! The hover/click inspector: the voxel under the pointer and the clicked voxel (index, metric
//! centre, class, mask states, GO instance, truth and prediction classes), and for the clicked
//! voxel why each camera observes it or not (the viewport and the camera strip draw the rays of
//! those that do) and, on generated roots, what the LiDAR rays make of it (counted on the loader's
//! LiDAR worker; the viewport draws some of them). Each block keeps room for the most lines it can
//! have, so that the panels below it stay put while the pointer moves.
//! The panel owns what it shows ([`Probe`]); the viewport tells it what is under the pointer.

use super::Inspector;
use occ3d_core::inspect::lidar_probe::LidarReport;
use occ3d_core::inspect::probe::{CameraReport, MAX_CAMERA_LINES, SeenBy, VoxelFacts};

/// What the LiDAR makes of the clicked voxel.
#[derive(Default)]
enum Lidar {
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
    /// Why each camera observes the clicked voxel or not, and the rays of those that do.
    cameras: CameraReport,
    /// What the LiDAR makes of it.
    lidar: Lidar,
}

impl Probe {
    /// What the pointer is over now.
    pub fn hovered(&mut self, facts: Option<VoxelFacts>) {
        self.hover = facts;
    }

    /// A click: the voxel under the pointer becomes the clicked one, with what each camera
    /// makes of it; `lidar_asked` is the voxel the LiDAR worker was asked about, if it was.
    pub fn click(&mut self, cameras: CameraReport, lidar_asked: Option<usize>) {
        self.selected = self.hover.clone();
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

    /// The cameras whose pixel rays reach the clicked voxel.
    pub fn seen_by(&self) -> &[SeenBy] {
        &self.cameras.seen
    }

    /// The panel.
    pub fn show(&self, ui: &mut egui::Ui) {
        ui.heading("Voxel");
        facts(ui, "under the pointer", self.hover(), "—");
        ui.separator();
        facts(ui, "clicked", self.selected(), "click a voxel");
        for k in 0..MAX_CAMERA_LINES {
            ui.label(self.cameras.lines.get(k).map_or(" ", String::as_str));
        }
        ui.label(match &self.lidar {
            Lidar::Nothing => " ".to_string(),
            Lidar::Waiting(_) => "LiDAR: casting the keyframe's rays…".to_string(),
            Lidar::Report(r) => r.line(),
            Lidar::Failed(e) => format!("LiDAR: {e}"),
        });
    }
}

fn facts(ui: &mut egui::Ui, title: &str, facts: Option<&VoxelFacts>, none: &str) {
    ui.label(egui::RichText::new(title).strong());
    let lines = facts.map_or_else(|| vec![none.to_string()], VoxelFacts::lines);
    for k in 0..VoxelFacts::MAX_LINES {
        ui.label(lines.get(k).map_or(" ", String::as_str));
    }
}

/// The last error, at the foot of the panel (where its coming and going moves nothing).
pub fn error(app: &Inspector, ui: &mut egui::Ui) {
    if let Some(e) = app.error() {
        ui.separator();
        ui.colored_label(egui::Color32::from_rgb(230, 80, 80), e);
    }
}
