//! A campaign's runs file (what `--resume` reads): a typed error or the complete records; never
//! a panic. Written to a scratch file because the reader works on paths.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let path = std::env::temp_dir().join(format!("ftarm-fuzz-runs-{}.jsonl", std::process::id()));
    if std::fs::write(&path, data).is_ok() {
        let _ = ftarm_fdi::runner::read_runs(&path);
    }
});
