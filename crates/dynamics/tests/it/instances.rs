//! The instances of the one generic implementation agree: `Model::new` runs the fixed-size
//! instance (`Const<6>`, `Const<7>`) on arms of 6 and 7 joints, `Model::new_general` the `Dyn`
//! one, on the same seeded random chains (general placements, axes off z) and on chains whose
//! axes are signed unit vectors (±x, ±y, ±z: exact change of link frame). Every entry point —
//! RNEA, CRBA, C·θ̇ + g, g, C·θ̇, the Christoffel C, rigid and actuated forward dynamics and the
//! state derivative — gives the same numbers to rounding.

use crate::common;

use common::chain::random_chain;
use ftarm_dynamics::{
    Data, DynamicsOptions, FaultEffects, Model, coriolis_matrix, coriolis_torque, crba,
    forward_dynamics, gravity, nonlinear_effects, rnea, state_derivative,
};
use ftarm_kinematics::Robot;
use nalgebra::DVector;

fn close(what: &str, a: &DVector<f64>, b: &DVector<f64>, tol: f64) {
    let scale = 1.0 + b.abs().max();
    let err = (a - b).abs().max();
    assert!(err <= tol * scale, "{what}: {a} vs {b} (err {err:e})");
}

fn compare(robot: &Robot, fixed_name: &str) {
    let fixed = Model::new(robot).unwrap();
    let general = Model::new_general(robot).unwrap();
    assert_eq!(fixed.instance_name(), fixed_name);
    assert_eq!(general.instance_name(), "general");
    let n = fixed.dof();
    let (mut df, mut dg) = (Data::new(&fixed), Data::new(&general));
    for k in 0..8 {
        let t = k as f64;
        let q: Vec<f64> = (0..n)
            .map(|j| (1.3 * t + 0.7 * j as f64).sin() * 2.5)
            .collect();
        let qd: Vec<f64> = (0..n).map(|j| (0.9 * t - 0.4 * j as f64).cos()).collect();
        let qdd: Vec<f64> = (0..n).map(|j| (0.5 * t + 1.1 * j as f64).sin()).collect();
        let v: Vec<f64> = (0..n).map(|j| 3.0 * (t + j as f64).sin()).collect();
        let tol = 1e-12;
        let a = rnea(&fixed, &mut df, &q, &qd, &qdd).clone();
        close("rnea", &a, rnea(&general, &mut dg, &q, &qd, &qdd), tol);
        let a = crba(&fixed, &mut df, &q).clone();
        let b = crba(&general, &mut dg, &q).clone();
        assert!((&a - &b).abs().max() < tol * (1.0 + b.abs().max()), "crba");
        assert!((&a - a.transpose()).abs().max() == 0.0, "H symmetric");
        let a = nonlinear_effects(&fixed, &mut df, &q, &qd).clone();
        close(
            "nle",
            &a,
            nonlinear_effects(&general, &mut dg, &q, &qd),
            tol,
        );
        let a = gravity(&fixed, &mut df, &q).clone();
        close("gravity", &a, gravity(&general, &mut dg, &q), tol);
        let a = coriolis_torque(&fixed, &mut df, &q, &qd).clone();
        close("C qd", &a, coriolis_torque(&general, &mut dg, &q, &qd), tol);
        // The Christoffel C reproduces the RNEA's C·θ̇.
        let c = coriolis_matrix(&fixed, &mut df, &q, &qd).clone();
        close(
            "C(q, qd) qd",
            &(c * DVector::from_column_slice(&qd)),
            &a,
            1e-10,
        );
        let a = forward_dynamics(&fixed, &mut df, &q, &qd, &qdd)
            .unwrap()
            .clone();
        let b = forward_dynamics(&general, &mut dg, &q, &qd, &qdd)
            .unwrap()
            .clone();
        close("forward dynamics", &a, &b, 1e-9);
        // Round trip: RNEA of the forward dynamics gives the torque back.
        let back = rnea(&fixed, &mut df, &q, &qd, a.as_slice()).clone();
        close("rnea(fd)", &back, &DVector::from_column_slice(&qdd), 1e-9);
        if fixed.is_actuated() {
            let x: Vec<f64> = q.iter().chain(&qd).copied().collect();
            let (mut xa, mut xb) = (vec![0.0; 2 * n], vec![0.0; 2 * n]);
            let opts = DynamicsOptions::default();
            let eff = FaultEffects::nominal(n);
            state_derivative(&fixed, &mut df, &opts, &x, &v, &eff, &mut xa).unwrap();
            state_derivative(&general, &mut dg, &opts, &x, &v, &eff, &mut xb).unwrap();
            close(
                "state derivative",
                &DVector::from_vec(xa),
                &DVector::from_vec(xb),
                1e-9,
            );
        }
    }
}

