//! The stacked inverse dynamics against a loop of single calls, on one thread: `rnea_rows`
//! over T = 1024 seeded states of the Panda (fixtures/robots/panda.json, the fixed-size
//! `Const<7>` instance) against `rnea` called once per state, the same states. Criterion's
//! throughput gives the time per state. What Python's stacked `ftarm.rnea` runs per chunk
//! (docs/python.md § Speed).
//!
//! `cargo bench -p ftarm-dynamics --bench stacked -- --warm-up-time 1 --measurement-time 3`

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ftarm_dynamics::{Data, Model, rnea, rnea_rows};
use ftarm_kinematics::Robot;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

const T: usize = 1024;

fn benches(c: &mut Criterion) {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/robots/panda.json"
    );
    let model = Model::new(&Robot::from_file(path).expect("the Panda")).expect("its model");
    let n = model.dof();
    let mut rng = ChaCha8Rng::seed_from_u64(2009);
    let mut draw = |a: f64| {
        (0..T * n)
            .map(|_| rng.random_range(-a..a))
            .collect::<Vec<_>>()
    };
    let (q, qd, qdd) = (draw(2.5), draw(2.0), draw(10.0));
    let mut data = Data::new(&model);
    let mut tau = vec![0.0; T * n];
    let mut g = c.benchmark_group("stacked");
    g.throughput(Throughput::Elements(T as u64));
    g.bench_function("rnea, one call per state", |b| {
        b.iter(|| {
            for k in 0..T {
                let r = k * n..(k + 1) * n;
                let t = rnea(
                    &model,
                    &mut data,
                    &q[r.clone()],
                    &qd[r.clone()],
                    &qdd[r.clone()],
                );
                tau[r].copy_from_slice(t.as_slice());
            }
            black_box(&tau);
        })
    });
    g.bench_function("rnea_rows", |b| {
        b.iter(|| {
            rnea_rows(&model, &mut data, black_box(&q), &qd, &qdd, &mut tau);
            black_box(&tau);
        })
    });
    g.finish();
}

criterion_group!(g, benches);
criterion_main!(g);
