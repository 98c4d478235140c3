//! How the dynamics hot paths scale with the number of joints: seeded random revolute chains
//! at n = 5, 6, 7, 12 and 24 (general placements, axes that are not z, full inertia tensors, DC
//! motors with gears and friction), on the general path.
//!
//! `cargo bench -p ftarm-dynamics --bench scaling -- --warm-up-time 1 --measurement-time 3`
//!
//! Issue 14's targets compare state_derivative with Pinocchio's `aba` on the same chains:
//! ≤ 0.5× at n = 6 and 7, ≤ 0.7× at n = 12, ≤ 1.0× at n = 24 (docs/dynamics.md § Speed).

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use ftarm_dynamics::{
    Data, DynamicsOptions, FaultEffects, Model, crba, forward_dynamics, rnea, state_derivative,
};
use ftarm_kinematics::Robot;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

const SIZES: [usize; 5] = [5, 6, 7, 12, 24];

/// A seeded random revolute chain of `n` joints, as a robot file. Links of 0.05–0.3 m, masses
/// 0.5–3 kg, inertias of a box about its centre of mass (so they satisfy the triangle
/// inequality), axes drawn on the sphere.
fn chain(n: usize, seed: u64) -> Robot {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut joints = Vec::with_capacity(n);
    for _ in 0..n {
        let mut r = |lo: f64, hi: f64| rng.random_range(lo..hi);
        let xyz = [r(-0.1, 0.3), r(-0.1, 0.1), r(0.0, 0.2)];
        let rpy = [r(-90.0, 90.0), r(-90.0, 90.0), r(-90.0, 90.0)];
        let axis = [r(-1.0, 1.0), r(-1.0, 1.0), r(0.2, 1.0)];
        let m = r(0.5, 3.0);
        let (a, b, c) = (r(0.03, 0.3), r(0.03, 0.1), r(0.03, 0.1));
        let box_i = |u: f64, v: f64| m * (u * u + v * v) / 12.0;
        let com = [r(0.0, 0.15), r(-0.02, 0.02), r(-0.02, 0.02)];
        joints.push(format!(
            r#"{{"placement": {{"general": {{"xyz": {xyz:?}, "rpy_deg": {rpy:?}, "axis": {axis:?}}}}},
  "limits_deg": [-170, 170],
  "link": {{"mass": {m}, "com": {com:?}, "inertia": [[{ixx}, 0, 0], [0, {iyy}, 0], [0, 0, {izz}]]}},
  "actuator": {{"rotor_inertia": 1e-5, "gear_ratio": 100, "viscous": 1e-4, "coulomb": 1e-3,
    "torque_constant": 0.05, "amplifier_gain": 1.0, "brake": false, "voltage_limit": 10,
    "encoder_counts": 4096}}}}"#,
            ixx = box_i(b, c),
            iyy = box_i(a, c),
            izz = box_i(a, b),
        ));
    }
    let text = format!(
        r#"{{"name": "random{n}", "gravity": [0, 0, -9.81], "joints": [{}]}}"#,
        joints.join(",\n")
    );
    Robot::from_json_str(&text).expect("a valid random chain")
}

/// 64 seeded states of a moving arm: θ within ±2 rad, 0.05 ≤ |θ̇| ≤ 1 rad/s, ±8 V, ±5 N·m.
fn states(n: usize) -> Vec<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let mut rng = ChaCha8Rng::seed_from_u64(n as u64);
    (0..64)
        .map(|_| {
            let x = (0..2 * n)
                .map(|i| {
                    if i < n {
                        rng.random_range(-2.0..2.0)
                    } else {
                        let s: f64 = rng.random_range(0.05..1.0);
                        if rng.random_bool(0.5) { s } else { -s }
                    }
                })
                .collect();
            let v = (0..n).map(|_| rng.random_range(-8.0..8.0)).collect();
            let tau = (0..n).map(|_| rng.random_range(-5.0..5.0)).collect();
            (x, v, tau)
        })
        .collect()
}

fn benches(c: &mut Criterion) {
    let opts = DynamicsOptions::default();
    let mut group = c.benchmark_group("scaling");
    for n in SIZES {
        let model = Model::new_general(&chain(n, 2026 + n as u64)).expect("a model");
        let mut data = Data::new(&model);
        let st = states(n);
        let effects = FaultEffects::nominal(n);
        let mut xd = vec![0.0; 2 * n];
        let mut k = 0usize;
        group.bench_function(BenchmarkId::new("state_derivative", n), |b| {
            b.iter(|| {
                let (x, v, _) = &st[k % st.len()];
                k += 1;
                state_derivative(&model, &mut data, &opts, black_box(x), v, &effects, &mut xd)
                    .unwrap();
                black_box(xd[n])
            })
        });
        group.bench_function(BenchmarkId::new("forward_dynamics", n), |b| {
            b.iter(|| {
                let (x, _, tau) = &st[k % st.len()];
                k += 1;
                black_box(
                    forward_dynamics(&model, &mut data, black_box(&x[..n]), &x[n..], tau).unwrap()
                        [0],
                )
            })
        });
        group.bench_function(BenchmarkId::new("rnea", n), |b| {
            b.iter(|| {
                let (x, _, tau) = &st[k % st.len()];
                k += 1;
                black_box(rnea(&model, &mut data, black_box(&x[..n]), &x[n..], tau)[0])
            })
        });
        group.bench_function(BenchmarkId::new("crba", n), |b| {
            b.iter(|| {
                let (x, _, _) = &st[k % st.len()];
                k += 1;
                black_box(crba(&model, &mut data, black_box(&x[..n]))[(0, 0)])
            })
        });
    }
    group.finish();
}

criterion_group!(g, benches);
criterion_main!(g);
