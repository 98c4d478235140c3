//! Seeded random revolute chains for the size-dependent tests and the scaling bench (which
//! includes this file by path): general placements, axes drawn on the sphere, full inertias,
//! DC motors with gears and friction.

use ftarm_kinematics::Robot;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A seeded random revolute chain of `n` joints, as a robot file. Links of 0.05–0.3 m, masses
/// 0.5–3 kg, inertias of a box about its centre of mass (so they satisfy the triangle
/// inequality), axes drawn on the sphere.
pub fn random_chain(n: usize, seed: u64) -> Robot {
    Robot::from_json_str(&random_chain_json(n, seed)).expect("a valid random chain")
}

/// The robot file (JSON) of [`random_chain`], for the command line (`xtask bench --robot`).
pub fn random_chain_json(n: usize, seed: u64) -> String {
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
    format!(
        r#"{{"name": "random{n}", "gravity": [0, 0, -9.81], "joints": [{}]}}"#,
        joints.join(",\n")
    )
}
