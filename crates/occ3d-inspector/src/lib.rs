//! The inspector: a native eframe/egui application to audit labels, masks and camera
//! reprojections. This module holds the application state and wires the panels together; the
//! panels are one file each, the 3D viewport goes through `viewport_gpu`, and every algorithm
//! lives in the libraries (`occ3d_core::inspect`, `occ3d_core::edit`, `occ3d_render`).

#![forbid(unsafe_code)]

mod cameras;
mod edit_dialogs;
mod edit_panel;
mod editing;
mod export;
mod help;
mod keys;
mod layer_panel;
mod layer_state;
mod legend;
mod lidar_worker;
mod loader;
mod menu;
mod navigator;
mod offscreen;
mod orbit;
mod probe_panel;
mod queue_panel;
mod reviewing;
mod scene_edit_panel;
mod scene_editing;
mod settings;
mod status_bar;
mod viewport;
mod viewport_gpu;
mod viewport_resolution;

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

pub use edit_panel::EditPanel;
pub use editing::{Brush, Editor, Pending, Tools};
pub use export::Target as ExportTarget;
pub use layer_state::{DiffMode, LayerState};
pub use orbit::Orbit;
pub use scene_editing::{SceneStep, Scope};
pub use settings::{Settings, Theme};

use keys::Action;
use loader::{Loader, Reply, Request};
use occ3d_core::error::{Error, Result};
use occ3d_core::inspect::instances::{cameras_seeing, highlight_mask};
use occ3d_core::inspect::probe::VoxelFacts;
use occ3d_core::inspect::review::ReviewSession;
use occ3d_core::inspect::{LoadedFrame, Source};
use occ3d_render::{display_codes, update_display_codes};
use offscreen::Offscreen;
use viewport_gpu::{Scene, SceneEdit, ViewportResources};

/// Where the bundled sample (the bundled scene's generated labels) lies inside a checkout.
pub const BUNDLED_SAMPLE: &str = "sample-scenes/synth-0001-occ3d";

/// The labels `cargo run --release` opens with no path: `OCC3D_STUDIO_SAMPLE` if set, else the
/// bundled sample of the checkout that holds the executable (`target/<profile>/` sits in it) or
/// the current folder. An installed binary far from any checkout gets an error saying how to
/// open something.
pub fn bundled_sample() -> Result<PathBuf> {
    if let Some(p) = std::env::var_os("OCC3D_STUDIO_SAMPLE") {
        return Ok(PathBuf::from(p));
    }
    let exe = std::env::current_exe().ok();
    let cwd = std::env::current_dir().ok();
    let starts = exe.iter().chain(cwd.iter());
    starts
        .flat_map(|p| p.ancestors().take(5))
        .map(|dir| dir.join(BUNDLED_SAMPLE))
        .find(|candidate| candidate.is_dir())
        .ok_or_else(|| {
            Error::Invalid(format!(
                "no path given and no bundled sample ({BUNDLED_SAMPLE}) beside the executable or \
                 in the current folder: pass labels or a root (`occ3d-studio view PATH`), run \
                 from a clone of the repository, or set OCC3D_STUDIO_SAMPLE"
            ))
        })
}

/// Opens the inspector window on `path`; fails with a clear message where there is no display.
pub fn run(path: PathBuf) -> Result<()> {
    let started = Instant::now();
    let has_display = ["DISPLAY", "WAYLAND_DISPLAY"]
        .iter()
        .any(|v| std::env::var_os(v).is_some_and(|s| !s.is_empty()));
    if !has_display {
        return Err(Error::Invalid(
            "no display (DISPLAY and WAYLAND_DISPLAY are unset): the inspector needs a window; \
             for images without one use `occ3d-studio render` (see --help)"
                .into(),
        ));
    }
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("Occ3D Studio")
            .with_inner_size([1400.0, 900.0]),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    eframe::run_native(
        "Occ3D Studio",
        options,
        Box::new(move |cc| {
            let mut app = Inspector::new(cc, Some(path));
            app.started = started;
            Ok(Box::new(app))
        }),
    )
    .map_err(|e| Error::Invalid(format!("could not open the inspector window: {e}")))
}

