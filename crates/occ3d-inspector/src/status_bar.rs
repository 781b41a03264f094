//! The status bar: file, frame, voxel counts, loading state and the (absence of) unsaved edits.

use super::Inspector;
use occ3d_core::format::thousands;

pub fn show(app: &Inspector, ui: &mut egui::Ui) {
    egui::Panel::bottom("status").show(ui, |ui| {
        ui.horizontal(|ui| {
            if app.is_loading() {
                ui.spinner();
                let what = match (app.wanted, &app.source) {
                    (Some((i, _)), Some(s)) => {
                        format!("loading frame {} of {}…", i + 1, s.frames.len())
                    }
                    _ => "opening…".to_string(),
                };
                ui.label(what);
                ui.separator();
            }
            match &app.frame {
                Some(f) => {
                    let cwd = std::env::current_dir().unwrap_or_default();
                    let path = f.frame.label.strip_prefix(&cwd).unwrap_or(&f.frame.label);
                    ui.label(path.display().to_string());
                    ui.separator();
                    let n = app.source.as_ref().map_or(1, |s| s.frames.len());
                    ui.label(format!("frame {}/{n}", f.index + 1));
                    ui.separator();
                    ui.label(format!(
                        "{} occupied · {} LiDAR-observed · {} camera-observed",
                        thousands(f.stats.occupied()),
                        thousands(f.stats.lidar_observed()),
                        thousands(f.stats.camera_observed())
                    ));
                    if let Some(n) = app
                        .source
                        .as_ref()
                        .and_then(|s| s.labelled_by_rule(&f.frame))
                    {
                        ui.separator();
                        ui.colored_label(
                            egui::Color32::from_rgb(230, 160, 40),
                            "static labels by rule",
                        )
                        .on_hover_text(format!(
                            "{} static points had no labelled neighbour (no lidarseg, or far \
                                 sweeps) and were labelled by height above the ground \
                                 (generation.json, unlabelled.rule)",
                            thousands(n as u64)
                        ));
                    }
                    ui.separator();
                    if app.is_dirty() {
                        ui.colored_label(egui::Color32::from_rgb(230, 160, 40), "unsaved changes");
                    } else {
                        ui.label("no unsaved changes");
                    }
                    if let Some(ms) = app.last_switch_ms {
                        ui.separator();
                        ui.label(format!("loaded in {ms:.0} ms"));
                    }
                }
                None if !app.is_loading() => {
                    ui.label("nothing open: File > Open");
                }
                None => {}
            }
        });
    });
}
