//! What `generate` shows while it runs: a progress bar per scene on a terminal, or with `--json`
//! one JSON object per line on stdout (for a scheduler's log: shard, scene start, each keyframe,
//! scene end, summary), and the final summary either way.

use std::sync::atomic::{AtomicUsize, Ordering};

use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use serde_json::{Value, json};

use occ3d_core::batch::run::{Progress, SceneOutcome};

/// The run's totals, for the summary.
#[derive(Default)]
pub struct Totals {
    pub generated: usize,
    pub skipped: usize,
    pub failed_scenes: usize,
    pub keyframes_written: usize,
    pub keyframes_kept: usize,
    pub failures: usize,
    pub generating_seconds: f64,
}

impl Totals {
    /// Adds a scene's outcome.
    pub fn add(&mut self, o: &SceneOutcome) {
        let written = o.record.keyframes.len();
        if o.skipped {
            self.skipped += 1;
            self.keyframes_kept += written;
            return;
        }
        if written == 0 && !o.record.failures.is_empty() {
            self.failed_scenes += 1;
        } else {
            self.generated += 1;
        }
        self.keyframes_written += written;
        self.failures += o.record.failures.len();
        self.generating_seconds += o.seconds;
    }

    fn seconds_per_keyframe(&self) -> f64 {
        self.generating_seconds / self.keyframes_written.max(1) as f64
    }
}

/// Bars or JSON lines.
pub enum Reporter {
    Bars {
        multi: MultiProgress,
        style: ProgressStyle,
    },
    Json,
}

/// One scene's live progress.
pub struct SceneProgress<'a> {
    reporter: &'a Reporter,
    scene: String,
    bar: Option<ProgressBar>,
    total: AtomicUsize,
    done: AtomicUsize,
}

impl Reporter {
    pub fn new(json: bool) -> Reporter {
        if json {
            return Reporter::Json;
        }
        let style =
            ProgressStyle::with_template("{prefix:>12} {bar:30} {pos}/{len} keyframes {msg}")
                .expect("template");
        Reporter::Bars {
            multi: MultiProgress::new(),
            style,
        }
    }

    fn line(&self, value: Value) {
        if matches!(self, Reporter::Json) {
            println!("{value}");
        }
    }

    /// Which scenes this task takes.
    pub fn shard(&self, shard: &str, source: &str, scenes: &[&String], of: usize) {
        match self {
            Reporter::Json => {
                self.line(json!({"event": "shard", "shard": shard, "source": source, "scenes": scenes, "of": of}))
            }
            Reporter::Bars { .. } => eprintln!(
                "shard {shard} (from {source}): {} of {of} scenes",
                scenes.len()
            ),
        }
    }

    /// Starts reporting scene `scene`.
    pub fn scene(&self, scene: &str) -> SceneProgress<'_> {
        let bar = match self {
            Reporter::Bars { multi, style } => {
                let bar = multi.add(ProgressBar::new(0));
                bar.set_style(style.clone());
                bar.set_prefix(scene.to_string());
                bar.set_message("reading inputs");
                Some(bar)
            }
            Reporter::Json => None,
        };
        SceneProgress {
            reporter: self,
            scene: scene.to_string(),
            bar,
            total: AtomicUsize::new(0),
            done: AtomicUsize::new(0),
        }
    }

    /// The final summary.
    pub fn summary(&self, t: &Totals, seconds: f64, merged: Option<&str>) {
        match self {
            Reporter::Json => self.line(json!({
                "event": "summary",
                "scenes_generated": t.generated,
                "scenes_skipped": t.skipped,
                "scenes_failed": t.failed_scenes,
                "keyframes_written": t.keyframes_written,
                "keyframes_kept": t.keyframes_kept,
                "failures": t.failures,
                "seconds": seconds,
                "seconds_per_keyframe": t.seconds_per_keyframe(),
                "merged": merged,
            })),
            Reporter::Bars { .. } => {
                let pace = if t.keyframes_written > 0 {
                    format!(" ({:.2} s per keyframe)", t.seconds_per_keyframe())
                } else {
                    String::new()
                };
                println!(
                    "{} scenes generated, {} unchanged and kept, {} failed; {} keyframes \
                     written{pace}, {} kept, {} failures; {seconds:.2} s in all",
                    t.generated,
                    t.skipped,
                    t.failed_scenes,
                    t.keyframes_written,
                    t.keyframes_kept,
                    t.failures,
                );
                if let Some(m) = merged {
                    println!("{m}");
                }
            }
        }
    }
}

impl SceneProgress<'_> {
    /// Reports a pipeline event of the scene.
    pub fn on(&self, p: Progress<'_>) {
        match p {
            Progress::Note(note) => match &self.bar {
                Some(bar) => bar.suspend(|| eprintln!("warning: {note}")),
                None => eprintln!("warning: {note}"),
            },
            Progress::Started { keyframes } => {
                self.total.store(keyframes, Ordering::Relaxed);
                if let Some(bar) = &self.bar {
                    bar.set_length(keyframes as u64);
                    bar.set_message("");
                }
                self.reporter.line(json!({"event": "scene", "scene": self.scene, "status": "started", "keyframes": keyframes}));
            }
            Progress::Keyframe { token, ok } => {
                let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
                if let Some(bar) = &self.bar {
                    bar.inc(1);
                }
                self.reporter.line(json!({"event": "keyframe", "scene": self.scene, "token": token, "ok": ok, "done": done, "total": self.total.load(Ordering::Relaxed)}));
            }
        }
    }

    /// Reports the scene's end.
    pub fn finish(self, o: &SceneOutcome) {
        let status = match (o.skipped, o.record.failures.is_empty()) {
            (true, _) => "unchanged, kept",
            (false, true) => "generated",
            (false, false) if o.record.keyframes.is_empty() => "failed",
            (false, false) => "failed in part",
        };
        if let Some(bar) = &self.bar {
            if o.skipped {
                bar.set_length(o.record.keyframes.len() as u64);
                bar.set_position(o.record.keyframes.len() as u64);
            }
            bar.finish_with_message(format!("{status} in {:.1} s", o.seconds));
        }
        self.reporter.line(json!({
            "event": "scene",
            "scene": self.scene,
            "status": status,
            "keyframes": o.record.keyframes.len(),
            "failures": o.record.failures.len(),
            "seconds": o.seconds,
        }));
    }
}
