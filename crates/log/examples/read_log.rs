//! Reads a log and prints its shape and first and last samples.
//!
//! `cargo run -p ftarm-log --example read_log -- rtde fixtures/logs/ur_rtde_recording.csv`

use std::path::Path;
use std::process::ExitCode;

use ftarm_log::rtde::{RtdeInput, read_rtde};
use ftarm_log::{Budget, LogError, Table};

fn read(format: &str, path: &Path) -> Result<Table, LogError> {
    match format {
        "rtde" => read_rtde(path, RtdeInput::None, Budget::default()),
        "rtde-moment" => read_rtde(path, RtdeInput::TargetMoment, Budget::default()),
        _ => Err(LogError::BadMap {
            file: path.to_path_buf(),
            detail: format!("unknown format {format:?} (rtde, rtde-moment)"),
        }),
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [format, path] = args.as_slice() else {
        eprintln!("usage: read_log rtde FILE");
        return ExitCode::from(2);
    };
    match read(format, Path::new(path)) {
        Ok(t) => {
            println!(
                "{} samples, {} joints: {}",
                t.len(),
                t.n(),
                t.joints().join(", ")
            );
            println!(
                "time {} .. {} s, repeats dropped {}",
                t.time()[0],
                t.time()[t.len() - 1],
                t.repeats_dropped()
            );
            println!("input: {:?}", t.input_kind().map(|k| k.unit()));
            for k in [0, t.len() - 1] {
                println!("t = {} s  q = {:?}", t.time()[k], t.q(k));
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("{e}");
            ExitCode::from(2)
        }
    }
}
