//! The quality suite's scene list: a TOML file of conditions, each a `synth` command line and
//! the seeds it is generated with, split into **tune** seeds (defaults may be chosen on them)
//! and **test** seeds (only reported). A street seen in tuning under one condition is a street
//! seen, so no seed may be both a tune and a test seed, whatever the conditions.
//!
//! ```toml
//! [[condition]]
//! name = "pose-noise"
//! synth = "--seconds 2 --lidar-hz 10 --pose-noise-m 0.1 --pose-noise-deg 0.3"
//! tune = [104]
//! test = [204, 214]
//! ```

use std::collections::BTreeMap;
use std::fmt;

use crate::error::{Error, Result};

/// Which side of the split a scene is on.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Split {
    /// Defaults may be chosen on these scenes.
    Tune,
    /// Reported only.
    Test,
}

impl fmt::Display for Split {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Split::Tune => "tune",
            Split::Test => "test",
        })
    }
}

/// One condition as the file gives it.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Condition {
    /// A short name (letters, digits, `-`), used in scene names and tables.
    pub name: String,
    /// The `occ3d-studio synth` options of its scenes, without `--seed` and `--out`.
    pub synth: String,
    /// Seeds of its tune scenes.
    #[serde(default)]
    pub tune: Vec<u64>,
    /// Seeds of its test scenes.
    #[serde(default)]
    pub test: Vec<u64>,
}

/// The whole file.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuiteSpec {
    /// The conditions, in the order the report lists them.
    pub condition: Vec<Condition>,
}

/// One scene of the suite.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct SuiteScene {
    /// `<condition>-<seed>`.
    pub name: String,
    /// Its condition's name.
    pub condition: String,
    /// Its side of the split.
    pub split: Split,
    /// Its street's seed.
    pub seed: u64,
    /// The `synth` options that make it, `--seed` included, `--out` left to the runner.
    pub synth_args: Vec<String>,
}

impl SuiteSpec {
    /// Parses and checks a suite file's text; `name` names it in errors.
    pub fn parse(name: &str, text: &str) -> Result<SuiteSpec> {
        let spec: SuiteSpec = toml::from_str(text)
            .map_err(|e| Error::bad_file(name, format!("not a quality suite: {}", e.message())))?;
        spec.validate().map_err(|m| Error::bad_file(name, m))?;
        Ok(spec)
    }

    fn validate(&self) -> std::result::Result<(), String> {
        if self.condition.is_empty() {
            return Err("no [[condition]]".into());
        }
        let mut splits: BTreeMap<u64, (Split, &str)> = BTreeMap::new();
        for (i, c) in self.condition.iter().enumerate() {
            let good_name = !c.name.is_empty()
                && c.name
                    .chars()
                    .all(|ch| ch.is_ascii_alphanumeric() || ch == '-');
            if !good_name {
                return Err(format!(
                    "condition {:?}: a name is letters, digits and '-'",
                    c.name
                ));
            }
            if self.condition[..i].iter().any(|o| o.name == c.name) {
                return Err(format!("condition {}: named twice", c.name));
            }
            if c.tune.is_empty() && c.test.is_empty() {
                return Err(format!("condition {}: no tune or test seeds", c.name));
            }
            if let Some(flag) = c.synth.split_whitespace().find(|w| {
                ["--seed", "--out", "--scenes"].contains(&w.split('=').next().unwrap_or(w))
            }) {
                return Err(format!(
                    "condition {}: synth sets {flag}; the suite sets the seed and the folder, one scene each",
                    c.name
                ));
            }
            for (split, seeds) in [(Split::Tune, &c.tune), (Split::Test, &c.test)] {
                for (j, &seed) in seeds.iter().enumerate() {
                    if seeds[..j].contains(&seed) {
                        return Err(format!("condition {}: seed {seed} listed twice", c.name));
                    }
                    match splits.get(&seed) {
                        Some(&(other, by)) if other != split => {
                            return Err(format!(
                                "seed {seed} is a {split} seed of {} and a {other} seed of {by}: a \
                                 street tuned on is not unseen under another condition",
                                c.name
                            ));
                        }
                        _ => {
                            splits.insert(seed, (split, &c.name));
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// Every scene, condition by condition, tune seeds before test seeds.
    pub fn scenes(&self) -> Vec<SuiteScene> {
        let mut out = Vec::new();
        for c in &self.condition {
            for (split, seeds) in [(Split::Tune, &c.tune), (Split::Test, &c.test)] {
                for &seed in seeds {
                    let mut synth_args = vec!["--seed".to_string(), seed.to_string()];
                    synth_args.extend(c.synth.split_whitespace().map(str::to_string));
                    out.push(SuiteScene {
                        name: format!("{}-{seed}", c.name),
                        condition: c.name.clone(),
                        split,
                        seed,
                        synth_args,
                    });
                }
            }
        }
        out
    }

    /// The scenes a run takes: those of `split` (every one when `None`), and of those only the
    /// ones named in `names` when it is not empty; an unknown name is an error.
    pub fn select(&self, split: Option<Split>, names: &[String]) -> Result<Vec<SuiteScene>> {
        let all = self.scenes();
        if let Some(unknown) = names.iter().find(|n| !all.iter().any(|s| &s.name == *n)) {
            return Err(Error::Invalid(format!(
                "--scenes {unknown}: not a scene of the suite (its scenes are named \
                 <condition>-<seed>, e.g. {})",
                all[0].name
            )));
        }
        let chosen: Vec<SuiteScene> = all
            .into_iter()
            .filter(|s| split.is_none_or(|sp| s.split == sp))
            .filter(|s| names.is_empty() || names.contains(&s.name))
            .collect();
        if chosen.is_empty() {
            return Err(Error::Invalid(
                "no scene of the suite is of that split and among those names".into(),
            ));
        }
        Ok(chosen)
    }
}
