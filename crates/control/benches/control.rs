//! One controller + observer tick of the digital implementation (1 ms), on the reference arm at
//! the paper's operating point: observer correction, v = v_e − K·x̂, saturation, prediction.
//! Also, for scale, one closed-loop tick with the simulated arm (RK4 over 1 ms), and the design.
//!
//! `cargo bench -p ftarm-control --bench control -- --warm-up-time 1 --measurement-time 3`

use criterion::{Criterion, criterion_group, criterion_main};
use ftarm_control::{
    Arm, ClosedLoop, Controller, DesignOptions, Implementation, IntegralChoice, IntegralOptions,
    LoopOptions, design, operating_point,
};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

fn arm() -> Arm {
    Arm::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/sirts.json"
    ))
    .unwrap()
}

fn bench(c: &mut Criterion) {
    let arm = arm();
    let op = operating_point::from_joints(&arm, &ftarm_paper::q_e()).unwrap();
    let d = design(&arm, &op, &DesignOptions::default()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    // Measurements within a degree of θe, cycled through.
    let ys: Vec<Vec<f64>> = (0..1024)
        .map(|_| {
            op.q_e
                .iter()
                .map(|q| q + rng.random_range(-0.017..0.017))
                .collect()
        })
        .collect();

    let mut ctl = Controller::new(d.clone(), Implementation::Discrete, &ys[0]).unwrap();
    let mut k = 0;
    c.bench_function("controller_observer_tick", |b| {
        b.iter(|| {
            k = (k + 1) & 1023;
            black_box(ctl.update(black_box(&ys[k]))[0])
        })
    });

    let di = design(
        &arm,
        &op,
        &DesignOptions {
            integral: IntegralChoice::On(IntegralOptions::default()),
            ..DesignOptions::default()
        },
    )
    .unwrap();
    let mut ctl_i = Controller::new(di, Implementation::Discrete, &ys[0]).unwrap();
    c.bench_function("controller_observer_tick_integral", |b| {
        b.iter(|| {
            k = (k + 1) & 1023;
            black_box(ctl_i.update(black_box(&ys[k]))[0])
        })
    });

    let mut cl = ClosedLoop::new(
        d,
        arm.model().clone(),
        op.q_e.as_slice(),
        &LoopOptions::default(),
    )
    .unwrap();
    c.bench_function("closed_loop_tick_with_simulated_arm", |b| {
        b.iter(|| black_box(cl.tick().unwrap().v_command[1]))
    });

    c.bench_function("design_at_operating_point", |b| {
        b.iter(|| {
            black_box(
                design(&arm, black_box(&op), &DesignOptions::default())
                    .unwrap()
                    .k()[(0, 0)],
            )
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
