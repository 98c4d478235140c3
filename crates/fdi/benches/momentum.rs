//! One per-sample step of the momentum monitor (observer: p, Cᵀθ̇, g in one O(n) pass,
//! friction, the exact first-order update, the encoder channel; 2n fixed-threshold channels
//! with persistence) on the Panda (n = 7) and the UR5 (n = 6), over 1024 seeded samples.
//! Target ≤ 1 µs at n = 7 (issue 21). Also the momentum terms alone.

use criterion::{Criterion, criterion_group, criterion_main};
use ftarm_dynamics::{JointFriction, Model, MomentumTerms, TorqueModel, momentum_terms};
use ftarm_fdi::{InputLevel, MomentumMonitor, MomentumObserver, MomentumOptions};
use ftarm_kinematics::Robot;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::sync::Arc;

type Sample = (Vec<f64>, Vec<f64>, Vec<f64>);

fn setup(file: &str) -> (Arc<Model>, MomentumMonitor, Vec<Sample>) {
    let path = format!(
        "{}/../../fixtures/robots/{file}",
        env!("CARGO_MANIFEST_DIR")
    );
    let model = Arc::new(Model::new(&Robot::from_file(path).unwrap()).unwrap());
    let n = model.dof();
    let mut side = TorqueModel::rigid(n).with_armature(&vec![0.05; n]);
    for j in 0..n {
        let f = JointFriction {
            viscous: 0.1,
            sigmoid: Some([0.5, 5.0, 0.04]),
            ..Default::default()
        };
        side = side.with_friction(j, f);
    }
    let opts = MomentumOptions::uniform(n, 50.0);
    let obs = MomentumObserver::new(model.clone(), side, InputLevel::Torque, &opts).unwrap();
    let mut h = vec![1e3; n];
    h.extend(vec![1e3; n]);
    let mon = MomentumMonitor::new(obs, &h, 3).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let samples = (0..1024)
        .map(|_| {
            let q = (0..n).map(|_| rng.random_range(-2.0..2.0)).collect();
            let qd = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
            let tau = (0..n).map(|_| rng.random_range(-20.0..20.0)).collect();
            (q, qd, tau)
        })
        .collect();
    (model, mon, samples)
}

fn bench(c: &mut Criterion) {
    for (name, file) in [("panda", "panda.json"), ("ur5", "ur5.json")] {
        let (model, mut mon, samples) = setup(file);
        let mut k = 0usize;
        c.bench_function(&format!("momentum_monitor_step_{name}"), |b| {
            b.iter(|| {
                let (q, qd, tau) = &samples[k % samples.len()];
                k += 1;
                black_box(mon.step(k as f64 * 1e-3, q, qd, tau).unwrap());
            })
        });
        let mut terms = MomentumTerms::new(&model);
        let arm = vec![0.05; model.dof()];
        c.bench_function(&format!("momentum_terms_{name}"), |b| {
            b.iter(|| {
                let (q, qd, _) = &samples[k % samples.len()];
                k += 1;
                black_box(momentum_terms(&model, &mut terms, q, qd, &arm).p[0]);
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
