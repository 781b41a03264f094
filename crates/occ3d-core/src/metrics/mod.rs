//! Benchmark metrics of the Occ3D challenges: voxel mIoU on camera-visible voxels and RayIoU.

pub mod miou;
pub mod rayiou;

pub use miou::ConfusionMatrix;
pub use rayiou::RayIouCounts;
