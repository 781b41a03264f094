//! Loading off the UI thread: one worker opens sources and loads frames, another computes
//! their consistency figures and tracks a scene's general objects, a third rebuilds a generated
//! keyframe's LiDAR rays to explain the clicked voxel (`lidar_worker`), and all post the results
//! back (`messages`); the UI polls them every frame, so it stays responsive while a frame loads.
//! Once the UI has put a frame on screen it asks the worker to prefetch the frames before and
//! after it, so that stepping through a scene does not wait for the disk, and the prefetch never
//! competes with the UI for the cores while the frame switch itself builds and uploads the display (on 2 cores that doubled a 0.1 m Waymo frame switch).
//! A prefetched frame whose label file was written since it was read is read again.

use std::collections::VecDeque;
use std::sync::Arc;
use std::sync::mpsc::{Receiver, Sender, channel};

use super::lidar_worker::lidar_worker;
use super::messages::{Reply, Request};
use occ3d_core::inspect::tracks::SceneObjects;
use occ3d_core::inspect::{LoadedFrame, Source};

/// The workers and their channels.
pub struct Loader {
    frames: Sender<Request>,
    figures: Sender<Request>,
    lidar: Sender<Request>,
    replies: Receiver<Reply>,
    /// Frame requests sent and not yet answered.
    pub pending: usize,
}

impl Loader {
    /// Starts the workers (one for sources and frames, one for the consistency figures, so that
    /// a figure being computed never delays a frame); `wake` is called after each reply.
    pub fn start(wake: impl Fn() + Send + Sync + 'static) -> Loader {
        let wake = Arc::new(wake);
        let (outbox, replies) = channel::<Reply>();
        let (frames, frame_inbox) = channel::<Request>();
        let (figures, figure_inbox) = channel::<Request>();
        let (lidar, lidar_inbox) = channel::<Request>();
        let (out, w) = (outbox.clone(), wake.clone());
        spawn("occ3d-loader", move || frame_worker(frame_inbox, out, w));
        let (out, w) = (outbox.clone(), wake.clone());
        spawn("occ3d-lidar", move || lidar_worker(lidar_inbox, out, w));
        spawn("occ3d-figures", move || {
            for request in figure_inbox {
                for reply in handle(request, &mut Prefetch::default()) {
                    if outbox.send(reply).is_err() {
                        return;
                    }
                    wake();
                }
            }
        });
        Loader {
            frames,
            figures,
            lidar,
            replies,
            pending: 0,
        }
    }

    /// Queues `request`.
    pub fn send(&mut self, request: Request) {
        match request {
            Request::Consistency(..) | Request::Objects(..) => {
                let _ = self.figures.send(request);
            }
            Request::Prefetch(..) | Request::Forget => {
                let _ = self.frames.send(request);
            }
            Request::Lidar(..) => {
                let _ = self.lidar.send(request);
            }
            _ => {
                if self.frames.send(request).is_ok() {
                    self.pending += 1;
                }
            }
        }
    }

    /// The replies that arrived.
    pub fn poll(&mut self) -> Vec<Reply> {
        self.poll_within(std::time::Duration::ZERO)
    }

    /// The replies that arrived, waiting up to `wait` for the first when none has.
    pub fn poll_within(&mut self, wait: std::time::Duration) -> Vec<Reply> {
        let first = match wait.is_zero() {
            true => None,
            false => self.replies.recv_timeout(wait).ok(),
        };
        let replies: Vec<Reply> = first.into_iter().chain(self.replies.try_iter()).collect();
        let finished = replies
            .iter()
            .filter(|r| matches!(r, Reply::Frame(_) | Reply::Failed(_)))
            .count();
        self.pending = self.pending.saturating_sub(finished);
        replies
    }
}

fn spawn(name: &str, f: impl FnOnce() + Send + 'static) {
    std::thread::Builder::new()
        .name(name.into())
        .spawn(f)
        .expect("spawn a loader thread");
}

/// Answers requests in order; on a prefetch request, loads the frames asked for ahead while no
/// other request waits.
fn frame_worker(
    inbox: Receiver<Request>,
    outbox: Sender<Reply>,
    wake: Arc<dyn Fn() + Send + Sync>,
) {
    let mut cache = Prefetch::default();
    let mut queue: VecDeque<Request> = VecDeque::new();
    loop {
        let request = match queue.pop_front() {
            Some(r) => r,
            None => match inbox.recv() {
                Ok(r) => r,
                Err(_) => return,
            },
        };
        if let Request::Prefetch(source, ahead) = request {
            for i in ahead {
                queue.extend(inbox.try_iter());
                if queue.is_empty() && i < source.frames.len() {
                    cache.fill(&source, i);
                }
            }
            continue;
        }
        for reply in handle(request, &mut cache) {
            if let Reply::Opened(s) = &reply {
                cache.source(s);
            }
            if outbox.send(reply).is_err() {
                return;
            }
            wake();
        }
    }
}

