//! Any text as a pipeline configuration, in JSON and in TOML; whatever parses must validate or
//! be refused, and a valid one must round-trip through JSON.
#![no_main]

use libfuzzer_sys::fuzz_target;
use occ3d_core::pipeline::config::PipelineConfig;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    for name in ["fuzz.json", "fuzz.toml"] {
        if let Ok(config) = PipelineConfig::parse(std::path::Path::new(name), text) {
            let json = serde_json::to_string(&config).expect("a parsed config serialises");
            let back = PipelineConfig::parse(std::path::Path::new("back.json"), &json);
            assert!(back.is_ok(), "{json}");
        }
    }
});
