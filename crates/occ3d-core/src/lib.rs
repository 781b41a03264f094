//! Occ3D Studio's core library: 3D semantic occupancy labels of driving scenes — the label file
//! formats, the voxel grid model, the ray casting and visibility reasoning of the Occ3D paper,
//! the benchmark metrics, driving scenes and synthetic ones, the label generation pipeline, the
//! quality checks, and the UI-free edit and inspect models. It depends on no GUI, GPU or
//! command-line crate (`cargo tree -p occ3d-core` proves it; a test checks).

#![forbid(unsafe_code)]

pub mod batch;
pub mod datasets;
pub mod edit;
pub mod error;
pub mod eval;
pub mod format;
pub mod formats;
pub mod geometry;
pub mod grid;
pub mod inspect;
pub mod io;
pub mod label;
pub mod metrics;
mod par_scan;
pub mod pipeline;
pub mod quality;
pub mod raycast;
pub mod release;
pub mod review;
pub mod rng;
pub mod scene;
pub mod taxonomy;
pub mod visibility;

pub use error::{Error, Result};
pub use grid::{Dense3, GridSpec};
pub use label::{Flavour, OccLabel};
