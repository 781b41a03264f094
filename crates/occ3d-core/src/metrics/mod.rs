//! Benchmark metrics of the Occ3D challenges: voxel mIoU on camera-visible voxels, RayIoU (with
//! the 2024 flow scores) and the 2023 challenge's F-score.

pub mod distance_bands;
pub mod fscore;
pub mod miou;
pub mod rayiou;

pub use miou::ConfusionMatrix;
pub use rayiou::RayIouCounts;
