//! The messages between the UI thread and the loader's workers: what the UI asks for
//! ([`Request`]) and what comes back ([`Reply`]). Both sides import this module and nothing of
//! each other.

use std::path::PathBuf;
use std::sync::Arc;

use occ3d_core::inspect::lidar_probe::LidarReport;
use occ3d_core::inspect::tracks::SceneObjects;
use occ3d_core::inspect::{FrameRef, LoadedFrame, Source};
use occ3d_core::label::OccLabel;
use occ3d_core::quality::CameraConsistency;

/// Work for the loader.
pub enum Request {
    /// Open a source and load its frame `index`.
    Open(PathBuf, usize),
    /// Open a prediction folder beside `source`, then reload frame `index`.
    Predictions(Arc<Source>, PathBuf, usize),
    /// Load frame `index` of `source`.
    Frame(Arc<Source>, usize),
    /// A frame of `source` is on screen: load these frames ahead (the likeliest next first)
    /// while nothing else waits (no reply).
    Prefetch(Arc<Source>, Vec<usize>),
    /// Label files changed on disk (a scene edit): drop the prefetched frames (no reply).
    Forget,
    /// Compute the per-camera consistency of this label of frame `index`.
    Consistency(Arc<Source>, usize, FrameRef, Arc<OccLabel>),
    /// Track the general objects of this scene across its keyframes (saved labels).
    Objects(Arc<Source>, String),
    /// Explain voxel `flat` of frame `index` by the keyframe's LiDAR rays.
    Lidar(Arc<Source>, usize, usize),
}

/// What the loader sends back.
pub enum Reply {
    /// A source was opened.
    Opened(Arc<Source>),
    /// A frame was loaded.
    Frame(Box<LoadedFrame>),
    /// Per-camera consistency of frame `index`.
    Consistency(usize, Vec<CameraConsistency>),
    /// The consistency of frame `index` could not be computed (the frame itself is fine).
    ConsistencyFailed(usize, String),
    /// The tracked general objects of a scene (`None`: the source has no ego poses).
    Objects(String, Option<Arc<SceneObjects>>),
    /// The general objects of a scene could not be tracked.
    ObjectsFailed(String, String),
    /// What the LiDAR rays of frame `index` make of a voxel (`None`: the frame is not a generated
    /// keyframe beside its scene), or why they could not be rebuilt.
    Lidar(usize, std::result::Result<Option<LidarReport>, String>),
    /// Something failed; the message names the file and the problem.
    Failed(String),
}
