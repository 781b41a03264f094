//! The one place that changes the state: every [`Action`] (from a panel, the viewport, a key, a
//! dialog or a test) is carried out here, directly or through the edit, review and export
//! operations beside this file.

use super::Inspector;
use crate::action::Action;
use crate::edit::Brush;
use crate::keys::Command;
use crate::messages::Request;
use crate::viewport::orbit::Orbit;
use occ3d_core::inspect::measure::height_above_ground;
use occ3d_core::inspect::probe::camera_report;

impl Inspector {
    /// Carries out `action`; `ctx` is the window's (themes, closing, repaints).
    pub fn apply(&mut self, ctx: &egui::Context, action: Action) {
        if !matches!(action, Action::Hover(_) | Action::FirstDrawSubmitted) {
            // What changed is drawn in the next pass even when no input comes.
            ctx.request_repaint();
        }
        let s = &mut self.state;
        match action {
            Action::Command(command) => self.command(command),
            Action::Open(path) => self.open(path),
            Action::PickPredictions => {
                let (Some(dir), Some(source)) = (
                    s.settings.file_dialog().pick_folder(),
                    s.frames.source.clone(),
                ) else {
                    return;
                };
                let index = s.frames.shown().unwrap_or(0);
                s.frames.wanted = Some((index, std::time::Instant::now()));
                s.frames.send(Request::Predictions(source, dir, index));
            }
            Action::GoTo(index) => self.go_to(index),
            Action::Step(delta) => self.step(delta),
            Action::SetLayers(mut layers) => {
                s.settings.default_layer = layers.layer;
                s.settings.unobserved_floor_only = layers.floor_only;
                if let Some(old) = &mut s.display.layers {
                    layers.highlight = old.highlight.take();
                    *old = layers;
                    s.display.dirty = true;
                }
            }
            Action::SetTheme(theme) => {
                s.settings.theme = theme;
                self.apply_theme(ctx);
            }
            Action::SetMuted(muted) => {
                s.settings.muted_background = muted;
                if let Some(l) = &mut s.display.layers {
                    l.muted = muted;
                }
                s.display.dirty = true;
            }
            Action::SetBev(bev) => s.display.orbit.bev = bev,
            Action::SetOpacity(opacity) => {
                s.settings.overlay_opacity = opacity;
                self.panels.cameras.mark_dirty();
            }
            Action::SetOrbit(orbit) => s.display.orbit = orbit,
            Action::Fly([forward, right, up]) => s.display.orbit.fly(forward, right, up),
            Action::ShowHelp => self.panels.help.open(),
            Action::OpenQueue => self.panels.queue.open = true,
            Action::Quit => ctx.send_viewport_cmd(egui::ViewportCommand::Close),
            Action::Hover(facts) => {
                if s.probe.hover() != facts.as_ref() {
                    ctx.request_repaint();
                }
                s.probe.hovered(facts);
            }
            Action::Click(flat) => self.click(flat),
            Action::SetRegion(min, max) => s.tools.region = (min, max),
            Action::SetTools(tools) => s.tools = *tools,
            Action::Edit(edit) => self.perform_edit(edit),
            Action::Select(select) => self.perform_select(select),
            Action::Compare(compare) => self.compare(compare),
            Action::Answer(answer) => self.answer(ctx, answer),
            Action::Export { target, size, path } => {
                let message = match self.export_png(&path, target, size) {
                    Ok(p) => format!("wrote {}", p.display()),
                    Err(e) => format!("error: {e}"),
                };
                self.panels.export.message = Some(message);
            }
            Action::FirstDrawSubmitted => s.frames.first_draw_submitted(),
            Action::Error(message) => s.error = Some(message),
        }
    }

    /// Does what a shortcut (or its menu entry) says.
    fn command(&mut self, command: Command) {
        let s = &mut self.state;
        match command {
            Command::NextFrame => self.step(1),
            Command::PreviousFrame => self.step(-1),
            Command::ToggleBev => s.display.orbit.bev = !s.display.orbit.bev,
            Command::ResetView => {
                let bev = s.display.orbit.bev;
                s.display.orbit = Orbit {
                    bev,
                    ..Orbit::default()
                }
            }
            Command::Help => self.panels.help.toggle(),
            Command::Layer(layer) => {
                if let Some(l) = &mut s.display.layers {
                    l.layer = layer;
                    s.display.dirty = true;
                }
            }
            Command::Screenshot => self.panels.export.open = true,
            Command::SelectTool(tool) => self.toggle_tool(tool),
            Command::ClearSelection => self.clear_selection(),
            Command::FlickerAB => self.compare(crate::action::CompareAction::Flicker),
            Command::Review(status) => self.set_review_status(status),
            Command::NextUnreviewed => self.next_unreviewed(),
            Command::Undo => {
                self.undo();
            }
            Command::Redo => {
                self.redo();
            }
            Command::Save => {
                if let Err(e) = self.save() {
                    self.state.error = Some(e.to_string());
                }
            }
            Command::OpenFile | Command::OpenFolder => {
                let dialog = s.settings.file_dialog();
                let picked = if command == Command::OpenFolder {
                    dialog.pick_folder()
                } else {
                    dialog.add_filter("npz", &["npz"]).pick_file()
                };
                if let Some(p) = picked {
                    self.open(p);
                }
            }
        }
    }

    /// A click in the viewport or a camera on voxel `flat` (or on nothing): with the brush off it
    /// probes the voxel (what the cameras and the LiDAR make of it) and highlights its object; with
    /// the brush on it paints or erases there.
    fn click(&mut self, flat: Option<usize>) {
        let s = &self.state;
        match (s.tools.brush, flat) {
            (Brush::Off, _) => {
                let stride = s
                    .frames
                    .source
                    .as_ref()
                    .map_or(1, |x| x.camera_pixel_stride());
                let cameras = flat
                    .zip(s.frames.frame.as_ref())
                    .map(|(flat, frame)| camera_report(frame, flat, stride))
                    .unwrap_or_default();
                let lidar = flat.filter(|&f| self.ask_lidar(f));
                let height = flat
                    .zip(self.state.frames.frame.as_ref())
                    .and_then(|(f, frame)| {
                        height_above_ground(&frame.label, frame.label.grid.unflat(f))
                    });
                self.state.probe.click(cameras, lidar, height);
                self.highlight_object(flat);
            }
            (_, Some(flat)) => {
                if let Err(e) = self.paint_at(flat) {
                    self.state.error = Some(e.to_string());
                }
            }
            _ => {}
        }
    }
}
