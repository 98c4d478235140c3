//! Shared helpers of the integration tests: the reference robot and proptest strategies.
#![allow(dead_code)]

pub mod chain;

use ftarm_dynamics::Model;
use ftarm_kinematics::Robot;
use proptest::prelude::*;

pub fn robot() -> Robot {
    Robot::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/sirts.json"
    ))
    .unwrap()
}

pub fn model() -> Model {
    Model::new(&robot()).unwrap()
}

/// The paper's free fall (§3.2, Fig. 3; fixtures/scenarios/free-fall.json): θ0 = 0, joint 2's
/// Coulomb friction × 100, 5 s.
pub fn paper_free_fall() -> ftarm_dynamics::scenario::FreeFallOptions {
    ftarm_dynamics::scenario::FreeFallOptions::new(vec![0.0; 5], 1, 100.0, 5.0)
}

pub fn general_model() -> Model {
    Model::new_general(&robot()).unwrap()
}

/// Random joint angles in [−π, π] [rad].
pub fn angles(n: usize) -> impl Strategy<Value = Vec<f64>> {
    proptest::collection::vec(-std::f64::consts::PI..std::f64::consts::PI, n)
}

/// Random joint speeds in [−3, 3] rad/s.
pub fn speeds(n: usize) -> impl Strategy<Value = Vec<f64>> {
    proptest::collection::vec(-3.0..3.0f64, n)
}

pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}
