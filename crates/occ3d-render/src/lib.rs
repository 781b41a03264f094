//! The renderer: voxel grids, visibility masks and camera reprojections drawn with wgpu by ray
//! marching sparse bricks in a fragment shader. It takes plain data (a label, layer options, a
//! view) and draws into textures it owns, so the same code serves the headless CLI, the tests and
//! the inspector's viewport; it knows nothing of any UI toolkit.
//!
//! Why ray marching: on the CPU rasterisers CI has, a DDA ray march in a fragment shader measured
//! about 5x faster than instanced cubes for a 200x200x16 grid (RUST-STACK.md), and on a GPU both
//! are fast. Bricks of 4^3 keep memory proportional to what is drawn and let the march skip empty
//! space, so 1600x1600x64 and larger grids fit the device limits.

#![forbid(unsafe_code)]

pub mod bricks;
pub mod camera_pick;
pub mod gpu;
pub mod layers;
pub mod still;
pub mod view;
pub mod visibility;

pub use gpu::{Frame, Gpu, Image, VoxelRenderer};
pub use layers::{
    Layer, LayerOptions, display_codes, muted_palette, palette, update_display_codes,
};
pub use still::render_still;
pub use view::{LensRays, RayBasis, View, pick, pick_ray};
pub use visibility::GpuCameraCaster;
