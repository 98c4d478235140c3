//! The hot path allocates nothing (issue: "no heap allocation on that path"): dhat's counting
//! allocator (its testing mode) watches `state_derivative`, RK4 steps and
//! `SimulatedArm::advance` after their buffers are set up. Its own binary, because the global
//! allocator is per binary; without the libtest harness (`harness = false` in Cargo.toml),
//! because dhat counts every thread and the harness's own thread allocates when it likes.

mod common;

use common::*;
use ftarm_dynamics::{
    Data, DynamicsOptions, FaultEffects, FaultSet, Rk4, SimOptions, SimulatedArm, state_derivative,
};
use std::sync::Arc;

#[global_allocator]
static ALLOC: dhat::Alloc = dhat::Alloc;

const N: usize = 5;

fn main() {
    the_dynamics_step_allocates_nothing();
    println!("no_allocation: ok");
}

fn the_dynamics_step_allocates_nothing() {
    let model = model();
    let mut data = Data::new(&model);
    let opts = DynamicsOptions::default();
    let effects = FaultEffects::nominal(N);
    let mut rk4 = Rk4::new(2 * N);
    let shared = Arc::new(model.clone());
    let mut arm = SimulatedArm::new(
        shared,
        &[0.3, -0.2, 0.5, -0.4, 0.1],
        &[0.0; N],
        FaultSet::new(),
        SimOptions::default(),
    )
    .unwrap();
    let mut xd = [0.0; 2 * N];
    // A first call of each, outside the watch: nothing lazily allocated is left to count.
    let mut x = [0.3, -0.2, 0.5, -0.4, 0.1, 0.5, -0.3, 0.2, 0.004, -1.0];
    let v = [1.0, 2.0, -1.0, 0.5, 0.0];
    state_derivative(&model, &mut data, &opts, &x, &v, &effects, &mut xd).unwrap();
    arm.advance(&v, 1e-3).unwrap();

    let _profiler = dhat::Profiler::builder().testing().build();
    let before = dhat::HeapStats::get();
    for k in 0..2000 {
        // Moving joints and one inside the stick band (x[8] = 0.004 rad/s), both paths.
        x[8] = if k % 2 == 0 { 0.004 } else { 0.4 };
        state_derivative(&model, &mut data, &opts, &x, &v, &effects, &mut xd).unwrap();
        let mut y = x;
        let mut rhs = |_t: f64, x: &[f64], xd: &mut [f64]| {
            state_derivative(&model, &mut data, &opts, x, &v, &effects, xd)
        };
        rk4.step(&mut rhs, 0.0, &mut y, 5e-4).unwrap();
        arm.advance(&v, 1e-3).unwrap();
    }
    let after = dhat::HeapStats::get();
    assert_eq!(
        after.total_blocks - before.total_blocks,
        0,
        "heap blocks allocated on the hot path"
    );
}
