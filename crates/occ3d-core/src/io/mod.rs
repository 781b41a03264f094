//! File formats: `.npy` arrays, `.npz` archives and the Occ3D label files built on them (with
//! the flow array they may carry), and
//! bounded decoding of camera images and masks.

pub mod flow;
pub mod image;
pub mod labels;
pub mod npy;
pub mod npz;
pub mod png;
pub mod point_array;
pub mod write_faults;

pub use labels::{load_label, load_prediction, save_label};
