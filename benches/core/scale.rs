//! Scale: the inspector's work on a 1600x1600x64 label (open and load, display codes, upload, orbit
//! frames, a 100,000-voxel brush edit to the screen [<= 50 ms], peak RSS [<= 4x the decoded
//! arrays]).

use std::path::Path;
use std::time::Instant;

use crate::fixtures::{hd_frame, waymo_fine_street_label};
use crate::timing::{median_ms, peak_rss_mb};
use glam::DVec3;
use occ3d_core::edit::{EditCommand, EditSession};
use occ3d_core::inspect::Source;
use occ3d_core::io::save_label;

/// The inspector's work on an Occ3D-Waymo fine label (1600x1600x64, 164 M voxels): open and
/// load (what a frame switch costs before drawing), display codes, upload, orbit frames, and a
/// 100,000-voxel brush edit from the session to the screen (delta, statistics, codes, bricks).
pub fn run() {
    use occ3d_core::edit::brush::BrushShape;
    use occ3d_core::inspect::stats::FrameStats;
    use occ3d_render::update_display_codes;
    use occ3d_render::{Gpu, LayerOptions, View, VoxelRenderer, display_codes, palette};
    let label = waymo_fine_street_label();
    let grid = label.grid;
    let arrays_mb = 3.0 * grid.len() as f64 / 1e6;
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench-scale");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("labels.npz");
    let (save, _) = median_ms(1, || save_label(&path, &label).unwrap());
    drop(label);
    println!(
        "scale: 1600x1600x64 label, {arrays_mb:.0} MB of arrays decoded, saved in {save:.0} ms ({:.0} MB file)",
        std::fs::metadata(&path).unwrap().len() as f64 / 1e6
    );
    let (decode, _) = median_ms(3, || {
        occ3d_core::io::load_label(&path).unwrap();
    });
    let l = occ3d_core::io::load_label(&path).unwrap();
    let (stats_ms, _) = median_ms(3, || {
        FrameStats::of(&l);
    });
    drop(l);
    println!("scale: of which decode {decode:.0} ms, statistics {stats_ms:.0} ms (3 runs each)");
    let mut frame = None;
    let (load, min) = median_ms(3, || {
        frame = None;
        frame = Some(Source::open(&path).unwrap().load(0).unwrap());
    });
    println!("scale: open + load (decode, statistics): median {load:.0} ms (min {min:.0}, 3 runs)");
    let mut frame = frame.unwrap();
    let options = LayerOptions::default();
    let mut codes = None;
    let (codes_ms, _) = median_ms(3, || codes = Some(display_codes(&frame.label, &options)));
    let mut codes = codes.unwrap();
    println!("scale: display codes of the whole grid: median {codes_ms:.0} ms (3 runs)");
    let gpu = Gpu::headless().ok();
    let mut renderer = gpu.as_ref().map(VoxelRenderer::new);
    let view = View::official_orbit();
    if let (Some(gpu), Some(r)) = (&gpu, &mut renderer) {
        let (upload, _) = median_ms(3, || {
            r.upload(gpu, &grid, &codes, &palette(&frame.label))
                .unwrap();
        });
        let mut yaw = 0.0;
        let (orbit, min) = median_ms(5, || {
            yaw += 7.0;
            let v = View::Orbit {
                target: DVec3::ZERO,
                yaw_deg: yaw,
                pitch_deg: 35.0,
                distance: 60.0,
                fov_y_deg: 60.0,
            };
            let s = r.draw(gpu, &hd_frame(&v)).unwrap();
            r.wait(gpu, s).unwrap();
        });
        println!(
            "scale: upload median {upload:.0} ms; orbit frame 1280x720 median {orbit:.0} ms (min {min:.0}, 5 runs) on {}",
            gpu.info.name
        );
        println!(
            "scale: frame switch (load + codes + upload) about {:.0} ms",
            load + codes_ms + upload
        );
    }
    // A brush of about 100,000 voxels, as the paint tool applies it.
    let brush = BrushShape {
        radius: 36,
        ..BrushShape::default()
    };
    let centre = [800, 800, 2];
    let mut session = EditSession::new();
    let (mut session_ms, mut screen_ms, mut draw_ms) = (Vec::new(), Vec::new(), Vec::new());
    let mut voxels_painted = 0;
    for round in 0..5u8 {
        let t = Instant::now();
        let voxels = brush.voxels(&frame.label, centre);
        voxels_painted = voxels.len();
        let cmd = EditCommand::SetClass {
            voxels,
            class: [1u8, 10][round as usize % 2],
        };
        session.apply(&mut frame.label, "bench", cmd).unwrap();
        let a = session.history().last().unwrap().clone();
        frame.stats.follow(&a.delta, true);
        session_ms.push(t.elapsed().as_secs_f64() * 1e3);
        let t = Instant::now();
        let changed: Vec<u32> = a.delta.changes.iter().map(|c| c.voxel).collect();
        update_display_codes(&mut codes, &frame.label, &options, &changed);
        if let (Some(gpu), Some(r)) = (&gpu, &mut renderer) {
            assert!(r.update_voxels(gpu, &codes, &changed).unwrap());
            // The brick writes reach the GPU with the next submission: wait for one.
            let s = gpu.queue.submit([]);
            r.wait(gpu, s).unwrap();
        }
        screen_ms.push(t.elapsed().as_secs_f64() * 1e3);
        if let (Some(gpu), Some(r)) = (&gpu, &mut renderer) {
            let t = Instant::now();
            let s = r.draw(gpu, &hd_frame(&view)).unwrap();
            r.wait(gpu, s).unwrap();
            draw_ms.push(t.elapsed().as_secs_f64() * 1e3);
        }
    }
    session_ms.sort_by(f64::total_cmp);
    screen_ms.sort_by(f64::total_cmp);
    draw_ms.sort_by(f64::total_cmp);
    assert_eq!(
        frame.stats,
        FrameStats::of(&frame.label),
        "statistics followed the edits"
    );
    println!(
        "scale: brush of {voxels_painted} voxels: select + apply + delta + statistics median {:.1} ms; display codes + bricks on the GPU median {:.1} ms; then a frame of the official view {} ms (5 runs)",
        session_ms[2],
        screen_ms[2],
        draw_ms.get(2).map_or("-".into(), |d| format!("{d:.0}"))
    );
    if let Some(mb) = peak_rss_mb() {
        println!(
            "scale: peak RSS {mb:.0} MB = {:.1}x the decoded label arrays ({arrays_mb:.0} MB)",
            mb / arrays_mb
        );
    }
}
