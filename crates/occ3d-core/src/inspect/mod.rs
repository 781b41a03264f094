//! The inspector's data model, free of any UI: what can be opened ([`Source`]), what one frame
//! holds ([`LoadedFrame`]), its statistics kept up to date through edits ([`stats::FrameStats`]),
//! voxel queries for the hover inspector, measures (distance, height above ground), the second label set it is compared with
//! ([`compare::CompareWith`]), the lock that keeps a root to one editor
//! ([`root_lock::RootLock`]), and general objects tracked across a scene
//! ([`tracks::SceneObjects`]).

pub mod camera_layout;
pub mod compare;
pub mod frame;
pub mod instances;
pub mod lidar_probe;
pub mod measure;
pub mod probe;
pub mod review;
pub mod root_lock;
pub mod scene_edit;
pub mod source;
pub mod stats;
pub mod tracks;

pub use frame::{CameraImage, LoadedFrame, Rgba};
pub use source::{FrameRef, Source, SourceKind};
