//! Per-stage wall-clock timings, summed over the keyframes that ran them (keyframes may run in
//! parallel, so the sums can exceed the elapsed time). Printed by `generate --timings`.

use std::sync::Mutex;
use std::time::Instant;

/// Accumulated seconds and call counts per stage name, in first-use order.
#[derive(Debug, Default)]
pub struct Timings {
    entries: Mutex<Vec<(String, f64, usize)>>,
}

impl Timings {
    /// Runs `f`, adding its elapsed time to `stage`.
    pub fn time<T>(&self, stage: &str, f: impl FnOnce() -> T) -> T {
        let start = Instant::now();
        let out = f();
        self.add(stage, start.elapsed().as_secs_f64());
        out
    }

    fn add(&self, stage: &str, secs: f64) {
        let mut e = self.entries.lock().unwrap_or_else(|p| p.into_inner());
        match e.iter_mut().find(|(n, _, _)| n == stage) {
            Some(entry) => {
                entry.1 += secs;
                entry.2 += 1;
            }
            None => e.push((stage.to_string(), secs, 1)),
        }
    }

    /// `(stage, total seconds, calls)`, sorted by stage name (names start with the stage number).
    pub fn entries(&self) -> Vec<(String, f64, usize)> {
        let mut e = self
            .entries
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .clone();
        e.sort_by(|a, b| a.0.cmp(&b.0));
        e
    }
}