/// The whole application state.
pub struct Inspector {
    settings: Settings,
    loader: Loader,
    source: Option<Arc<Source>>,
    /// The frame shown.
    frame: Option<LoadedFrame>,
    /// The frame being loaded, with when the request was made.
    wanted: Option<(usize, Instant)>,
    orbit: Orbit,
    layers: Option<LayerState>,
    scene: Option<Scene>,
    scene_version: u64,
    scene_dirty: bool,
    offscreen: Option<Offscreen>,
    /// The camera strip and its state.
    cameras: cameras::CameraStrip,
    /// The hover/click inspector and its state.
    probe: probe_panel::Probe,
    error: Option<String>,
    help: help::Help,
    export: export::ExportDialog,
    /// Time from a frame request to its first rendered frame, for the status bar.
    last_switch_ms: Option<f64>,
    /// A frame whose first draw was submitted in the previous UI pass, with its request time:
    /// the next pass starts once that draw was presented.
    drawn: Option<(usize, Instant)>,
    /// The consistency figures of the frame being switched to, asked for once no switch waits
    /// for its first draw (so that they do not take the cores from the switch).
    consistency_due: Option<Request>,
    /// When the process started the inspector (for the start-up timing).
    started: Instant,
    /// Milliseconds from the last frame request to its data arriving (the timing log's split).
    arrived_ms: Option<f64>,
    /// `OCC3D_STUDIO_TIMINGS` is set: print start-up and frame-switch times to stderr.
    log_timings: bool,
    gpu_ready: bool,
    /// The viewport's rectangle in the last pass (points).
    viewport_rect: Option<egui::Rect>,
    /// The viewport's resolution while the view moves.
    resolution: viewport_resolution::AdaptiveResolution,
    /// How long the viewport's last draw took.
    draw_time: viewport_gpu::DrawTime,
    /// Editing state and tools.
    editor: Editor,
    /// The editing tools' options.
    tools: Tools,
    /// The edit panel and its state.
    edit_panel: edit_panel::EditPanel,
    /// The review statuses of the open root's frames.
    review: Option<ReviewSession>,
    /// The review queue window and its state.
    queue: queue_panel::QueuePanel,
}

impl Inspector {
    /// Builds the app; `path` (or the last opened one) starts loading at once.
    pub fn new(cc: &eframe::CreationContext<'_>, path: Option<PathBuf>) -> Inspector {
        let settings: Settings = cc
            .storage
            .and_then(|s| eframe::get_value(s, settings::KEY))
            .unwrap_or_default();
        let draw_time = cc
            .wgpu_render_state
            .as_ref()
            .map(ViewportResources::install);
        let gpu_ready = draw_time.is_some();
        let offscreen = cc.wgpu_render_state.as_ref().map(Offscreen::new);
        let ctx = cc.egui_ctx.clone();
        let mut app = Inspector {
            loader: Loader::start(move || ctx.request_repaint()),
            settings,
            source: None,
            frame: None,
            wanted: None,
            orbit: Orbit::default(),
            layers: None,
            scene: None,
            scene_version: 0,
            scene_dirty: false,
            offscreen,
            cameras: Default::default(),
            probe: Default::default(),
            error: None,
            help: Default::default(),
            export: export::ExportDialog::default(),
            last_switch_ms: None,
            drawn: None,
            consistency_due: None,
            started: Instant::now(),
            arrived_ms: None,
            log_timings: std::env::var_os("OCC3D_STUDIO_TIMINGS").is_some(),
            gpu_ready,
            viewport_rect: None,
            resolution: Default::default(),
            draw_time: draw_time.unwrap_or_default(),
            editor: Editor::default(),
            tools: Tools::default(),
            edit_panel: Default::default(),
            review: None,
            queue: Default::default(),
        };
        app.apply_theme(&cc.egui_ctx);
        if let Some(p) = path.or_else(|| app.settings.last_path.clone()) {
            app.open(p);
        }
        app
    }

    /// A native file dialog starting in the folder of the last opened path.
    fn file_dialog(&self) -> rfd::FileDialog {
        let dialog = rfd::FileDialog::new();
        let dir = self.settings.last_path.as_ref().map(|p| {
            if p.is_dir() {
                p.clone()
            } else {
                p.parent().map(PathBuf::from).unwrap_or_default()
            }
        });
        match dir {
            Some(d) if d.is_dir() => dialog.set_directory(d),
            _ => dialog,
        }
    }

    /// Starts opening `path` (a file or a folder).
    pub fn open(&mut self, path: PathBuf) {
        self.settings.last_path = Some(path.clone());
        self.wanted = Some((0, Instant::now()));
        self.loader.send(Request::Open(path, 0));
    }

