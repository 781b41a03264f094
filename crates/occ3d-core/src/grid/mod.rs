//! Voxel grid model: the metric grid description, dense per-voxel arrays and connectivity.

pub mod bits;
mod dense;
pub mod flood;
mod spec;

pub use dense::Dense3;
pub use spec::{GridSpec, unflat};
