//! Any text as a quality suite file, and any bytes as a suite scene's `record.json` and as a run's
//! `suite.json`: each must give a value or a one-line error, never a panic. A suite that parses
//! names every scene once and selects without panicking; a record that reads makes a report, or
//! a refusal, and the report renders.
#![no_main]

use libfuzzer_sys::fuzz_target;
use occ3d_core::quality::suite::record::SceneResult;
use occ3d_core::quality::suite::report::SuiteReport;
use occ3d_core::quality::suite::run::SuiteRun;
use occ3d_core::quality::suite::spec::{Split, SuiteSpec};

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data)
        && let Ok(spec) = SuiteSpec::parse("fuzz.toml", text)
    {
        let scenes = spec.scenes();
        let mut names: Vec<&str> = scenes.iter().map(|s| s.name.as_str()).collect();
        names.sort_unstable();
        assert!(names.windows(2).all(|w| w[0] != w[1]), "{names:?}");
        for split in [None, Some(Split::Tune), Some(Split::Test)] {
            let _ = spec.select(split, &[]);
            let _ = spec.select(split, &[scenes[0].name.clone()]);
        }
    }
    let dir = std::env::temp_dir().join(format!("occ3d-fuzz-suite-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let record = dir.join("record.json");
    std::fs::write(&record, data).unwrap();
    if let Ok(Some(result)) = SceneResult::read(&record)
        && let Ok(report) = SuiteReport::of(&[result.clone(), result])
    {
        let _ = report.markdown();
    }
    let description = dir.join("suite.json");
    std::fs::write(&description, data).unwrap();
    let _ = SuiteRun::read(&description);
});
