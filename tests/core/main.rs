//! Integration tests of the core library and CLI, in one binary so that it links once.

mod architecture;
mod batch;
mod cli;
mod common;
mod editing;
mod eval;
mod explain;
mod gpu_visibility;
mod inspector;
mod label_files;
mod module_cycles;
mod numpy_interop;
mod pipeline;
mod python_package;
mod raycast_reference;
mod rayiou;
mod real_data;
mod refinement;
mod render;
mod review;
mod scene_edits;
mod slurm;
mod synth_scenes;
mod visibility;
mod waymo;
mod waymo_generate;
