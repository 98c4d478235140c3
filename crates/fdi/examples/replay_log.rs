//! Mints a UR5 log of N samples at 1 kHz (`mint PATH N`) or replays one through the momentum
//! monitor, streamed (`replay PATH`), printing the samples, the alarms, the peaks and the
//! process's peak resident memory: the program to read the replay's per-sample cost with
//! callgrind (instructions of a replay of N₂ samples minus N₁, over N₂ − N₁), independent of
//! the machine's load, and to see that memory does not grow with the log.
//!
//! ```text
//! cargo build --profile bench -p ftarm-fdi --example replay_log
//! target/release/examples/replay_log mint /tmp/a.csv 20000
//! valgrind --tool=callgrind target/release/examples/replay_log replay /tmp/a.csv
//! target/release/examples/replay_log replay /tmp/a.csv --digest
//! ```
//!
//! `--digest` prints a hash of every sample's residuals and decision instead of the peaks:
//! the same hash from two builds means the same outputs bit for bit.

#[path = "../benches/common/replay_log.rs"]
mod replay_log;

use ftarm_dynamics::TorqueModel;
use ftarm_fdi::{InputLevel, MomentumMonitor, MomentumObserver, MomentumOptions, replay_samples};
use ftarm_log::columns::{ColumnMap, CsvSamples};
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let model = replay_log::ur5();
    let n = model.dof();
    match (args.get(1).map(String::as_str), args.get(2)) {
        (Some("mint"), Some(path)) => {
            let samples: usize = args.get(3).map_or(Ok(20_000), |s| s.parse())?;
            replay_log::write_log(&model, Path::new(path), samples)?;
            println!("{path}: {samples} samples");
        }
        (Some("replay"), Some(path)) => {
            let path = Path::new(path);
            let map = ColumnMap::parse(path, &replay_log::column_map(&model))?;
            let opts = MomentumOptions::uniform(n, 50.0);
            let obs =
                MomentumObserver::new(model, TorqueModel::rigid(n), InputLevel::Torque, &opts)?;
            let mut h = vec![1.0; n];
            h.extend(vec![1e-3; n]);
            let mut mon = MomentumMonitor::new(obs, &h, 3)?;
            let mut src = CsvSamples::open(path, &map)?;
            if args.get(3).map(String::as_str) == Some("--digest") {
                return digest(&mut src, &mut mon);
            }
            let s = replay_samples(&mut src, &mut mon, &mut |_| {})?;
            println!(
                "{} samples, {} alarms, peak |r|/h {:.3?}, peak resident memory {}",
                s.samples,
                s.alarms.len(),
                s.peak_torque_ratio,
                peak_rss()
            );
        }
        _ => return Err("usage: replay_log mint PATH N | replay PATH [--digest]".into()),
    }
    Ok(())
}

/// The replay with a digest of every sample's outputs (the bits of t, r, e and the decision,
/// FNV-1a): two builds that print the same digest gave the same residuals and alarms bit for
/// bit. Kept out of the plain `replay`, whose instructions are the ones counted.
fn digest(
    src: &mut CsvSamples<std::fs::File>,
    mon: &mut MomentumMonitor,
) -> Result<(), Box<dyn std::error::Error>> {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |x: u64| {
        for b in x.to_le_bytes() {
            h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    };
    let s = replay_samples(src, mon, &mut |x| {
        eat(x.t.to_bits());
        x.residual
            .iter()
            .chain(x.encoder)
            .for_each(|v| eat(v.to_bits()));
        eat(u64::from(x.decision.alarm_up) | (x.decision.raised_count as u64) << 1);
    })?;
    for a in &s.alarms {
        eat(a.time.to_bits());
        eat(a.joint as u64);
        eat(a.ratio.to_bits());
    }
    let peaks = s.peak_torque_ratio.iter().chain(&s.peak_encoder_ratio);
    peaks.for_each(|v| eat(v.to_bits()));
    println!(
        "{} samples, {} alarms, digest {h:016x}",
        s.samples,
        s.alarms.len()
    );
    Ok(())
}

/// VmHWM of /proc/self/status (Linux), or "unknown".
fn peak_rss() -> String {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM"))
                .map(|l| l[6..].trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into())
}
