//! Timing helpers of the benchmarks: medians and minima of repeated runs, variants interleaved
//! round by round so the machine's drift falls on all alike, runs in a pool of a set size, and
//! the peak resident memory.

use std::time::Instant;

pub fn median_ms(runs: usize, mut f: impl FnMut()) -> (f64, f64) {
    let mut t: Vec<f64> = (0..runs)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    t.sort_by(f64::total_cmp);
    (t[t.len() / 2], t[0])
}

/// Medians and minima of `variants`, run in turn round after round so that the machine's drift
/// falls on all of them alike.
pub fn interleaved_ms(runs: usize, variants: &mut [&mut dyn FnMut()]) -> Vec<(f64, f64)> {
    let mut times = vec![Vec::with_capacity(runs); variants.len()];
    for _ in 0..runs {
        for (v, f) in variants.iter_mut().enumerate() {
            let s = Instant::now();
            f();
            times[v].push(s.elapsed().as_secs_f64() * 1e3);
        }
    }
    times
        .into_iter()
        .map(|mut t| {
            t.sort_by(f64::total_cmp);
            (t[t.len() / 2], t[0])
        })
        .collect()
}

/// Runs `f` in a pool of `threads` threads.
pub fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool")
        .install(f)
}

/// Prints one variant's medians against the reference run in the same invocation.
pub fn report_variants(what: &str, runs: usize, variants: &[(&str, (f64, f64))]) {
    let reference = variants[0].1.0;
    for (name, (med, min)) in variants {
        println!(
            "{what} {name}: median {med:.1} ms (min {min:.1}, {runs} runs), {:.2}x the reference",
            reference / med
        );
    }
}

/// Peak resident memory of this process so far, MB (Linux `VmHWM`).
pub fn peak_rss_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}
