//! Rendering on the adapter wgpu finds (WGPU_BACKEND selects it): the real 200x200x16 frame at
//! 1280x720 [<= 40 ms a frame after upload, upload <= 20 ms] and a dense synthetic 1600x1600x64
//! grid [<= 400 ms a frame on the CPU adapter], with upload time and GPU memory.

use std::path::Path;

use crate::fixtures::{hd_frame, street_codes};
use crate::timing::median_ms;
use glam::DVec3;
use occ3d_core::GridSpec;
use occ3d_core::io::load_label;

pub fn run(sample: &Path) {
    use occ3d_render::{Frame, Gpu, LayerOptions, View, VoxelRenderer, display_codes, palette};
    let gpu = match Gpu::headless() {
        Ok(g) => g,
        Err(e) => {
            println!("render: skipped, {e}");
            return;
        }
    };
    println!("render adapter: {} ({:?})", gpu.info.name, gpu.info.backend);
    let mut renderer = VoxelRenderer::new(&gpu);
    let view = View::official_orbit();
    let real = load_label(sample).unwrap();
    let huge =
        GridSpec::from_range([-160.0, -160.0, -10.0, 160.0, 160.0, 15.6], [0.1, 0.1, 0.2]).unwrap();
    let cases = [
        (
            "real 200x200x16",
            real.grid,
            display_codes(&real, &LayerOptions::default()),
            9,
        ),
        (
            "dense synthetic 1600x1600x64",
            GridSpec::OCC3D_WAYMO_FINE,
            street_codes(&GridSpec::OCC3D_WAYMO_FINE),
            3,
        ),
        (
            "dense synthetic 3200x3200x128",
            huge,
            street_codes(&huge),
            1,
        ),
    ];
    for (name, grid, codes, runs) in cases {
        let mut stats = None;
        let (upload, _) = median_ms(runs, || {
            stats = Some(
                renderer
                    .upload(&gpu, &grid, &codes, &palette(&real))
                    .unwrap(),
            );
            gpu.device
                .poll(wgpu::PollType::Wait {
                    submission_index: None,
                    timeout: None,
                })
                .unwrap();
        });
        let stats = stats.unwrap();
        let frame = hd_frame(&view);
        renderer.render(&gpu, &frame).unwrap();
        let sky = View::Orbit {
            target: DVec3::new(0.0, 0.0, 500.0),
            yaw_deg: 0.0,
            pitch_deg: -10.0,
            distance: 10.0,
            fov_y_deg: 50.0,
        };
        let sky_frame = Frame {
            view: &sky,
            ..frame.clone()
        };
        let (empty, _) = median_ms(runs, || {
            let s = renderer.draw(&gpu, &sky_frame).unwrap();
            renderer.wait(&gpu, s).unwrap();
        });
        println!("  (a frame whose rays all miss the grid: {empty:.1} ms)");
        let (draw, min) = median_ms(runs, || {
            let s = renderer.draw(&gpu, &frame).unwrap();
            renderer.wait(&gpu, s).unwrap();
        });
        let (with_readback, _) = median_ms(runs, || {
            renderer.render(&gpu, &frame).unwrap();
        });
        println!(
            "render {name}: upload median {upload:.1} ms ({} bricks, {:.1} MB GPU textures); frame 1280x720 median {draw:.1} ms (min {min:.1}), with readback {with_readback:.1} ms ({runs} runs)",
            stats.bricks,
            stats.gpu_bytes as f64 / 1e6
        );
    }
}
