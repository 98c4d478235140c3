//! The general path allocates nothing either, at the sizes real arms have and beyond (issue 14:
//! n = 6, 7 and 12; issue 26: the articulated-body algorithm, forced at 6 and 12 and by size at
//! 24, with a locked joint and the stick band): `state_derivative`, rigid forward dynamics, ABA,
//! RNEA, CRBA, RK4 steps and
//! `SimulatedArm::advance` on seeded random revolute chains (axes that are not z), both the `Dyn`
//! instance (`Model::new_general`) and the fixed-size ones `Model::new` runs at 6 and 7, watched by
//! dhat's counting allocator after one call of each has set its buffers up. Its own binary,
//! because the global allocator is per binary and dhat watches one profile at a time; without
//! the libtest harness (`harness = false` in Cargo.toml), because dhat counts every thread's
//! allocations and the harness's own thread allocates at a time of its choosing (it made the
//! count flaky).

mod common;

use common::chain::random_chain;
use ftarm_dynamics::{
    Data, DynamicsOptions, FaultEffects, FaultSet, ForwardAlgorithm, Model, Rk4, SimOptions,
    SimulatedArm, aba, crba, forward_dynamics, rnea, state_derivative,
};
use std::sync::Arc;

#[global_allocator]
static ALLOC: dhat::Alloc = dhat::Alloc;

fn main() {
    the_general_path_allocates_nothing_at_6_7_and_12_joints();
    println!("no_allocation_general: ok (n = 6, 7, 12 general; 6, 7 fixed; ABA at 6, 12, 24)");
}

fn the_general_path_allocates_nothing_at_6_7_and_12_joints() {
    use ForwardAlgorithm::{Aba, Auto};
    for (n, fixed, algorithm) in [
        (6usize, false, Auto),
        (7, false, Auto),
        (12, false, Auto),
        (6, true, Auto),
        (7, true, Auto),
        (6, true, Aba),
        (12, false, Aba),
        (24, false, Auto),
    ] {
        let robot = random_chain(n, 2026 + n as u64);
        let model = if fixed {
            Model::new(&robot).unwrap()
        } else {
            Model::new_general(&robot).unwrap()
        }
        .with_forward_algorithm(algorithm);
        assert_eq!(model.has_fast_path(), fixed);
        if n >= 24 {
            assert_eq!(model.forward_algorithm_name(), "aba");
        }
        // A locked joint: the Karnopp solve with a joint held, every call.
        let mut locked = FaultEffects::nominal(n);
        locked.locked[n / 2] = true;
        let mut data = Data::new(&model);
        let opts = DynamicsOptions::default();
        let effects = FaultEffects::nominal(n);
        let mut rk4 = Rk4::new(2 * n);
        let q0: Vec<f64> = (0..n).map(|j| 0.1 * j as f64 - 0.3).collect();
        let mut arm = SimulatedArm::new(
            Arc::new(model.clone()),
            &q0,
            &vec![0.0; n],
            FaultSet::new(),
            SimOptions::default(),
        )
        .unwrap();
        let mut x: Vec<f64> = (0..2 * n).map(|i| 0.05 * i as f64 - 0.2).collect();
        let v: Vec<f64> = (0..n).map(|j| (j as f64 - 2.0) * 0.5).collect();
        let tau: Vec<f64> = (0..n).map(|j| 0.3 * j as f64).collect();
        let mut xd = vec![0.0; 2 * n];
        let mut y = x.clone();
        // One call of each outside the watch.
        state_derivative(&model, &mut data, &opts, &x, &v, &effects, &mut xd).unwrap();
        state_derivative(&model, &mut data, &opts, &x, &v, &locked, &mut xd).unwrap();
        forward_dynamics(&model, &mut data, &x[..n], &x[n..], &tau).unwrap();
        aba(&model, &mut data, &x[..n], &x[n..], &tau).unwrap();
        arm.advance(&v, 1e-3).unwrap();

        let profiler = dhat::Profiler::builder().testing().build();
        let before = dhat::HeapStats::get();
        for k in 0..500 {
            // Moving joints, and one inside the stick band every other call.
            x[n + 1] = if k % 2 == 0 { 0.004 } else { 0.4 };
            state_derivative(&model, &mut data, &opts, &x, &v, &effects, &mut xd).unwrap();
            state_derivative(&model, &mut data, &opts, &x, &v, &locked, &mut xd).unwrap();
            forward_dynamics(&model, &mut data, &x[..n], &x[n..], &tau).unwrap();
            aba(&model, &mut data, &x[..n], &x[n..], &tau).unwrap();
            rnea(&model, &mut data, &x[..n], &x[n..], &tau);
            crba(&model, &mut data, &x[..n]);
            y.copy_from_slice(&x);
            let mut rhs = |_t: f64, x: &[f64], xd: &mut [f64]| {
                state_derivative(&model, &mut data, &opts, x, &v, &effects, xd)
            };
            rk4.step(&mut rhs, 0.0, &mut y, 5e-4).unwrap();
            arm.advance(&v, 1e-3).unwrap();
        }
        let after = dhat::HeapStats::get();
        drop(profiler);
        assert_eq!(
            after.total_blocks - before.total_blocks,
            0,
            "heap blocks allocated at n = {n} ({}, {})",
            model.instance_name(),
            model.forward_algorithm_name()
        );
    }
}