/// Frames loaded ahead of time, for one source (the one held, compared by allocation: holding
/// it keeps another source from reusing its address), each with the stamp its label file had
/// when it was read.
#[derive(Default)]
struct Prefetch {
    current: Option<Arc<Source>>,
    frames: Vec<(LoadedFrame, Option<Stamp>)>,
}

/// A file's modification time and length.
type Stamp = (std::time::SystemTime, u64);

fn stamp(path: &std::path::Path) -> Option<Stamp> {
    let m = std::fs::metadata(path).ok()?;
    Some((m.modified().ok()?, m.len()))
}

impl Prefetch {
    fn holds(&self, source: &Arc<Source>) -> bool {
        self.current
            .as_ref()
            .is_some_and(|c| Arc::ptr_eq(c, source))
    }

    /// Switches to `source`, dropping frames of another one.
    fn source(&mut self, source: &Arc<Source>) {
        if !self.holds(source) {
            self.current = Some(source.clone());
            self.frames.clear();
        }
    }

    fn fill(&mut self, source: &Arc<Source>, index: usize) {
        self.source(source);
        if self.frames.iter().any(|(f, _)| f.index == index) {
            return;
        }
        // Stamped before reading, so that a save during the read makes the copy stale.
        let before = source.frames.get(index).and_then(|f| stamp(&f.label));
        if let Ok(frame) = source.load(index) {
            self.frames.push((frame, before));
            if self.frames.len() > 4 {
                self.frames.remove(0);
            }
        }
    }

    /// Frame `index` as prefetched, unless its label file was written since it was read (a save
    /// of this window, a scene edit, another program): then it is read again.
    fn take(&mut self, source: &Arc<Source>, index: usize) -> Option<LoadedFrame> {
        if !self.holds(source) {
            return None;
        }
        let at = self.frames.iter().position(|(f, _)| f.index == index)?;
        let (frame, read) = self.frames.remove(at);
        let now = stamp(&frame.frame.label);
        (read.is_some() && read == now).then_some(frame)
    }
}

fn handle(request: Request, cache: &mut Prefetch) -> Vec<Reply> {
    let failed = |e: occ3d_core::error::Error| vec![Reply::Failed(e.to_string())];
    match request {
        Request::Prefetch(..) | Request::Lidar(..) => Vec::new(),
        Request::Forget => {
            cache.frames.clear();
            Vec::new()
        }
        Request::Open(path, index) => match Source::open(&path) {
            Ok(source) => {
                let source = Arc::new(source);
                let mut out = vec![Reply::Opened(source.clone())];
                out.extend(load(&source, index));
                out
            }
            Err(e) => failed(e),
        },
        Request::Predictions(source, dir, index) => {
            let mut with = (*source).clone();
            match with.open_predictions(&dir) {
                Ok(_) => {
                    let source = Arc::new(with);
                    let mut out = vec![Reply::Opened(source.clone())];
                    out.extend(load(&source, index));
                    out
                }
                Err(e) => failed(e),
            }
        }
        Request::Frame(source, index) => {
            cache.source(&source);
            let started = std::time::Instant::now();
            let (replies, how) = match cache.take(&source, index) {
                Some(frame) => (vec![Reply::Frame(Box::new(frame))], "prefetched"),
                None => (load(&source, index), "loaded"),
            };
            if std::env::var_os("OCC3D_STUDIO_TIMINGS").is_some() {
                let ms = started.elapsed().as_secs_f64() * 1e3;
                eprintln!("loader: frame {} {how} in {ms:.0} ms", index + 1);
            }
            replies
        }
        Request::Objects(source, scene) => match SceneObjects::of_scene(&source, &scene) {
            Ok(objects) => vec![Reply::Objects(scene, objects.map(Arc::new))],
            Err(e) => vec![Reply::ObjectsFailed(scene, e.to_string())],
        },
        Request::Consistency(source, index, frame, label) => {
            match source.consistency(&frame, &label) {
                Ok(c) => vec![Reply::Consistency(index, c)],
                Err(e) => vec![Reply::ConsistencyFailed(index, e.to_string())],
            }
        }
    }
}

fn load(source: &Source, index: usize) -> Vec<Reply> {
    match source.load(index.min(source.frames.len().saturating_sub(1))) {
        Ok(frame) => vec![Reply::Frame(Box::new(frame))],
        Err(e) => vec![Reply::Failed(e.to_string())],
    }
}
