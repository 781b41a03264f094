//! Benchmarks of the core library, one file per group (issue targets in brackets):
//! - LiDAR visibility, 2,000,000 aggregated 32-beam points into 200x200x16 at 0.4 m [<= 100 ms],
//!   and into the Waymo fine grid 1600x1600x64 at 0.1/0.2 m;
//! - a user's points through `visibility`: the same 2,000,000 rays grouped by sweep and shuffled
//!   [within 1.2x], and read from `.npy` files [two 24 MB files <= 30 ms warm]; the whole
//!   `visibility` process on them [<= 150 ms] against OctoMap's `insertPointCloud` [>= 20x];
//! - camera visibility, 6 cameras at 1600x900, every pixel, 200x200x16 [<= 0.4 s], on the CPU
//!   and, where an adapter runs f64 shaders, the GPU pass, and on the Waymo fine grid;
//! - evaluation of 1000 compressed frames against a straightforward numpy implementation run on
//!   the same files in the same invocation [>= 10x its frames per second].
//!
//! - generating the bundled sample scene [<= 60 s], and loading one keyframe with its +-10 sweeps
//!   through the nuScenes reader.
//!
//! - rendering on the adapter wgpu finds (WGPU_BACKEND selects it): the real 200x200x16 frame at
//!   1280x720 [<= 40 ms a frame after upload, upload <= 20 ms] and a dense synthetic
//!   1600x1600x64 grid [<= 400 ms a frame on the CPU adapter], with upload time and GPU memory.
//!
//! - the label generation pipeline on one nuScenes-like keyframe (+-10 sweeps at 20 Hz of about
//!   31,500 points, all instances, 6 cameras at 800x450, 200x200x16) end to end [<= 3 s], with
//!   per-stage times.
//!
//! - editing: applying and undoing a 100k-voxel edit [<= 30 ms each], saving a 200x200x16
//!   label atomically [<= 100 ms];
//! - the inspector's data side: opening the bundled generated root and loading one frame (label,
//!   truth, 6 camera images and masks, thumbnails), the work behind a frame switch.
//!
//! - selections: a lasso with a class filter evaluated and relabelled, in its keyframe and from
//!   another, on 200x200x16 [<= 50 ms each] and 1600x1600x64 [<= 500 ms each].
//!
//! - scale: the inspector's work on a 1600x1600x64 label (open and load, display codes, upload,
//!   orbit frames, a 100,000-voxel brush edit to the screen [<= 50 ms], peak RSS [<= 4x the
//!   decoded arrays]).
//!
//! `cargo bench --bench core [-- lidar|camera|eval|waymo|scene|render|pipeline|edit|inspector|
//! scale|selection|user_points|visibility_process]`. Medians of repeated runs are printed. Timing helpers are `timing.rs`,
//! shared inputs `fixtures.rs`, the brute-force visibility references `reference_visibility.rs`.

mod camera;
mod edit;
mod eval;
mod fixtures;
mod inspector;
mod lidar;
mod pipeline;
mod reference_visibility;
mod render;
mod scale;
mod scene;
mod selection;
mod timing;
mod user_points;
mod visibility_process;
mod waymo;

use std::path::Path;

fn main() {
    let filter: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    let want = |name: &str| filter.is_empty() || filter.iter().any(|f| name.contains(f.as_str()));
    let sample = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("sample-scenes/occ3d-nuscenes-sample/labels.npz");
    println!("threads: {}", rayon::current_num_threads());
    if want("lidar") {
        lidar::run();
    }
    if want("camera") {
        camera::run(&sample);
    }
    if want("eval") {
        eval::run(&sample);
    }
    if want("waymo") {
        waymo::run();
    }
    if want("scene") {
        scene::run();
    }
    if want("render") {
        render::run(&sample);
    }
    if want("pipeline") {
        pipeline::run();
    }
    if want("edit") {
        edit::run(&sample);
    }
    if want("inspector") {
        inspector::run();
    }
    if want("scale") {
        scale::run();
    }
    if want("selection") {
        selection::run(&sample);
    }
    if want("user_points") {
        user_points::run();
    }
    if want("visibility_process") {
        visibility_process::run(&sample);
    }
}
