//! One task's share of a generation run: `--shard I/N`, or the index and count a scheduler's
//! array job gives its tasks (Slurm's `SLURM_ARRAY_TASK_*`, a Kubernetes Indexed Job's
//! `JOB_COMPLETION_INDEX` with `OCC3D_SHARD_COUNT`). Scenes are dealt round-robin in the run's
//! scene order, so every task computes the same split on its own and neighbouring scenes (often
//! the same location and length) spread over the tasks.

use crate::error::{Error, Result};

/// Task `index` of `count` (0-based).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// The whole run in one task.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Parses `I/N` with `0 <= I < N`.
    pub fn parse(text: &str) -> Result<Shard> {
        let bad = || Error::Invalid(format!("--shard {text}: expected I/N with 0 <= I < N"));
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let index = i.trim().parse().map_err(|_| bad())?;
        let count = n.trim().parse().map_err(|_| bad())?;
        Shard::new(index, count).ok_or_else(bad)
    }

    fn new(index: usize, count: usize) -> Option<Shard> {
        (index < count).then_some(Shard { index, count })
    }

    /// This task's shard: `--shard`'s text when given, else the scheduler's (through `var`, the
    /// environment in production), else the whole run; with where it came from.
    pub fn of_task(
        flag: Option<&str>,
        var: impl Fn(&str) -> Option<String>,
    ) -> Result<(Shard, &'static str)> {
        if let Some(text) = flag {
            return Ok((Shard::parse(text)?, "--shard"));
        }
        Ok(Shard::from_env(var)?.unwrap_or((Shard::WHOLE, "no shard given")))
    }

    /// The shard a scheduler gave this process, read through `var` (the environment in
    /// production), with the name of its source; `None` outside an array job.
    pub fn from_env(var: impl Fn(&str) -> Option<String>) -> Result<Option<(Shard, &'static str)>> {
        let num = |name: &str| -> Result<Option<usize>> {
            var(name)
                .map(|v| {
                    v.trim().parse::<usize>().map_err(|_| {
                        Error::Invalid(format!("{name}={v}: not a non-negative integer"))
                    })
                })
                .transpose()
        };
        if let Some(id) = num("SLURM_ARRAY_TASK_ID")? {
            let count = num("SLURM_ARRAY_TASK_COUNT")?.ok_or_else(|| {
                Error::Invalid(
                    "SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not".into(),
                )
            })?;
            let min = num("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let step = num("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1).max(1);
            let offset = id.checked_sub(min).filter(|o| o % step == 0);
            return offset
                .and_then(|o| Shard::new(o / step, count))
                .map(|s| Some((s, "SLURM_ARRAY_TASK_ID")))
                .ok_or_else(|| {
                    Error::Invalid(format!(
                        "SLURM_ARRAY_TASK_ID {id} is not task k of an evenly spaced array of \
                         {count} tasks from {min} by {step}: submit with --array=0-{} or pass \
                         --shard I/N",
                        count.saturating_sub(1)
                    ))
                });
        }
        if let Some(index) = num("JOB_COMPLETION_INDEX")? {
            let count = num("OCC3D_SHARD_COUNT")?.ok_or_else(|| {
                Error::Invalid(
                    "JOB_COMPLETION_INDEX is set but OCC3D_SHARD_COUNT is not: set it to the \
                     Job's completions"
                        .into(),
                )
            })?;
            return Shard::new(index, count)
                .map(|s| Some((s, "JOB_COMPLETION_INDEX")))
                .ok_or_else(|| {
                    Error::Invalid(format!(
                        "JOB_COMPLETION_INDEX {index} is not below OCC3D_SHARD_COUNT {count}"
                    ))
                });
        }
        Ok(None)
    }

    /// The items of `plan` this shard takes: those at positions `index`, `index + count`, ...
    pub fn take<'a, T>(&self, plan: &'a [T]) -> Vec<&'a T> {
        plan.iter().skip(self.index).step_by(self.count).collect()
    }

    /// Whether this is the whole run.
    pub fn is_whole(&self) -> bool {
        self.count == 1
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(pairs: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |k| {
            pairs
                .iter()
                .find(|(n, _)| *n == k)
                .map(|(_, v)| v.to_string())
        }
    }

    #[test]
    fn parses_i_of_n_and_refuses_the_rest() {
        assert_eq!(Shard::parse("2/3").unwrap(), Shard { index: 2, count: 3 });
        for bad in ["3/3", "1", "a/2", "0/0", "-1/2", "1/2/3"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn every_scene_goes_to_exactly_one_shard() {
        let plan: Vec<usize> = (0..11).collect();
        let mut seen = Vec::new();
        for index in 0..4 {
            seen.extend(Shard { index, count: 4 }.take(&plan).into_iter().copied());
        }
        seen.sort();
        assert_eq!(seen, plan);
        assert_eq!(Shard { index: 1, count: 4 }.take(&plan), [&1, &5, &9]);
    }

    #[test]
    fn slurm_arrays_are_read_relative_to_their_first_task() {
        let s = Shard::from_env(env(&[
            ("SLURM_ARRAY_TASK_ID", "7"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
            ("SLURM_ARRAY_TASK_MIN", "5"),
        ]));
        assert_eq!(
            s.unwrap(),
            Some((Shard { index: 2, count: 3 }, "SLURM_ARRAY_TASK_ID"))
        );
        let stepped = Shard::from_env(env(&[
            ("SLURM_ARRAY_TASK_ID", "4"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
            ("SLURM_ARRAY_TASK_STEP", "2"),
        ]));
        assert_eq!(stepped.unwrap().unwrap().0, Shard { index: 2, count: 3 });
        let beyond = Shard::from_env(env(&[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ]));
        assert!(beyond.is_err());
        assert!(Shard::from_env(env(&[("SLURM_ARRAY_TASK_ID", "0")])).is_err());
    }

    #[test]
    fn kubernetes_indexed_jobs_need_the_shard_count() {
        let k = Shard::from_env(env(&[
            ("JOB_COMPLETION_INDEX", "1"),
            ("OCC3D_SHARD_COUNT", "4"),
        ]));
        assert_eq!(
            k.unwrap(),
            Some((Shard { index: 1, count: 4 }, "JOB_COMPLETION_INDEX"))
        );
        assert!(Shard::from_env(env(&[("JOB_COMPLETION_INDEX", "1")])).is_err());
        assert_eq!(Shard::from_env(env(&[])).unwrap(), None);
    }
}
