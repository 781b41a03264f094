//! `occ3d-studio merge`: write a release root's index from the scene records its shards left.

use std::path::PathBuf;

use occ3d_core::batch::merge::merge;
use occ3d_core::batch::scene_record::Failure;
use occ3d_core::error::{Error, Result};
use occ3d_core::quality::suite::report::SuiteReport;
use occ3d_core::quality::suite::run::RunLayout;
use occ3d_core::release::layout::ReleaseLayout;

/// Merge the shards of a generation run: write `annotations.json` and `generation.json` of the
/// release root from the scene records under `scenes/` that every `generate --shard` task wrote.
/// Refuses records made by another run (configuration, scene list, dataroot) and a run with
/// scenes not yet generated, naming them.
///
/// Given the folder of a sharded `quality` run (it holds `suite.json`), writes the suite's report
/// from the scene records instead.
#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// The release root every shard wrote into (`generate --out`), or a `quality --out` folder.
    pub out: PathBuf,
}

pub fn run(args: MergeArgs) -> Result<()> {
    if RunLayout(&args.out).description().is_file() {
        return print_suite_report(&args.out);
    }
    let m = merge(&args.out)?;
    println!(
        "merged {} scenes, {} keyframes into {}",
        m.scenes,
        m.keyframes,
        ReleaseLayout::of(&args.out).annotations().display()
    );
    report_failures(&m.failures, m.keyframes)
}

/// Merges a `quality` run folder's scene records into its report, prints it and says where it
/// was written.
pub fn print_suite_report(out: &std::path::Path) -> Result<()> {
    let report = SuiteReport::merge(out)?;
    print!("{}", report.markdown());
    eprintln!("wrote {}", RunLayout(out).report("md").display());
    Ok(())
}

/// Prints each failure and fails when there are any; `written` keyframes did not fail.
pub fn report_failures(failures: &[Failure], written: usize) -> Result<()> {
    if failures.is_empty() {
        return Ok(());
    }
    for f in failures {
        eprintln!("failed: {f}");
    }
    let keyframes = failures.iter().filter(|f| f.keyframe.is_some()).count();
    let scenes = failures.len() - keyframes;
    let mut parts = Vec::new();
    if keyframes > 0 {
        parts.push(format!(
            "{keyframes} of {} keyframes failed",
            keyframes + written
        ));
    }
    if scenes > 0 {
        parts.push(format!("{scenes} scenes could not be read or prepared"));
    }
    Err(Error::Invalid(format!(
        "{} (see above); the others were written",
        parts.join(", ")
    )))
}