    /// Starts loading frame `index` of the open source (the view is kept); with unsaved edits
    /// it asks first.
    pub fn go_to(&mut self, index: usize) {
        if self.is_dirty() && self.frame.as_ref().is_some_and(|f| f.index != index) {
            self.editor.pending = Some(Pending::Frame(index));
            return;
        }
        self.load_frame(index);
    }

    /// Loads frame `index` without asking.
    fn load_frame(&mut self, index: usize) {
        let Some(source) = &self.source else { return };
        if index >= source.frames.len() || self.frame.as_ref().is_some_and(|f| f.index == index) {
            return;
        }
        self.wanted = Some((index, Instant::now()));
        self.loader.send(Request::Frame(source.clone(), index));
    }

    /// Steps `delta` frames.
    pub fn step(&mut self, delta: isize) {
        let current = self
            .wanted
            .map(|w| w.0)
            .or(self.frame.as_ref().map(|f| f.index));
        if let (Some(i), Some(source)) = (current, &self.source) {
            let n = source.frames.len() as isize;
            self.go_to((i as isize + delta).clamp(0, n - 1) as usize);
        }
    }

    /// Whether anything is still loading.
    pub fn is_loading(&self) -> bool {
        self.loader.pending > 0
    }

    /// The frame shown.
    pub fn frame(&self) -> Option<&LoadedFrame> {
        self.frame.as_ref()
    }

    /// The open source.
    pub fn source(&self) -> Option<&Source> {
        self.source.as_deref()
    }

    /// The display state.
    pub fn layers(&self) -> Option<&LayerState> {
        self.layers.as_ref()
    }

    /// The camera controller.
    pub fn orbit(&self) -> &Orbit {
        &self.orbit
    }

    /// The grid of display codes the viewport draws.
    pub fn scene_codes(&self) -> Option<&occ3d_core::grid::Dense3<u8>> {
        self.scene.as_ref().map(|s| s.codes.as_ref())
    }

    /// The viewport's rectangle in the last pass (points).
    pub fn viewport_rect(&self) -> Option<egui::Rect> {
        self.viewport_rect
    }

    /// Whether the camera strip has rendered every camera of the frame.
    pub fn cameras_ready(&self) -> bool {
        self.cameras.ready()
    }

    /// Whether every camera with a 2D mask shows its consistency figure.
    pub fn consistency_ready(&self) -> bool {
        self.frame
            .as_ref()
            .is_some_and(|f| self.cameras.consistency_ready(f))
    }

