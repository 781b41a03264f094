//! What `generate` shows while it runs: a progress bar per scene on a terminal, or with `--json`
//! one JSON object per line on stdout (for a scheduler's log: shard, scene start, each keyframe,
//! scene end, summary), and the final summary either way.

use std::collections::HashMap;
use std::sync::Mutex;

use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use serde_json::json;

use occ3d_core::batch::generate::{RunEvent, Totals};

/// Bars or JSON lines.
pub enum Reporter {
    Bars {
        multi: MultiProgress,
        style: ProgressStyle,
        /// Each scene's bar, by scene.
        bars: Mutex<HashMap<String, ProgressBar>>,
    },
    Json,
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
            bars: Mutex::new(HashMap::new()),
        }
    }

    /// Shows one event of the run.
    pub fn on(&self, event: &RunEvent<'_>) {
        let Reporter::Bars { multi, style, bars } = self else {
            match event {
                RunEvent::Warning { warning: note } | RunEvent::Note { note, .. } => {
                    eprintln!("warning: {note}")
                }
                _ => println!("{}", serde_json::to_string(event).expect("serialisable")),
            }
            return;
        };
        let mut bars = bars.lock().expect("no panic while locked");
        match *event {
            RunEvent::Shard {
                ref shard,
                source,
                ref scenes,
                of,
            } => eprintln!(
                "shard {shard} (from {source}): {} of {of} scenes",
                scenes.len()
            ),
            RunEvent::Reading { scene } => {
                let bar = multi.add(ProgressBar::new(0));
                bar.set_style(style.clone());
                bar.set_prefix(scene.to_string());
                bar.set_message("reading inputs");
                bars.insert(scene.to_string(), bar);
            }
            RunEvent::Scene {
                scene,
                status: "started",
                keyframes,
                ..
            } => {
                if let Some(bar) = bars.get(scene) {
                    bar.set_length(keyframes as u64);
                    bar.set_message("");
                }
            }
            RunEvent::Scene {
                scene,
                status,
                keyframes,
                seconds,
                ..
            } => {
                if let Some(bar) = bars.remove(scene) {
                    if status == "unchanged, kept" {
                        bar.set_length(keyframes as u64);
                        bar.set_position(keyframes as u64);
                    }
                    bar.finish_with_message(format!("{status} in {:.1} s", seconds.unwrap_or(0.0)));
                }
            }
            RunEvent::Keyframe { scene, .. } => {
                if let Some(bar) = bars.get(scene) {
                    bar.inc(1);
                }
            }
            RunEvent::Warning { warning: note } | RunEvent::Note { note, .. } => {
                multi.suspend(|| eprintln!("warning: {note}"))
            }
        }
    }

    /// The final summary.
    pub fn summary(&self, t: &Totals, seconds: f64, merged: Option<&str>) {
        match self {
            Reporter::Json => println!(
                "{}",
                json!({
                    "event": "summary",
                    "scenes_generated": t.scenes_generated,
                    "scenes_skipped": t.scenes_skipped,
                    "scenes_failed": t.scenes_failed,
                    "keyframes_written": t.keyframes_written,
                    "keyframes_kept": t.keyframes_kept,
                    "failures": t.failures,
                    "seconds": seconds,
                    "seconds_per_keyframe": t.seconds_per_keyframe(),
                    "merged": merged,
                })
            ),
            Reporter::Bars { .. } => {
                let pace = if t.keyframes_written > 0 {
                    format!(" ({:.2} s per keyframe)", t.seconds_per_keyframe())
                } else {
                    String::new()
                };
                println!(
                    "{} scenes generated, {} unchanged and kept, {} failed; {} keyframes \
                     written{pace}, {} kept, {} failures; {seconds:.2} s in all",
                    t.scenes_generated,
                    t.scenes_skipped,
                    t.scenes_failed,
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
