//! FMEA files (CSV): a typed error or an analysis; never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = ftarm_fmea::Analysis::from_csv_str(text);
    }
});
