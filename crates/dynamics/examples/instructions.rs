//! A fixed workload for instruction counts (valgrind's callgrind), which a shared, loaded
//! machine does not distort as it does wall clocks: `CALLS` calls of `state_derivative` (or of
//! the rigid forward dynamics) on the scaling bench's seeded random chain of `N` joints (seed
//! 2026 + N), on one forward-dynamics algorithm, cycling through 64 seeded moving states, or
//! the same states with one joint inside the stick band. This is how the crossover
//! `ABA_MIN_DOF` was chosen (docs/dynamics.md, "ABA or CRBA"):
//!
//! ```text
//! cargo build --release -p ftarm-dynamics --example instructions
//! valgrind --tool=callgrind --callgrind-out-file=/dev/null --toggle-collect='*workload*' \
//!     target/release/examples/instructions N {aba|crba} {moving|band|rigid} CALLS
//! ```
//!
//! callgrind prints the instructions of `workload` alone ("Collected"); divide by CALLS.

#[path = "../tests/common/chain.rs"]
mod chain;

use ftarm_dynamics::{
    Data, DynamicsOptions, FaultEffects, ForwardAlgorithm, Model, aba, forward_dynamics,
    state_derivative,
};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = || -> ! {
        eprintln!("error: usage: instructions N {{aba|crba}} {{moving|band|rigid}} CALLS");
        std::process::exit(2);
    };
    if args.len() != 4 {
        usage();
    }
    let n: usize = args[0].parse().unwrap_or_else(|_| usage());
    let algorithm = match args[1].as_str() {
        "aba" => ForwardAlgorithm::Aba,
        "crba" => ForwardAlgorithm::Crba,
        _ => usage(),
    };
    let regime = args[2].as_str();
    if !matches!(regime, "moving" | "band" | "rigid") {
        usage();
    }
    let calls: usize = args[3].parse().unwrap_or_else(|_| usage());
    let model = match Model::new(&chain::random_chain(n, 2026 + n as u64)) {
        Ok(m) => m.with_forward_algorithm(algorithm),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    };
    let states = states(n, regime == "band");
    let sum = workload(&model, &states, regime == "rigid", calls);
    println!(
        "n = {n}, {} ({}), {regime}, {calls} calls: checksum {sum:e}",
        model.forward_algorithm_name(),
        model.instance_name()
    );
}

/// 64 seeded states (x, v, τ) as the scaling bench draws them; with `band`, joint n/2 at
/// 0.004 rad/s, inside the 0.01 rad/s stick band.
fn states(n: usize, band: bool) -> Vec<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let mut rng = ChaCha8Rng::seed_from_u64(n as u64);
    (0..64)
        .map(|_| {
            let mut x: Vec<f64> = (0..2 * n)
                .map(|i| {
                    if i < n {
                        rng.random_range(-2.0..2.0)
                    } else {
                        let s: f64 = rng.random_range(0.05..1.0);
                        if rng.random_bool(0.5) { s } else { -s }
                    }
                })
                .collect();
            if band {
                x[n + n / 2] = 0.004;
            }
            let v = (0..n).map(|_| rng.random_range(-8.0..8.0)).collect();
            let tau = (0..n).map(|_| rng.random_range(-5.0..5.0)).collect();
            (x, v, tau)
        })
        .collect()
}

/// The counted loop (named for callgrind's --toggle-collect).
#[inline(never)]
fn workload(
    model: &Model,
    states: &[(Vec<f64>, Vec<f64>, Vec<f64>)],
    rigid: bool,
    calls: usize,
) -> f64 {
    let n = model.dof();
    let mut data = Data::new(model);
    let opts = DynamicsOptions::default();
    let effects = FaultEffects::nominal(n);
    let mut xd = vec![0.0; 2 * n];
    let mut sum = 0.0;
    for k in 0..calls {
        let (x, v, tau) = &states[k % states.len()];
        let (q, qd) = (black_box(&x[..n]), &x[n..]);
        sum += if !rigid {
            state_derivative(model, &mut data, &opts, black_box(x), v, &effects, &mut xd)
                .expect("a state derivative");
            xd[n]
        } else if model.forward_algorithm_name() == "aba" {
            aba(model, &mut data, q, qd, tau).expect("ABA")[0]
        } else {
            forward_dynamics(model, &mut data, q, qd, tau).expect("CRBA")[0]
        };
    }
    sum
}
