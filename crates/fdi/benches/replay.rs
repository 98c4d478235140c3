//! Replaying a 1-hour log at 1 kHz (3.6 M samples, n = 6) through the momentum monitor, the
//! read included: the CSV is parsed one row at a time ([`ftarm_log::columns::CsvSamples`]) and
//! streamed through [`ftarm_fdi::replay_samples`], so memory stays bounded (one sample and the
//! alarms). Target ≤ 5 s on one core (issue 21). The log is minted at bench time into
//! CARGO_TARGET_TMPDIR (about 0.7 GB, removed afterwards) by benches/common/replay_log.rs.
//!
//! `cargo bench -p ftarm-fdi --bench replay` (one iteration takes seconds: 10 samples).

#[path = "common/replay_log.rs"]
mod replay_log;

use criterion::{Criterion, criterion_group, criterion_main};
use ftarm_dynamics::TorqueModel;
use ftarm_fdi::{InputLevel, MomentumMonitor, MomentumObserver, MomentumOptions, replay_samples};
use ftarm_log::columns::{ColumnMap, CsvSamples};
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

const HOUR_SAMPLES: usize = 3_600_000;

fn bench(c: &mut Criterion) {
    let model = replay_log::ur5();
    let n = model.dof();
    let path = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("replay_1h_ur5.csv");
    replay_log::write_log(&model, &path, HOUR_SAMPLES).expect("mint the 1-hour log");
    let map = ColumnMap::parse(&path, &replay_log::column_map(&model)).unwrap();
    let opts = MomentumOptions::uniform(n, 50.0);
    let obs = MomentumObserver::new(
        model.clone(),
        TorqueModel::rigid(n),
        InputLevel::Torque,
        &opts,
    )
    .unwrap();
    let mut h = vec![1.0; n];
    h.extend(vec![1e-3; n]);
    let mut mon = MomentumMonitor::new(obs, &h, 3).unwrap();
    let mut g = c.benchmark_group("replay");
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(60));
    g.bench_function("replay_1h_1khz_ur5_csv_streamed", |b| {
        b.iter(|| {
            let mut src = CsvSamples::open(&path, &map).unwrap();
            let s = replay_samples(&mut src, &mut mon, &mut |_| {}).unwrap();
            assert_eq!((s.samples, s.alarms.len()), (HOUR_SAMPLES, 0));
            black_box(s.peak_torque_ratio[0])
        })
    });
    g.finish();
    let _ = std::fs::remove_file(&path);
}

criterion_group!(benches, bench);
criterion_main!(benches);
