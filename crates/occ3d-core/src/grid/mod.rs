//! Voxel grid model: the metric grid description and dense per-voxel arrays.

mod dense;
mod spec;

pub use dense::Dense3;
pub use spec::{GridSpec, unflat};
