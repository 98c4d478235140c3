//! One residual + decision tick of the monitor (fault-torque observer, 10 decision channels,
//! persistence, isolator bookkeeping), the observer step alone, and one 1 ms tick of the
//! monitored closed loop as a campaign runs it (simulated arm with stick–slip friction and
//! quantised encoders, controller, linear observer, monitor), at rest at θe.

use criterion::{Criterion, criterion_group, criterion_main};
use ftarm_control::{Arm, DesignOptions, design, operating_point};
use ftarm_dynamics::Model;
use ftarm_fdi::{
    FaultObserver, LoopOptions, Monitor, MonitorOptions, MonitoredLoop, NoiseOptions,
    ObserverOptions,
};
use ftarm_kinematics::Robot;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::sync::Arc;

/// Measured positions and commanded voltages of one sample.
type Input = ([f64; 5], [f64; 5]);

fn setup() -> (Model, [f64; 5], Vec<Input>) {
    let robot = Robot::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/sirts.json"
    ))
    .unwrap();
    let model = Model::new(&robot).unwrap();
    let q_e = [60.0f64, -4.0, 45.0, -31.0, 0.0].map(|d| d.to_radians());
    // Seeded measurements around θe (±2 encoder counts) and voltages around v_e (±0.1 V).
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let res = model.encoder_resolution().clone();
    let inputs = (0..1024)
        .map(|_| {
            let y = std::array::from_fn(|j| q_e[j] + res[j] * rng.random_range(-2.0..2.0));
            let v = std::array::from_fn(|_| rng.random_range(-0.1..0.1) + 0.5);
            (y, v)
        })
        .collect();
    (model, q_e, inputs)
}

fn bench(c: &mut Criterion) {
    let (model, q_e, inputs) = setup();
    let noise = NoiseOptions::default();
    let opts = MonitorOptions::for_model(&model, &noise).unwrap();
    let mut mon = Monitor::new(&model, 1e-3, &noise, &opts).unwrap();
    mon.reset(&q_e, &[0.0; 5]).unwrap();
    let mut k = 0usize;
    let mut t = 0.0;
    c.bench_function("monitor_tick", |b| {
        b.iter(|| {
            let (y, v) = &inputs[k % inputs.len()];
            k += 1;
            t += 1e-3;
            black_box(mon.step(t, black_box(y), black_box(v), 0.0).unwrap());
        })
    });
    let mut obs = FaultObserver::new(&model, 1e-3, ObserverOptions::default()).unwrap();
    obs.reset(&q_e, &[0.0; 5]).unwrap();
    let inputs_sv = &inputs;
    let mut k = 0usize;
    c.bench_function("fault_observer_step", |b| {
        b.iter(|| {
            let (y, v) = &inputs_sv[k % inputs_sv.len()];
            k += 1;
            black_box(obs.step(black_box(y), black_box(v)).unwrap().tau_f[0]);
        })
    });
}

/// The campaign's loop (`CampaignSetup`'s): the paper arm's design at θe, the default
/// simulation options, quantised encoders, the model-based monitor; started at rest at θe, where
/// a campaign run spends most of its ticks (the settling move takes 0.1–0.3 s of 1.2 s).
fn bench_loop(c: &mut Criterion) {
    let robot = Robot::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/sirts.json"
    ))
    .unwrap();
    let arm = Arm::new(robot).unwrap();
    let q_e = [60.0f64, -4.0, 45.0, -31.0, 0.0].map(|d| d.to_radians());
    let op = operating_point::from_joints(&arm, &q_e).unwrap();
    let d = Arc::new(design(&arm, &op, &DesignOptions::default()).unwrap());
    let noise = NoiseOptions::default();
    let monitor = MonitorOptions::for_model(arm.model(), &noise).unwrap();
    let opts = LoopOptions {
        noise,
        ..LoopOptions::default()
    };
    let mut ml = MonitoredLoop::new(d, arm.model().clone(), &q_e, &opts, &monitor).unwrap();
    c.bench_function("monitored_loop_tick", |b| {
        b.iter(|| black_box(ml.tick().unwrap().v_command[0]))
    });
}

criterion_group!(benches, bench, bench_loop);
criterion_main!(benches);
