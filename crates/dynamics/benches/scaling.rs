//! How the dynamics hot paths scale with the number of joints: seeded random revolute chains
//! at n = 5, 6, 7, 12 and 24 (general placements, axes that are not z, full inertia tensors, DC
//! motors with gears and friction), on the instance `Model::new` picks (fixed-size `Const<N>` at
//! 5, 6, 7; `Dyn` at 12, 24), and on the `Dyn` instance at 6 and 7 too (`…-dyn` ids), so that the
//! gain of the fixed-size instances is on record.
//!
//! `cargo bench -p ftarm-dynamics --bench scaling -- --warm-up-time 1 --measurement-time 3`
//!
//! Issue 26's targets compare state_derivative with Pinocchio's `aba` on the same chains, in the
//! release binary (`bench/pinocchio/compare.sh`): ≤ 0.3× at n = 6 and 7, ≤ 0.5× at n = 12,
//! ≤ 0.7× at n = 24 (docs/dynamics.md § Speed). `state_derivative` runs ABA from
//! `ABA_MIN_DOF` = 8 joints; `aba` is the rigid articulated-body algorithm, `forward_dynamics`
//! the rigid CRBA + LDLᵀ.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use ftarm_dynamics::{
    Data, DynamicsOptions, FaultEffects, Model, aba, crba, forward_dynamics, rnea, state_derivative,
};
#[path = "../tests/common/chain.rs"]
mod chain;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

const SIZES: [usize; 5] = [5, 6, 7, 12, 24];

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
    let runs = SIZES
        .iter()
        .map(|&n| (n, false))
        .chain([(6, true), (7, true)]);
    for (n, dyn_only) in runs {
        let robot = chain::random_chain(n, 2026 + n as u64);
        let model = if dyn_only {
            Model::new_general(&robot)
        } else {
            Model::new(&robot)
        }
        .expect("a model");
        let id = if dyn_only {
            format!("{n}-dyn")
        } else {
            n.to_string()
        };
        let mut data = Data::new(&model);
        let st = states(n);
        let effects = FaultEffects::nominal(n);
        let mut xd = vec![0.0; 2 * n];
        let mut k = 0usize;
        group.bench_function(BenchmarkId::new("state_derivative", &id), |b| {
            b.iter(|| {
                let (x, v, _) = &st[k % st.len()];
                k += 1;
                state_derivative(&model, &mut data, &opts, black_box(x), v, &effects, &mut xd)
                    .unwrap();
                black_box(xd[n])
            })
        });
        group.bench_function(BenchmarkId::new("forward_dynamics", &id), |b| {
            b.iter(|| {
                let (x, _, tau) = &st[k % st.len()];
                k += 1;
                black_box(
                    forward_dynamics(&model, &mut data, black_box(&x[..n]), &x[n..], tau).unwrap()
                        [0],
                )
            })
        });
        group.bench_function(BenchmarkId::new("aba", &id), |b| {
            b.iter(|| {
                let (x, _, tau) = &st[k % st.len()];
                k += 1;
                black_box(aba(&model, &mut data, black_box(&x[..n]), &x[n..], tau).unwrap()[0])
            })
        });
        group.bench_function(BenchmarkId::new("rnea", &id), |b| {
            b.iter(|| {
                let (x, _, tau) = &st[k % st.len()];
                k += 1;
                black_box(rnea(&model, &mut data, black_box(&x[..n]), &x[n..], tau)[0])
            })
        });
        group.bench_function(BenchmarkId::new("crba", &id), |b| {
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
