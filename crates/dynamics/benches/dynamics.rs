//! Criterion benches of the dynamics hot paths on the reference arm (fixtures/sirts.json).
//!
//! `cargo bench -p ftarm-dynamics --bench dynamics -- --warm-up-time 1 --measurement-time 3`
//!
//! On a shared machine, run it with a high scheduling priority (`nice -n -20 cargo bench …`),
//! or the wall clock counts the time other processes hold the core.
//!
//! Targets (issue 3; Pinocchio 4.1 anchors on this arm: rnea ≈ 575 ns, crba ≈ 250 ns,
//! aba ≈ 1.2 µs): state_derivative ≤ 600 ns, H + C·θ̇ + g ≤ 600 ns, one RK4 step ≤ 2.5 µs.

use criterion::{Criterion, criterion_group, criterion_main};
use ftarm_dynamics::{
    Data, DynamicsOptions, FaultEffects, FaultSet, FixedData, Model, Rk4, SimOptions, SimulatedArm,
    crba, nonlinear_effects, rnea, state_derivative,
};
use ftarm_kinematics::Robot;
use nalgebra::SVector;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

const N: usize = 5;

fn models() -> (Model, Model) {
    let robot = Robot::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/sirts.json"
    ))
    .expect("reference robot");
    (
        Model::new(&robot).unwrap(),
        Model::new_general(&robot).unwrap(),
    )
}

/// 64 seeded random states of a moving arm (θ ∈ [−π, π], 0.05 ≤ |θ̇| ≤ 2 rad/s, so that no
/// joint is inside the stick–slip band of 0.01 rad/s) and voltages (±8 V).
fn states() -> Vec<([f64; 2 * N], [f64; N])> {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    (0..64)
        .map(|_| {
            let mut x = [0.0; 2 * N];
            for (i, v) in x.iter_mut().enumerate() {
                *v = if i < N {
                    rng.random_range(-std::f64::consts::PI..std::f64::consts::PI)
                } else {
                    let speed: f64 = rng.random_range(0.05..2.0);
                    if rng.random_bool(0.5) { speed } else { -speed }
                };
            }
            let v = std::array::from_fn(|_| rng.random_range(-8.0..8.0));
            (x, v)
        })
        .collect()
}

fn benches(c: &mut Criterion) {
    let (model, general) = models();
    let fixed = model.fixed5().expect("5 joints about z").clone();
    let st = states();
    let opts = DynamicsOptions::default();
    let effects = FaultEffects::nominal(N);

    let mut data = Data::new(&model);
    let mut xd = [0.0; 2 * N];
    let mut k = 0;
    // The same states with joint 3 almost still (inside the band): the Karnopp stick test
    // and the reduced solve of the stick–slip path.
    let sticky: Vec<_> = st
        .iter()
        .map(|(x, v)| {
            let mut x = *x;
            x[N + 2] = 1e-3;
            (x, *v)
        })
        .collect();
    for (name, set) in [
        ("state_derivative (full actuator model, faults off)", &st),
        ("state_derivative (joint 3 inside the stick band)", &sticky),
    ] {
        c.bench_function(name, |b| {
            b.iter(|| {
                let (x, v) = &set[k % set.len()];
                k += 1;
                state_derivative(
                    &model,
                    &mut data,
                    &opts,
                    black_box(x),
                    black_box(v),
                    &effects,
                    &mut xd,
                )
                .unwrap();
                black_box(xd[N])
            })
        });
    }

    let mut fd = FixedData::<N>::default();
    c.bench_function("H + C·qd + g (fixed, FixedModel::terms)", |b| {
        b.iter(|| {
            let (x, _) = &st[k % st.len()];
            k += 1;
            let q = SVector::<f64, N>::from_column_slice(&x[..N]);
            let qd = SVector::<f64, N>::from_column_slice(&x[N..]);
            black_box(fixed.terms(&mut fd, black_box(&q), black_box(&qd)))
        })
    });

    let mut dg = Data::new(&general);
    c.bench_function("H + C·qd + g (general n)", |b| {
        b.iter(|| {
            let (x, _) = &st[k % st.len()];
            k += 1;
            crba(&general, &mut dg, black_box(&x[..N]));
            black_box(
                nonlinear_effects(&general, &mut dg, black_box(&x[..N]), black_box(&x[N..]))[0],
            )
        })
    });

    c.bench_function("rnea (fixed)", |b| {
        b.iter(|| {
            let (x, v) = &st[k % st.len()];
            k += 1;
            let q = SVector::<f64, N>::from_column_slice(&x[..N]);
            let qd = SVector::<f64, N>::from_column_slice(&x[N..]);
            let qdd = SVector::<f64, N>::from_column_slice(v);
            black_box(fixed.rnea(&mut fd, black_box(&q), black_box(&qd), black_box(&qdd)))
        })
    });

    c.bench_function("rnea (general n)", |b| {
        b.iter(|| {
            let (x, v) = &st[k % st.len()];
            k += 1;
            black_box(
                rnea(
                    &general,
                    &mut dg,
                    black_box(&x[..N]),
                    black_box(&x[N..]),
                    black_box(v),
                )[0],
            )
        })
    });

    c.bench_function("crba (fixed)", |b| {
        b.iter(|| {
            let (x, _) = &st[k % st.len()];
            k += 1;
            let q = SVector::<f64, N>::from_column_slice(&x[..N]);
            black_box(fixed.crba(&mut fd, black_box(&q)))
        })
    });

    c.bench_function("crba (general n)", |b| {
        b.iter(|| {
            let (x, _) = &st[k % st.len()];
            k += 1;
            black_box(crba(&general, &mut dg, black_box(&x[..N]))[(0, 0)])
        })
    });

    c.bench_function(
        "forward dynamics, rigid (fixed, CRBA + RNEA + Cholesky)",
        |b| {
            b.iter(|| {
                let (x, v) = &st[k % st.len()];
                k += 1;
                let q = SVector::<f64, N>::from_column_slice(&x[..N]);
                let qd = SVector::<f64, N>::from_column_slice(&x[N..]);
                let tau = SVector::<f64, N>::from_column_slice(v);
                black_box(
                    fixed
                        .forward_dynamics(&mut fd, black_box(&q), black_box(&qd), black_box(&tau))
                        .unwrap(),
                )
            })
        },
    );

    let mut rk4 = Rk4::new(2 * N);
    c.bench_function("one RK4 step (h = 0.5 ms, full model)", |b| {
        b.iter(|| {
            k += 1;
            let (mut x, v) = st[k % st.len()];
            let mut rhs = |_t: f64, x: &[f64], xd: &mut [f64]| {
                state_derivative(&model, &mut data, &opts, x, &v, &effects, xd)
            };
            rk4.step(&mut rhs, 0.0, &mut x, 5e-4).unwrap();
            black_box(x[0])
        })
    });

    let mut group = c.benchmark_group("simulation");
    group.sample_size(10);
    let shared = std::sync::Arc::new(model.clone());
    group.bench_function("5 s at 1 kHz, 0 V free fall (RK4 0.5 ms substeps)", |b| {
        b.iter(|| {
            let mut arm = SimulatedArm::new(
                shared.clone(),
                &[0.0; N],
                &[0.0; N],
                FaultSet::new(),
                SimOptions::default(),
            )
            .unwrap();
            for _ in 0..5000 {
                arm.advance(&[0.0; N], 1e-3).unwrap();
            }
            black_box(arm.q()[1])
        })
    });
    group.finish();
}

criterion_group!(g, benches);
criterion_main!(g);
