//! The regressor against Pinocchio's `computeJointTorqueRegressor` (committed reference) and
//! against ftarm's own RNEA (an independent recursion, itself checked against Pinocchio): on
//! every fixture arm, τ = Y·π.

use ftarm_dynamics::{Data, Model};
use ftarm_ident::{Columns, Regressor};
use ftarm_kinematics::Robot;
use nalgebra::DMatrix;
use proptest::prelude::*;
use std::path::PathBuf;

fn fixtures() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures"))
}

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// The UR5 and the Panda (URDF, through their robot files) and the standard-DH Puma 560: Y,
/// π and Y·π agree with Pinocchio 4.1 to 1e-9.
#[test]
fn matches_pinocchio_compute_joint_torque_regressor() {
    let text = std::fs::read_to_string(fixtures().join("reference/regressor.json")).unwrap();
    let r: serde_json::Value = serde_json::from_str(&text).unwrap();
    for (key, file) in [
        ("ur5", "ur5.json"),
        ("panda", "panda.json"),
        ("puma560", "puma560.json"),
    ] {
        let robot = Robot::from_file(fixtures().join("robots").join(file)).unwrap();
        let reg = Regressor::new(&robot, Columns::RIGID);
        let n = reg.dof();
        let pi = reg.parameters_of(&robot).unwrap();
        let pi_ref = floats(&r[key]["pi"]);
        assert_eq!(pi.len(), pi_ref.len(), "{key}");
        for (k, (a, b)) in pi.iter().zip(&pi_ref).enumerate() {
            assert!(
                (a - b).abs() < 1e-9 * (1.0 + b.abs()),
                "{key} π[{k}] {a} vs {b}"
            );
        }
        for s in r[key]["states"].as_array().unwrap() {
            let y = reg
                .compute(&floats(&s["q"]), &floats(&s["qd"]), &floats(&s["qdd"]))
                .unwrap();
            let rows: Vec<Vec<f64>> = s["Y"].as_array().unwrap().iter().map(floats).collect();
            let y_ref = DMatrix::from_fn(n, 10 * n, |i, j| rows[i][j]);
            let scale = y_ref.amax().max(1.0);
            assert!(
                (&y - &y_ref).amax() < 1e-9 * scale,
                "{key}: Y differs by {}",
                (&y - &y_ref).amax()
            );
            let tau = &y * &pi;
            for (a, b) in tau.iter().zip(floats(&s["tau"])) {
                assert!(
                    (a - b).abs() < 1e-9 * (1.0 + b.abs()),
                    "{key}: τ {a} vs {b}"
                );
            }
        }
    }
}

/// Every arm of the fixtures that carries link parameters.
fn arms() -> Vec<Robot> {
    let mut v = vec![Robot::from_file(fixtures().join("sirts.json")).unwrap()];
    for f in [
        "ur5.json",
        "ur5_assumed_motors.json",
        "ur10.json",
        "panda.json",
        "panda_assumed_motors.json",
        "xarm7_assumed_motors.json",
        "puma560.json",
        "z1.urdf",
        "so100.urdf",
    ] {
        v.push(Robot::from_file(fixtures().join("robots").join(f)).unwrap());
    }
    v
}

/// Y·π = RNEA(q, q̇, q̈) + N²J_m·q̈ + N²f_v·q̇ + N·f_c·sign(q̇), joint by joint.
fn check_identity(robot: &Robot, q: &[f64], qd: &[f64], qdd: &[f64]) -> Result<(), TestCaseError> {
    let reg = Regressor::new(robot, Columns::default());
    let pi = reg.parameters_of(robot).unwrap();
    let y = reg.compute(q, qd, qdd).unwrap();
    let tau = &y * &pi;
    let model = Model::new(robot).unwrap();
    let mut data = Data::new(&model);
    let rigid = ftarm_dynamics::rnea(&model, &mut data, q, qd, qdd).clone();
    for i in 0..reg.dof() {
        let (fv, fc, ia) = robot.actuator(i).map_or((0.0, 0.0, 0.0), |a| {
            let g = a.gear_ratio;
            (a.viscous * g * g, a.coulomb * g, a.rotor_inertia * g * g)
        });
        let expect = rigid[i] + ia * qdd[i] + fv * qd[i] + fc * qd[i].signum();
        prop_assert!(
            (tau[i] - expect).abs() < 1e-9 * (1.0 + expect.abs()),
            "{} joint {}: Y·π {} vs RNEA {}",
            robot.name(),
            i + 1,
            tau[i],
            expect
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn y_times_pi_is_the_rnea_torque_with_friction_and_armature(
        which in 0usize..10,
        q in proptest::collection::vec(-3.0..3.0f64, 7),
        qd in proptest::collection::vec(-2.0..2.0f64, 7),
        qdd in proptest::collection::vec(-5.0..5.0f64, 7),
    ) {
        let arms = arms();
        let robot = &arms[which % arms.len()];
        let n = robot.dof();
        check_identity(robot, &q[..n], &qd[..n], &qdd[..n])?;
    }
}