    /// The error shown, if any.
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }

    /// Asks the LiDAR worker what the shown keyframe's rays make of voxel `flat`, when the
    /// source is a generated root (whose scene the rays are rebuilt from); whether it asked.
    fn ask_lidar(&mut self, flat: usize) -> bool {
        let (Some(source), Some(frame)) = (&self.source, &self.frame) else {
            return false;
        };
        if source.generation.is_none() || source.keyframe(&frame.frame).is_none() {
            return false;
        }
        let request = Request::Lidar(source.clone(), frame.index, flat);
        self.loader.send(request);
        true
    }

    /// The LiDAR rays the probe shows for the clicked voxel, once the worker answered.
    pub fn clicked_lidar(&self) -> Option<&occ3d_core::inspect::lidar_probe::LidarReport> {
        self.probe.lidar()
    }

    /// The voxel under the pointer and the clicked one.
    pub fn probes(&self) -> (Option<&VoxelFacts>, Option<&VoxelFacts>) {
        (self.probe.hover(), self.probe.selected())
    }

    /// Records how long the last frame switch took, from request to presented frame, and asks
    /// the loader to prefetch, now that the switch is done, the frame the next-unreviewed key
    /// would show and the presented frame's neighbours.
    fn finish_switch(&mut self) {
        let Some((index, started)) = self.drawn.take() else {
            return;
        };
        if let Some(source) = &self.source {
            let neighbours = [index + 1, index.wrapping_sub(1)];
            let ahead = self.unreviewed_after(index).into_iter().chain(neighbours);
            let mut wanted: Vec<usize> = Vec::new();
            for i in ahead {
                if !wanted.contains(&i) {
                    wanted.push(i);
                }
            }
            self.loader.send(Request::Prefetch(source.clone(), wanted));
        }
        let ms = started.elapsed().as_secs_f64() * 1e3;
        if self.log_timings {
            let since_start = self.started.elapsed().as_secs_f64() * 1e3;
            let arrived = self.arrived_ms.map_or(String::new(), |a| {
                format!(", its data arrived after {a:.0} ms")
            });
            eprintln!(
                "frame {} shown {ms:.0} ms after its request{arrived} ({since_start:.0} ms after start)",
                index + 1
            );
        }
        self.last_switch_ms = Some(ms);
    }

    fn apply_theme(&self, ctx: &egui::Context) {
        ctx.set_theme(match self.settings.theme {
            Theme::Dark => egui::Theme::Dark,
            Theme::Light => egui::Theme::Light,
        });
    }

    fn receive(&mut self) {
        let replies = self.loader.poll();
        self.handle(replies);
    }

    /// A frame asked for in this pass (a click in a side panel) and already prefetched arrives
    /// within a few milliseconds: waiting that long here lets the viewport draw it in this very
    /// pass instead of the next, which on a software rasteriser saves a whole window repaint.
    fn receive_requested_frame(&mut self) {
        // Only right after the request: a frame that is really loading is not waited for.
        let just_asked = self.wanted.is_some_and(|(i, at)| {
            at.elapsed() < std::time::Duration::from_millis(50)
                && self.frame.as_ref().is_none_or(|f| f.index != i)
        });
        if just_asked {
            let replies = self
                .loader
                .poll_within(std::time::Duration::from_millis(15));
            self.handle(replies);
            self.refresh_scene();
        }
    }

    fn handle(&mut self, replies: Vec<Reply>) {
        for reply in replies {
            match reply {
                Reply::Opened(source) => {
                    self.error = None;
                    self.review = ReviewSession::open(&source).unwrap_or_else(|e| {
                        self.error = Some(e.to_string());
                        None
                    });
                    self.source = Some(source);
                    self.queue.clear();
                }
                Reply::Frame(frame) => self.show_frame(*frame),
                Reply::Consistency(index, per_camera) => {
                    if let Some(frame) = self.frame.as_ref().filter(|f| f.index == index) {
                        self.cameras.set_consistency(frame, &per_camera);
                    }
                }
                Reply::ConsistencyFailed(index, message) => {
                    if self.frame.as_ref().is_some_and(|f| f.index == index) {
                        self.cameras.consistency_failed(&message);
                    }
                }
                Reply::Objects(scene, objects) => self.editor.objects_tracked(&scene, objects),
                Reply::Lidar(index, answer) => {
                    if self.frame.as_ref().is_some_and(|f| f.index == index) {
                        self.probe.lidar_answered(answer);
                    }
                }
                Reply::ObjectsFailed(scene, message) => {
                    self.editor.objects_tracked(&scene, None);
                    self.editor.message = Some(format!("tracking {scene}'s objects: {message}"));
                }
                Reply::Failed(message) => {
                    self.error = Some(message);
                    self.wanted = None;
                }
            }
        }
    }

    fn show_frame(&mut self, frame: LoadedFrame) {
        if self.wanted.is_some_and(|(i, _)| i != frame.index) {
            return;
        }
        self.arrived_ms = self.wanted.map(|(_, t)| t.elapsed().as_secs_f64() * 1e3);
        let nz = frame.label.grid.dims[2];
        let keep = self.layers.as_ref().is_some_and(|l| {
            l.z_range.1 < nz
                && self
                    .frame
                    .as_ref()
                    .is_some_and(|f| f.label.grid.dims == frame.label.grid.dims)
        });
        if !keep {
            self.layers = Some(LayerState::new(
                self.settings.default_layer,
                self.settings.unobserved_floor_only,
                self.settings.muted_background,
                nz,
            ));
        }
        if let Some(l) = &mut self.layers {
            l.highlight = None;
        }
        self.cameras.reset(frame.cameras.len());
        self.consistency_due = None;
        if let Some(source) = &self.source
            && frame.cameras.iter().any(|c| c.mask.is_some())
        {
            let request = Request::Consistency(
                source.clone(),
                frame.index,
                frame.frame.clone(),
                Arc::new(frame.label.clone()),
            );
            self.consistency_due = Some(request);
        }
        self.probe.clear();
        self.frame = Some(frame);
        self.scene_dirty = true;
        self.editor_frame_changed();
    }

    /// Rebuilds the display codes after a change of frame or layers.
    fn refresh_scene(&mut self) {
        if !self.scene_dirty {
            return;
        }
        self.scene_dirty = false;
        let (Some(frame), Some(layers)) = (&self.frame, &self.layers) else {
            return;
        };
        self.scene_version += 1;
        let codes = match &self.editor.preview {
            // A region preview: the refined label's difference to the current one.
            Some(p) => {
                let mut options = layers.options(frame);
                options.diff_against = Some(&frame.label.semantics);
                display_codes(&p.label, &options)
            }
            None => display_codes(&frame.label, &layers.options(frame)),
        };
        self.scene = Some(Scene {
            version: self.scene_version,
            grid: frame.label.grid,
            codes: Arc::new(codes),
            palette: Arc::new(layers.palette(frame)),
            edit: None,
        });
        self.cameras.mark_dirty();
    }

    /// After an edit changed `voxels` of the shown label: their display codes only are
    /// recomputed, and the renderers rewrite only their bricks. A change of layers still
    /// pending rebuilds the scene instead.
    fn scene_follow_edit(&mut self, voxels: Vec<u32>) {
        let (Some(frame), Some(layers), Some(scene)) = (&self.frame, &self.layers, &mut self.scene)
        else {
            self.scene_dirty = true;
            return;
        };
        if self.scene_dirty {
            return;
        }
        let codes = Arc::make_mut(&mut scene.codes);
        update_display_codes(codes, &frame.label, &layers.options(frame), &voxels);
        self.scene_version += 1;
        scene.edit = Some(SceneEdit {
            since: scene.version,
            voxels: Arc::new(voxels),
        });
        scene.version = self.scene_version;
        self.cameras.mark_dirty();
    }

    /// Highlights general object `id` (none for `None` or 0) in the viewport and marks the
    /// cameras that see it.
    fn highlight_instance(&mut self, id: Option<u16>) {
        let (Some(frame), Some(state)) = (&self.frame, &mut self.layers) else {
            return;
        };
        state.highlight = id.and_then(|id| highlight_mask(&frame.label, id));
        let cameras: Vec<_> = frame.cameras.iter().map(|c| c.camera.clone()).collect();
        self.cameras.set_highlight(match &state.highlight {
            Some(mask) => cameras_seeing(&frame.label.grid, mask, &cameras),
            None => vec![false; cameras.len()],
        });
        self.scene_dirty = true;
    }

    /// The camera strip's renders of this pass (a tile, the enlarged camera).
    fn camera_renders(&mut self, ctx: &egui::Context) {
        let (Some(frame), Some(scene), Some(off)) = (&self.frame, &self.scene, &mut self.offscreen)
        else {
            return;
        };
        let opacity = self.settings.overlay_opacity;
        let first_draw_pending = self.drawn.is_some();
        let tile = self
            .cameras
            .refresh(ctx, (frame, scene, off), opacity, first_draw_pending);
        let enlarged = self
            .cameras
            .enlarged_window(ctx, (frame, scene, off), opacity);
        if let Err(e) = tile.and(enlarged) {
            self.error = Some(e.to_string());
        }
    }

    /// The cameras whose pixel rays reach the clicked voxel, as drawn over the view and tiles.
    pub fn clicked_camera_rays(&self) -> &[occ3d_core::inspect::probe::SeenBy] {
        self.probe.seen_by()
    }

    /// Which cameras see the highlighted general object.
    pub fn cameras_seeing_highlight(&self) -> &[bool] {
        self.cameras.sees_highlight()
    }

    /// Marks the display as changed.
    fn layers_changed(&mut self) {
        self.scene_dirty = true;
    }

    /// Does what a shortcut says.
    fn perform(&mut self, action: Action) {
        match action {
            Action::NextFrame => self.step(1),
            Action::PreviousFrame => self.step(-1),
            Action::ToggleBev => self.orbit.bev = !self.orbit.bev,
            Action::ResetView => {
                self.orbit = Orbit {
                    bev: self.orbit.bev,
                    ..Orbit::default()
                }
            }
            Action::Help => self.help.toggle(),
            Action::Layer(l) => {
                if let Some(state) = &mut self.layers {
                    state.layer = l;
                    self.scene_dirty = true;
                }
            }
            Action::Screenshot => self.export.open = true,
            Action::Review(status) => self.set_review_status(status),
            Action::NextUnreviewed => self.next_unreviewed(),
            Action::Undo => {
                self.undo();
            }
            Action::Redo => {
                self.redo();
            }
            Action::Save => {
                if let Err(e) = self.save() {
                    self.error = Some(e.to_string());
                }
            }
            Action::OpenFile | Action::OpenFolder => {
                let picked = if action == Action::OpenFolder {
                    self.file_dialog().pick_folder()
                } else {
                    self.file_dialog().add_filter("npz", &["npz"]).pick_file()
                };
                if let Some(p) = picked {
                    self.open(p);
                }
            }
        }
    }

    fn handle_keys(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let mut actions = Vec::new();
        let mut fly = [0.0f64; 3];
        ctx.input(|i| {
            for e in &i.events {
                if let egui::Event::Key {
                    key,
                    pressed: true,
                    modifiers,
                    ..
                } = e
                {
                    actions.extend(keys::action_for(*key, *modifiers));
                }
            }
            if !i.modifiers.command {
                let speed = if i.modifiers.shift { 4.0 } else { 1.0 };
                let held = |k| if i.key_down(k) { 1.0 } else { 0.0 };
                let dt = i.stable_dt.min(0.1) as f64 * 15.0 * speed;
                fly[0] = (held(egui::Key::W) - held(egui::Key::S)) * dt;
                fly[1] = (held(egui::Key::D) - held(egui::Key::A)) * dt;
                fly[2] = (held(egui::Key::E) - held(egui::Key::Q)) * dt;
            }
        });
        for action in actions {
            self.perform(action);
        }
        if fly != [0.0; 3] {
            self.orbit.fly(fly[0], fly[1], fly[2]);
            ctx.request_repaint();
        }
    }
}