#[test]
fn fixed_and_dyn_instances_agree_on_random_chains() {
    compare(&random_chain(6, 2032), "fixed-6");
    compare(&random_chain(7, 2033), "fixed-7");
    compare(&random_chain(5, 2031), "fixed-5");
}

/// A chain whose axes are ±x, ±y, ±z with placements that are multiples of 90° (what the UR5
/// and Panda URDFs give after the fixed joints are folded), and one with such axes but general
/// placements.
fn signed_axis_chain(n: usize, general_rpy: bool) -> Robot {
    let axes = [
        "[1, 0, 0]",
        "[0, -1, 0]",
        "[0, 0, -1]",
        "[-1, 0, 0]",
        "[0, 1, 0]",
        "[0, 0, 1]",
    ];
    let rpys = [
        "[90, 0, 0]",
        "[0, -90, 0]",
        "[0, 0, 90]",
        "[180, 0, 0]",
        "[-90, 0, 90]",
    ];
    let joints: Vec<String> = (0..n)
        .map(|j| {
            let rpy = if general_rpy {
                format!("[{}, {}, {}]", 13.0 * j as f64 - 20.0, 7.0 + 3.0 * j as f64, -31.0)
            } else {
                rpys[j % rpys.len()].to_owned()
            };
            format!(
                r#"{{"placement": {{"general": {{"xyz": [0.1, {y}, 0.2], "rpy_deg": {rpy}, "axis": {axis}}}}},
  "limits_deg": [-170, 170],
  "link": {{"mass": {m}, "com": [0.05, 0.01, -0.02], "inertia": [[0.01, 0.001, 0], [0.001, 0.02, 0.002], [0, 0.002, 0.015]]}},
  "actuator": {{"rotor_inertia": 1e-5, "gear_ratio": 100, "viscous": 1e-4, "coulomb": 1e-3,
    "torque_constant": 0.05, "amplifier_gain": 1.0, "brake": false, "voltage_limit": 10,
    "encoder_counts": 4096}}}}"#,
                y = 0.03 * j as f64,
                axis = axes[j % axes.len()],
                m = 1.0 + 0.2 * j as f64,
            )
        })
        .collect();
    let text = format!(
        r#"{{"name": "signed{n}", "gravity": [0, 0, -9.81], "joints": [{}]}}"#,
        joints.join(",\n")
    );
    Robot::from_json_str(&text).unwrap()
}

#[test]
fn fixed_and_dyn_instances_agree_with_signed_unit_axes() {
    for general_rpy in [false, true] {
        compare(&signed_axis_chain(6, general_rpy), "fixed-6");
        compare(&signed_axis_chain(7, general_rpy), "fixed-7");
        compare(&signed_axis_chain(5, general_rpy), "fixed-5");
    }
}

#[test]
fn other_sizes_run_the_dyn_instance() {
    for n in [1usize, 2, 3, 4, 8, 12] {
        let m = Model::new(&random_chain(n, 7 + n as u64)).unwrap();
        assert_eq!(m.instance_name(), "general");
        assert!(!m.has_fast_path());
    }
}
