//! The status bar: file, its format's classes, frame, voxel counts, loading state and the (absence of) unsaved edits.

use crate::action::Action;
use crate::panel::Panel;
use crate::state::State;
use occ3d_core::format::thousands;

/// The status bar (it keeps no state of its own).
#[derive(Default)]
pub struct StatusBar;

impl Panel for StatusBar {
    fn show(&mut self, ui: &mut egui::Ui, state: &State) -> Vec<Action> {
        bar(ui, state);
        Vec::new()
    }
}

fn bar(ui: &mut egui::Ui, app: &State) {
    let loading = app.frames.is_loading();
    egui::Panel::bottom("status").show(ui, |ui| {
        ui.horizontal(|ui| {
            if loading {
                ui.spinner();
                let what = match (app.frames.wanted, &app.frames.source) {
                    (Some((i, _)), Some(s)) => {
                        format!("loading frame {} of {}…", i + 1, s.frames.len())
                    }
                    _ => "opening…".to_string(),
                };
                ui.label(what);
                ui.separator();
            }
            match &app.frames.frame {
                Some(f) => {
                    let cwd = std::env::current_dir().unwrap_or_default();
                    let path = f.frame.label.strip_prefix(&cwd).unwrap_or(&f.frame.label);
                    ui.label(path.display().to_string());
                    ui.separator();
                    ui.label(f.label.taxonomy().name)
                        .on_hover_text(format!("format {}", f.format));
                    ui.separator();
                    let n = app.frames.source.as_ref().map_or(1, |s| s.frames.len());
                    ui.label(format!("frame {}/{n}", f.index + 1));
                    ui.separator();
                    ui.label(format!(
                        "{} occupied · {} LiDAR-observed · {} camera-observed",
                        thousands(f.stats.occupied()),
                        thousands(f.stats.lidar_observed()),
                        thousands(f.stats.camera_observed())
                    ));
                    if let Some(stats) = app
                        .frames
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
                            "{} of {} aggregated points had no labelled neighbour (no lidarseg, \
                             or far sweeps): {} painted from the 2D masks, {} labelled by height \
                             above the ground (generation.json, unlabelled.rule)",
                            thousands(stats.labelled_by_rule as u64),
                            thousands(stats.points as u64),
                            thousands(stats.painted as u64),
                            thousands((stats.labelled_by_rule - stats.painted) as u64)
                        ));
                    }
                    ui.separator();
                    if app.is_dirty() {
                        ui.colored_label(egui::Color32::from_rgb(230, 160, 40), "unsaved changes");
                    } else {
                        ui.label("no unsaved changes");
                    }
                    if let Some(ms) = app.frames.timing.last_switch_ms {
                        ui.separator();
                        ui.label(format!("loaded in {ms:.0} ms"));
                    }
                }
                None if !loading => {
                    ui.label("nothing open: File > Open");
                }
                None => {}
            }
        });
    });
}
