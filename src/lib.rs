//! Occ3D Studio: 3D semantic occupancy labels of driving scenes — the label file formats, the
//! voxel grid model, the ray casting and visibility reasoning of the Occ3D paper, and the
//! benchmark metrics.

pub mod edit;
pub mod error;
pub mod grid;
pub mod inspect;
pub mod io;
pub mod label;
pub mod taxonomy;

pub use error::{Error, Result};
pub use grid::{Dense3, GridSpec};
pub use label::{Flavour, OccLabel};
pub mod app;
pub mod cli;
pub mod eval;
pub mod geometry;
pub mod metrics;
pub mod pipeline;
pub mod quality;
pub mod raycast;
pub mod release;
pub mod render;
pub mod rng;
pub mod scene;
pub mod synth;
pub mod visibility;
