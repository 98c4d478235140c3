//! `rnea_rows`, the stacked inverse dynamics, against `rnea` row by row: bit for bit on arms
//! whose placements are signed permutations (the paper's 5R, the UR5, the Panda: the lane
//! kernel does the scalar passes' operations in their order), to rounding on random chains with
//! general placements and axes; for every T around the lane width (the remainder rows), on the
//! fixed-size and the general instances.

use crate::common;

use common::chain::random_chain;
use ftarm_dynamics::{Data, Model, rnea, rnea_rows};
use ftarm_kinematics::Robot;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn fixture(name: &str) -> Robot {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(name);
    Robot::from_file(&p).unwrap()
}

/// Seeded states (T × n each): angles over ±π, speeds and accelerations of a moving arm.
fn states(n: usize, t: usize, seed: u64) -> [Vec<f64>; 3] {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut draw = |a: f64| {
        (0..t * n)
            .map(|_| rng.random_range(-a..a))
            .collect::<Vec<_>>()
    };
    [draw(std::f64::consts::PI), draw(3.0), draw(20.0)]
}

/// The largest difference of `rnea_rows` from `rnea` over T states, relative to 1 + |τ|.
fn worst(model: &Model, t: usize, seed: u64) -> f64 {
    let n = model.dof();
    let [q, qd, qdd] = states(n, t, seed);
    let mut d = Data::new(model);
    let mut tau = vec![f64::NAN; t * n];
    rnea_rows(model, &mut d, &q, &qd, &qdd, &mut tau);
    let mut e = 0.0f64;
    for k in 0..t {
        let r = k * n..(k + 1) * n;
        let one = rnea(
            model,
            &mut d,
            &q[r.clone()],
            &qd[r.clone()],
            &qdd[r.clone()],
        );
        for (a, b) in tau[r].iter().zip(one.iter()) {
            e = e.max((a - b).abs() / (1.0 + b.abs()));
        }
    }
    e
}

#[test]
fn stacked_rows_are_rnea_bit_for_bit_on_permutation_placements() {
    for name in ["sirts.json", "robots/ur5.json", "robots/panda.json"] {
        let robot = fixture(name);
        for model in [
            Model::new(&robot).unwrap(),
            Model::new_general(&robot).unwrap(),
        ] {
            for (t, seed) in [(1, 1), (3, 2), (4, 3), (5, 4), (8, 5), (11, 6), (64, 7)] {
                assert_eq!(worst(&model, t, seed), 0.0, "{name}, T = {t}");
            }
        }
    }
}

#[test]
fn stacked_rows_are_rnea_to_rounding_on_general_chains() {
    for (n, seed) in [(2, 11), (6, 12), (7, 13), (9, 14)] {
        let robot = random_chain(n, seed);
        let model = Model::new(&robot).unwrap();
        for t in [1, 4, 7, 13] {
            let e = worst(&model, t, seed + t as u64);
            assert!(e <= 1e-13, "n = {n}, T = {t}: {e:e}");
        }
    }
}

#[test]
fn an_empty_stack_writes_nothing_and_wrong_lengths_panic() {
    let model = Model::new(&fixture("robots/panda.json")).unwrap();
    let mut d = Data::new(&model);
    rnea_rows(&model, &mut d, &[], &[], &[], &mut []);
    let r = std::panic::catch_unwind(move || {
        let mut tau = vec![0.0; 7];
        rnea_rows(&model, &mut d, &[0.0; 6], &[0.0; 7], &[0.0; 7], &mut tau);
    });
    assert!(r.is_err());
}
