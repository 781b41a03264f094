//! The open source, the frame shown and the frame being switched to, with the loader that fetches
//! them off the UI thread and the switch's timings (request, data arrived, first draw presented).

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use super::loader::Loader;
use super::messages::{Reply, Request};
use occ3d_core::inspect::{LoadedFrame, Source};

/// The frames' state.
pub struct Frames {
    loader: Loader,
    /// The open source.
    pub source: Option<Arc<Source>>,
    /// The frame shown.
    pub frame: Option<LoadedFrame>,
    /// The frame being loaded, with when the request was made.
    pub wanted: Option<(usize, Instant)>,
    /// The shown frame's file was written by a scene edit and is being read again: until it
    /// arrives, the label in memory is the one from before, and edits wait (made on it, they
    /// would be saved over the scene edit that their journal holds).
    pub rereading: bool,
    /// A frame whose first draw was submitted in the previous UI pass, with its request time:
    /// the next pass starts once that draw was presented.
    pub drawn: Option<(usize, Instant)>,
    /// The consistency figures of the frame being switched to, asked for once no switch waits
    /// for its first draw (so that they do not take the cores from the switch).
    pub consistency_due: Option<Request>,
    /// How long the switches take.
    pub timing: SwitchTiming,
}

/// The frame switches' timings, for the status bar and `OCC3D_STUDIO_TIMINGS`.
pub struct SwitchTiming {
    /// When the process started the inspector (for the start-up timing).
    pub started: Instant,
    /// Time from the last frame request to its first rendered frame.
    pub last_switch_ms: Option<f64>,
    /// Milliseconds from the last frame request to its data arriving.
    pub arrived_ms: Option<f64>,
    /// Milliseconds from the last frame request to its first draw's submission: the window's
    /// own work on the switch, before the viewport's draw, egui's paint and the present.
    pub submitted_ms: Option<f64>,
    /// `OCC3D_STUDIO_TIMINGS` is set: print start-up and frame-switch times to stderr.
    pub log: bool,
}

impl Frames {
    /// Starts the loader; `wake` is called after each of its replies.
    pub fn start(wake: impl Fn() + Send + Sync + 'static) -> Frames {
        Frames {
            loader: Loader::start(wake),
            source: None,
            frame: None,
            wanted: None,
            rereading: false,
            drawn: None,
            consistency_due: None,
            timing: SwitchTiming {
                started: Instant::now(),
                last_switch_ms: None,
                arrived_ms: None,
                submitted_ms: None,
                log: std::env::var_os("OCC3D_STUDIO_TIMINGS").is_some(),
            },
        }
    }

    /// Sends `request` to the loader's workers.
    pub fn send(&mut self, request: Request) {
        self.loader.send(request);
    }

    /// Starts opening `path` (a file or a folder).
    pub fn open(&mut self, path: PathBuf) {
        self.wanted = Some((0, Instant::now()));
        self.send(Request::Open(path, 0));
    }

    /// Starts loading frame `index` of the open source, unless it is shown or out of range.
    pub fn load(&mut self, index: usize) {
        let Some(source) = &self.source else { return };
        if index >= source.frames.len() || self.shown() == Some(index) {
            return;
        }
        let request = Request::Frame(source.clone(), index);
        self.wanted = Some((index, Instant::now()));
        self.send(request);
    }

    /// The index of the frame shown.
    pub fn shown(&self) -> Option<usize> {
        self.frame.as_ref().map(|f| f.index)
    }

    /// The frame being switched to, else the one shown.
    pub fn current(&self) -> Option<usize> {
        self.wanted.map(|w| w.0).or(self.shown())
    }

    /// The frame `delta` frames from the current one, clamped to the source.
    pub fn stepped(&self, delta: isize) -> Option<usize> {
        let (i, n) = (self.current()?, self.source.as_ref()?.frames.len() as isize);
        Some((i as isize + delta).clamp(0, n - 1) as usize)
    }

    /// Whether anything is still loading.
    pub fn is_loading(&self) -> bool {
        self.loader.pending > 0
    }

    /// The replies that arrived.
    pub fn poll(&mut self) -> Vec<Reply> {
        self.loader.poll()
    }

    /// A frame asked for in this pass (a click in a side panel) and already prefetched arrives
    /// within a few milliseconds: waiting that long lets the viewport draw it in this very pass
    /// instead of the next, which on a software rasteriser saves a whole window repaint. Only
    /// right after the request: a frame that is really loading is not waited for.
    pub fn poll_just_requested(&mut self) -> Vec<Reply> {
        let just_asked = self.wanted.is_some_and(|(i, at)| {
            at.elapsed() < Duration::from_millis(50) && self.shown() != Some(i)
        });
        if !just_asked {
            return Vec::new();
        }
        self.loader.poll_within(Duration::from_millis(15))
    }

    /// The viewport submitted the wanted frame's first draw.
    pub fn first_draw_submitted(&mut self) {
        let shown = self.shown();
        if let Some(drawn) = self.wanted.take_if(|(i, _)| shown == Some(*i)) {
            self.timing.submitted_ms = Some(drawn.1.elapsed().as_secs_f64() * 1e3);
            self.drawn = Some(drawn);
        }
    }

    /// Whether the frame being switched to waits for its first draw.
    pub fn switching(&self) -> bool {
        self.wanted.is_some()
    }

    /// A frame arrived: whether it is the one wanted (or none is), with the time its data took.
    pub fn accept(&mut self, index: usize) -> bool {
        if self.wanted.is_some_and(|(i, _)| i != index) {
            return false;
        }
        self.timing.arrived_ms = self.wanted.map(|(_, t)| t.elapsed().as_secs_f64() * 1e3);
        true
    }

    /// The frame switch whose first draw was presented: records how long it took (from request
    /// to presented frame) and returns its frame index. `draw_ms` is how long the viewport's
    /// draw of it took, for the log.
    pub fn finish_switch(&mut self, draw_ms: Option<f32>) -> Option<usize> {
        let (index, started) = self.drawn.take()?;
        let ms = started.elapsed().as_secs_f64() * 1e3;
        let t = &mut self.timing;
        if t.log {
            let since_start = t.started.elapsed().as_secs_f64() * 1e3;
            let arrived = t.arrived_ms.map_or(String::new(), |a| {
                format!(", its data arrived after {a:.0} ms")
            });
            let parts = match (t.submitted_ms, draw_ms) {
                (Some(s), Some(d)) => format!(
                    "; its first draw was submitted after {s:.0} ms and took {d:.0} ms, \
                     the rest is egui's paint of the window and the present"
                ),
                _ => String::new(),
            };
            eprintln!(
                "frame {} shown {ms:.0} ms after its request{arrived}{parts} ({since_start:.0} ms after start)",
                index + 1
            );
        }
        t.last_switch_ms = Some(ms);
        Some(index)
    }
}