impl eframe::App for Inspector {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        self.finish_switch();
        if ctx.input(|i| i.viewport().close_requested()) && self.is_dirty() {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
            self.editor.pending = Some(Pending::Quit);
        }
        self.receive();
        // Once the switch's first draw was submitted (or none can be: no GPU), the figures may
        // take the cores.
        if (self.wanted.is_none() || !self.gpu_ready)
            && let Some(request) = self.consistency_due.take()
        {
            self.loader.send(request);
        }
        if self.wanted.is_none() || !self.gpu_ready {
            self.ask_for_objects();
        }
        self.handle_keys(&ctx);
        self.refresh_scene();
        menu::show(self, ui);
        status_bar::show(self, ui);
        egui::Panel::left("navigator")
            .resizable(true)
            .default_size(250.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    navigator::show(self, ui);
                    ui.separator();
                    layer_panel::show(self, ui);
                    ui.separator();
                    legend::show(self, ui);
                });
            });
        egui::Panel::right("inspector")
            .resizable(true)
            .default_size(260.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    self.probe.show(ui);
                    ui.separator();
                    let clicked = self.probe.selected().map(|s| s.ijk);
                    let keyframes = self.scene_scope();
                    let action = self.frame.as_ref().and_then(|frame| {
                        let clicked = clicked.map(|ijk| frame.label.grid.flat(ijk));
                        let view = self.editor.view(frame, clicked, keyframes);
                        self.edit_panel.show(ui, view, &mut self.tools)
                    });
                    if let Some(action) = action {
                        self.perform_edit(action);
                    }
                    probe_panel::error(self, ui);
                });
            });
        if let Some(frame) = self.frame.as_ref().filter(|f| !f.cameras.is_empty()) {
            egui::Panel::bottom("cameras")
                .resizable(true)
                .default_size(370.0)
                .show(ui, |ui| {
                    let opacity = &mut self.settings.overlay_opacity;
                    let lidar = self.probe.lidar().map_or(&[][..], |r| &r.rays);
                    let rays = (self.probe.seen_by(), lidar);
                    self.cameras.show(ui, frame, opacity, rays);
                });
        }
        self.receive_requested_frame();
        egui::CentralPanel::default().show(ui, |ui| viewport::show(self, ui));
        self.refresh_scene();
        self.camera_renders(&ctx);
        export::window(self, &ctx);
        queue_panel::window(self, &ctx);
        self.help.window(&ctx);
        let unsaved = self.editor.pending.is_some();
        if let Some(answer) = edit_dialogs::show(&ctx, unsaved, self.editor.offer_recovery) {
            self.answer(&ctx, answer);
        }
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        eframe::set_value(storage, settings::KEY, &self.settings);
    }
}
