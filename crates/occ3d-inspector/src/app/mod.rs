//! The application: the [`State`] the panels read, the [`Panels`] that own their own state, the
//! viewport and the offscreen renderer, laid out once per pass (`layout.rs`). Panels answer
//! with actions; `apply.rs` is the one place that carries them out, with the edit, scene-edit,
//! review and export operations beside it, and `replies.rs` takes the loader's replies.

mod apply;
mod comparing;
mod editing;
mod export;
mod layout;
mod locking;
mod replies;
mod reviewing;
mod scene;
mod scene_editing;
mod selecting;
mod switch;

use std::path::PathBuf;
use std::time::Instant;

use crate::action::Action;
use crate::cameras::offscreen::Offscreen;
use crate::display::Display;
use crate::edit::Tools;
use crate::frames::Frames;
use crate::layer_state::LayerState;
use crate::panels::Panels;
use crate::settings::{self, Settings, Theme};
use crate::state::State;
use crate::viewport::Viewport;
use crate::viewport::orbit::Orbit;
use occ3d_core::inspect::lidar_probe::LidarReport;
use occ3d_core::inspect::probe::{SeenBy, VoxelFacts};
use occ3d_core::inspect::{LoadedFrame, Source};

/// The whole application.
pub struct Inspector {
    /// What the panels read.
    state: State,
    /// Every panel's own state.
    panels: Panels,
    /// The 3D viewport (its rectangle, resolution and draw times).
    viewport: Viewport,
    /// Renders on the window's device for the camera strip and exports (none without one).
    offscreen: Option<Offscreen>,
}

impl Inspector {
    /// Builds the app; `path` (or the last opened one) starts loading at once.
    pub fn new(cc: &eframe::CreationContext<'_>, path: Option<PathBuf>) -> Inspector {
        let settings: Settings = cc
            .storage
            .and_then(|s| eframe::get_value(s, settings::KEY))
            .unwrap_or_default();
        let ctx = cc.egui_ctx.clone();
        let state = State {
            settings,
            frames: Frames::start(move || ctx.request_repaint()),
            display: Display::default(),
            probe: Default::default(),
            editor: Default::default(),
            tools: Tools::default(),
            selecting: Default::default(),
            review: None,
            error: None,
        };
        let mut app = Inspector {
            state,
            panels: Panels::default(),
            viewport: Viewport::new(cc.wgpu_render_state.as_ref()),
            offscreen: cc.wgpu_render_state.as_ref().map(Offscreen::new),
        };
        app.apply_theme(&cc.egui_ctx);
        if let Some(p) = path.or_else(|| app.state.settings.last_path.clone()) {
            app.open(p);
        }
        app
    }

    /// Counts the start-up timing from `started` (when the process began) instead of now.
    pub(crate) fn started_at(mut self, started: Instant) -> Inspector {
        self.state.frames.timing.started = started;
        self
    }

    /// Carries out `actions` in order (what the panels, keys and tests ask for).
    pub fn apply_all(&mut self, ctx: &egui::Context, actions: Vec<Action>) {
        for action in actions {
            self.apply(ctx, action);
        }
    }

    /// The model the panels read.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// Starts opening `path` (a file or a folder).
    pub fn open(&mut self, path: PathBuf) {
        self.state.settings.last_path = Some(path.clone());
        self.state.frames.open(path);
    }

    /// Starts loading frame `index` of the open source (the view is kept); with unsaved edits
    /// it asks first.
    pub fn go_to(&mut self, index: usize) {
        let shown = self.state.frames.shown();
        if self.state.is_dirty() && shown.is_some_and(|i| i != index) {
            self.state.editor.pending = Some(crate::edit::Pending::Frame(index));
            return;
        }
        self.state.frames.load(index);
    }

    /// Steps `delta` frames.
    pub fn step(&mut self, delta: isize) {
        if let Some(i) = self.state.frames.stepped(delta) {
            self.go_to(i);
        }
    }

    /// Whether anything is still loading.
    pub fn is_loading(&self) -> bool {
        self.state.frames.is_loading()
    }

    /// The frame shown.
    pub fn frame(&self) -> Option<&LoadedFrame> {
        self.state.frames.frame.as_ref()
    }

    /// The open source.
    pub fn source(&self) -> Option<&Source> {
        self.state.frames.source.as_deref()
    }

    /// The display state.
    pub fn layers(&self) -> Option<&LayerState> {
        self.state.display.layers.as_ref()
    }

    /// The camera controller.
    pub fn orbit(&self) -> &Orbit {
        &self.state.display.orbit
    }

    /// The grid of display codes the viewport draws.
    pub fn scene_codes(&self) -> Option<&occ3d_core::grid::Dense3<u8>> {
        self.state.display.scene.as_ref().map(|s| s.codes.as_ref())
    }

    /// The viewport's rectangle in the last pass (points).
    pub fn viewport_rect(&self) -> Option<egui::Rect> {
        self.viewport.rect()
    }

    /// The camera strip (its tiles' and the enlarged image's rectangles).
    pub fn camera_strip(&self) -> &crate::cameras::CameraStrip {
        &self.panels.cameras
    }

    /// Whether the camera strip has rendered every camera of the frame.
    pub fn cameras_ready(&self) -> bool {
        self.panels.cameras.ready()
    }

    /// Whether every camera with a 2D mask shows its consistency figure.
    pub fn consistency_ready(&self) -> bool {
        self.frame()
            .is_some_and(|f| self.panels.cameras.consistency_ready(f))
    }

    /// The error shown, if any.
    pub fn error(&self) -> Option<&str> {
        self.state.error.as_deref()
    }

    /// The LiDAR rays the probe shows for the clicked voxel, once the worker answered.
    pub fn clicked_lidar(&self) -> Option<&LidarReport> {
        self.state.probe.lidar()
    }

    /// The voxel under the pointer and the clicked one.
    pub fn probes(&self) -> (Option<&VoxelFacts>, Option<&VoxelFacts>) {
        (self.state.probe.hover(), self.state.probe.selected())
    }

    /// The cameras whose pixel rays reach the clicked voxel, as drawn over the view and tiles.
    pub fn clicked_camera_rays(&self) -> &[SeenBy] {
        self.state.probe.seen_by()
    }

    /// Which cameras see the highlighted general object.
    pub fn cameras_seeing_highlight(&self) -> &[bool] {
        self.panels.cameras.sees_highlight()
    }

    fn apply_theme(&self, ctx: &egui::Context) {
        ctx.set_theme(match self.state.settings.theme {
            Theme::Dark => egui::Theme::Dark,
            Theme::Light => egui::Theme::Light,
        });
    }
}

impl eframe::App for Inspector {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.pass(ui);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        eframe::set_value(storage, settings::KEY, &self.state.settings);
    }
}
