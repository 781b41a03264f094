//! The dataset readers: the nuScenes v1.0 layout ([`nuscenes`]: JSON tables, `.pcd.bin` and
//! lidarseg files, 2 Hz keyframes and 20 Hz sweeps, six cameras) and Waymo Open Dataset
//! segments ([`waymo`]: TFRecord frames, every 10 Hz frame a keyframe, five LiDARs and five
//! cameras). Each reads its scenes as the dataset-neutral [`crate::scene::Sequence`], with
//! its own [`crate::scene::SweepReader`] and [`crate::scene::ImageReader`] for the points and
//! images read on demand; [`source`] opens either kind of root as a set of named scenes.

pub mod nuscenes;
pub mod source;
pub mod waymo;
