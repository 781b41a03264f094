//! Measuring in the window: two voxels clicked in the viewport, the distance between their
//! centres and the second one's height above the ground, as the probe panel states them,
//! against the voxel centres and a column scan written here.

use egui_kittest::kittest::Queryable;
use occ3d_inspector::Inspector;
use occ3d_render::pick;

use crate::inspector::{bundled_sample, click_at, inspector, loaded, viewport_pixel, wait_for};

/// The voxel the viewport shows at `at`, by the renderer's picking.
fn voxel_at(h: &egui_kittest::Harness<'_, Inspector>, at: egui::Pos2) -> [usize; 3] {
    let (size, local) = viewport_pixel(h, at);
    let label = &h.state().frame().unwrap().label;
    let basis = h.state().orbit().view().rays(size[0], size[1]);
    pick(
        &label.grid,
        h.state().scene_codes().unwrap(),
        &basis,
        local.x as u32,
        local.y as u32,
    )
    .expect("a voxel there")
}

#[test]
fn two_clicks_measure_the_distance_and_the_height_above_ground() {
    let mut h = inspector(bundled_sample());
    wait_for(&mut h, "the first frame", loaded(0));
    let rect = h.state().viewport_rect().unwrap();
    let (p, q) = (
        rect.center() + egui::vec2(-60.0, 50.0),
        rect.center() + egui::vec2(70.0, -40.0),
    );
    let (a, b) = (voxel_at(&h, p), voxel_at(&h, q));
    click_at(&mut h, p, egui::Modifiers::NONE);
    h.run_steps(1);
    h.get_by_label("click another voxel to measure");
    click_at(&mut h, q, egui::Modifiers::NONE);
    h.run_steps(1);
    // The panels keep their widths as the probe's text grows, and the view its picks.
    assert_eq!(
        h.state().viewport_rect().unwrap(),
        rect,
        "the viewport kept its size"
    );
    let clicked = h.state().probes().1.map(|f| f.ijk);
    assert_eq!(clicked, Some(b));
    let label = h.state().frame().unwrap().label.clone();
    let g = &label.grid;
    let centre =
        |v: [usize; 3]| [0, 1, 2].map(|i| g.min[i] + (v[i] as f64 + 0.5) * g.voxel_size[i]);
    let (ca, cb) = (centre(a), centre(b));
    let d = [cb[0] - ca[0], cb[1] - ca[1], cb[2] - ca[2]];
    let total = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let horizontal = d[0].hypot(d[1]);
    h.get_by_label(&format!(
        "from the previous click {total:.2} m (horizontal {horizontal:.2}, vertical {:+.2})",
        d[2]
    ));
    assert!(total > 1.0, "two voxels apart");
    // The height: the top of the highest flat-class voxel under b in its column (or the
    // nearest column holding one), to b's bottom.
    let flat = ["driveable_surface", "other_flat", "sidewalk", "terrain"];
    let tax = label.taxonomy();
    let is_flat =
        |i: usize, j: usize, k: usize| flat.contains(&tax.name(label.semantics.get([i, j, k])));
    let class_at = |i: usize, j: usize, k: usize| tax.name(label.semantics.get([i, j, k]));
    let want = if is_flat(b[0], b[1], b[2]) {
        Some((0.0, 0.0, class_at(b[0], b[1], b[2])))
    } else {
        let mut best: Option<(f64, f64, &str)> = None;
        for i in b[0].saturating_sub(10)..(b[0] + 11).min(g.dims[0]) {
            for j in b[1].saturating_sub(10)..(b[1] + 11).min(g.dims[1]) {
                let (di, dj) = (i as f64 - b[0] as f64, j as f64 - b[1] as f64);
                if di * di + dj * dj > 100.0 {
                    continue;
                }
                let away = (di * g.voxel_size[0]).hypot(dj * g.voxel_size[1]);
                if let Some(k) = (0..b[2]).rev().find(|&k| is_flat(i, j, k))
                    && best.is_none_or(|x| away < x.1)
                {
                    best = Some((
                        (b[2] - k - 1) as f64 * g.voxel_size[2],
                        away,
                        class_at(i, j, k),
                    ));
                }
            }
        }
        best
    };
    let (metres, away, class) = want.expect("ground near the clicked voxel");
    h.get_by_label(&if away > 0.0 {
        format!("height above ground {metres:.2} m ({class}, {away:.1} m beside)")
    } else {
        format!("height above ground {metres:.2} m ({class})")
    });
}
