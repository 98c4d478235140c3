//! Identification from a 60-s, 1 kHz log of a 7-joint arm (issue 22's target: ≤ 1 s on one
//! core, filtering, regressor, QR and fit included): the Panda with Gaz et al.'s parameters,
//! a seeded 5-harmonic Fourier motion, torques from ftarm's RNEA, irregular sample times.
//!
//! Also the excitation design of `identify excite` (5 harmonics, ≤ 30 s).
//!
//! `cargo bench -p ftarm-ident --bench identify`

use criterion::{Criterion, criterion_group, criterion_main};
use ftarm_dynamics::{Data, Model, rnea};
use ftarm_ident::base::{self, BaseOptions};
use ftarm_ident::estimate::{Weighting, estimate};
use ftarm_ident::excitation::{self, Bounds, DesignOptions, FourierTrajectory};
use ftarm_ident::fit::{self, Log, Prepare};
use ftarm_ident::identify;
use ftarm_ident::{Columns, Regressor};
use ftarm_kinematics::Robot;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

struct Recorded {
    time: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    tau: Vec<f64>,
}

fn record(robot: &Robot, seconds: f64) -> Recorded {
    let n = robot.dof();
    let mut rng = ChaCha8Rng::seed_from_u64(60);
    let coef = |rng: &mut ChaCha8Rng| (0..5).map(|_| rng.random_range(-0.15..0.15)).collect();
    let traj = FourierTrajectory {
        period: 10.0,
        offset: robot
            .chain()
            .joints()
            .iter()
            .map(|j| j.limits.mid())
            .collect(),
        a: (0..n).map(|_| coef(&mut rng)).collect(),
        b: (0..n).map(|_| coef(&mut rng)).collect(),
    };
    let model = Model::new(robot).unwrap();
    let mut data = Data::new(&model);
    let mut r = Recorded {
        time: vec![],
        q: vec![],
        qd: vec![],
        tau: vec![],
    };
    let mut t = 0.0;
    while t < seconds {
        let (q, qd, qdd) = traj.at(t);
        r.tau.extend(rnea(&model, &mut data, &q, &qd, &qdd).iter());
        r.time.push(t);
        r.q.extend(q);
        r.qd.extend(qd);
        t += rng.random_range(0.0008..0.0012);
    }
    r
}

fn bench(c: &mut Criterion) {
    let robot = Robot::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/robots/panda_gaz2019.json"
    ))
    .unwrap();
    let rec = record(&robot, 60.0);
    let cols = Columns {
        armature: false,
        ..Columns::default()
    };
    let mut g = c.benchmark_group("identify");
    g.sample_size(10);
    g.bench_function("panda_60s_1kHz", |b| {
        b.iter(|| {
            let log = Log {
                n: 7,
                time: &rec.time,
                q: &rec.q,
                qd: Some(&rec.qd),
                qdd: None,
                tau: &rec.tau,
            };
            let samples = fit::prepare(&log, &Prepare::default()).unwrap();
            let reg = Regressor::new(&robot, cols);
            let base = base::base_parameters(&reg, &robot, &BaseOptions::default()).unwrap();
            let (w, tau) = fit::stack(&reg, &base, &samples).unwrap();
            black_box(estimate(&w, &tau, 7, Weighting::JointVariance, 1e-12).unwrap())
        })
    });
    g.bench_function("panda_60s_1kHz_consistent", |b| {
        b.iter(|| {
            let log = Log {
                n: 7,
                time: &rec.time,
                q: &rec.q,
                qd: Some(&rec.qd),
                qdd: None,
                tau: &rec.tau,
            };
            let samples = fit::prepare(&log, &Prepare::default()).unwrap();
            black_box(identify::identify(&robot, &samples, &identify::Options::default()).unwrap())
        })
    });
    g.finish();
}

/// `ftarm identify excite`'s design on the Panda: 5 harmonics over 10 s, the command's 300
/// candidates (issue 22's target: ≤ 30 s).
fn excite(c: &mut Criterion) {
    let robot = Robot::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/robots/panda_gaz2019.json"
    ))
    .unwrap();
    let reg = Regressor::new(
        &robot,
        Columns {
            offset: false,
            ..Columns::default()
        },
    );
    let b = base::base_parameters(&reg, &robot, &BaseOptions::default()).unwrap();
    let bounds = Bounds::uniform(&robot, 1.0, 3.0);
    let opts = DesignOptions {
        iterations: 300,
        ..DesignOptions::default()
    };
    let mut g = c.benchmark_group("excite");
    g.sample_size(10);
    g.bench_function("panda_5_harmonics_300_candidates", |bch| {
        bch.iter(|| black_box(excitation::design(&reg, &b, &bounds, &opts).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, bench, excite);
criterion_main!(benches);
