//! The general-n path on an arm that is not the paper's: three joints with general placements
//! and axes that are not z, full (non-diagonal) inertia tensors. Same identities as for the
//! reference arm; the fixed-size path refuses it; a missing link or actuator is a typed error.

use crate::common;

use common::*;
use ftarm_dynamics::{
    Data, DynamicsError, FixedModel, Model, coriolis_matrix, coriolis_torque, crba, gravity,
    potential_energy, rnea,
};
use ftarm_kinematics::Robot;
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

const ACT: &str = r#"{"rotor_inertia": 1e-5, "gear_ratio": 50, "viscous": 1e-4, "coulomb": 1e-3,
  "torque_constant": 0.05, "amplifier_gain": 1.0, "brake": false, "voltage_limit": 10, "encoder_counts": 1000}"#;

fn robot3() -> Robot {
    let text = format!(
        r#"{{"name": "skew3", "gravity": [0.5, -1.0, -9.81], "joints": [
  {{"placement": {{"general": {{"xyz": [0.1, 0.0, 0.3], "rpy_deg": [10, 0, 0], "axis": [0, 1, 0]}}}},
    "limits_deg": [-180, 180],
    "link": {{"mass": 2.0, "com": [0.1, 0.05, 0.0], "inertia": [[0.02, 0.001, 0], [0.001, 0.03, 0.002], [0, 0.002, 0.025]]}},
    "actuator": {act}}},
  {{"placement": {{"general": {{"xyz": [0.3, 0.1, 0.0], "rpy_deg": [0, 20, 30], "axis": [1, 1, 0]}}}},
    "limits_deg": [-180, 180],
    "link": {{"mass": 1.5, "com": [0.15, 0.0, 0.02], "inertia": [[0.01, 0, 0.001], [0, 0.012, 0], [0.001, 0, 0.008]]}},
    "actuator": {act}}},
  {{"placement": {{"general": {{"xyz": [0.25, 0.0, 0.05], "rpy_deg": [0, 0, 0], "axis": [0, 0, 1]}}}},
    "limits_deg": [-180, 180],
    "link": {{"mass": 0.8, "com": [0.05, 0.02, 0.0], "inertia": [[0.002, 0, 0], [0, 0.003, 0], [0, 0, 0.0025]]}},
    "actuator": {act}}}
]}}"#,
        act = ACT
    );
    Robot::from_json_str(&text).unwrap()
}

#[test]
fn fixed_path_refuses_other_arms() {
    let m = Model::new(&robot3()).unwrap();
    assert!(!m.has_fast_path());
    assert!(matches!(
        FixedModel::<3>::from_model(&m),
        Err(DynamicsError::FixedModelMismatch { .. })
    ));
    assert!(matches!(
        FixedModel::<5>::from_model(&m),
        Err(DynamicsError::FixedModelMismatch { .. })
    ));
}

#[test]
fn missing_link_or_actuator_is_a_typed_error() {
    // Without joint 3's actuator the rigid model exists, the actuated one does not: every
    // actuated entry point names joint 3.
    let mut file = robot().description().clone();
    file.joints[2].actuator = None;
    let r = Robot::new(file).unwrap();
    let m = Model::new(&r).unwrap();
    let missing = DynamicsError::MissingActuator {
        joint: 3,
        name: r.chain().joints()[2].name.clone(),
    };
    assert_eq!(m.check_actuated().unwrap_err(), missing);
    let mut d = Data::new(&m);
    let n = m.dof();
    let z = vec![0.0; n];
    assert_eq!(
        ftarm_dynamics::actuated_forward_dynamics(&m, &mut d, &z, &z, &z, true).unwrap_err(),
        missing
    );
    assert_eq!(
        ftarm_dynamics::state_space(&m, &mut d, &z, &z).unwrap_err(),
        missing
    );
    assert_eq!(
        ftarm_dynamics::SimulatedArm::new(
            m.clone(),
            &z,
            &z,
            ftarm_dynamics::FaultSet::new(),
            Default::default()
        )
        .err(),
        Some(missing)
    );
    // The rigid terms are there: H is symmetric positive definite.
    let h = ftarm_dynamics::crba(&m, &mut d, &z).clone();
    assert!(h.cholesky().is_some());
    let mut file = robot().description().clone();
    file.joints[3].link = None;
    let r = Robot::new(file).unwrap();
    assert_eq!(
        Model::new(&r).unwrap_err(),
        DynamicsError::MissingLink { joint: 4 }
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn identities_hold_on_a_general_arm(q in angles(3), qd in speeds(3)) {
        let m = Model::new(&robot3()).unwrap();
        let mut d = Data::new(&m);
        // H ≻ 0 and H e_k = rnea(q, 0, e_k) − g
        let h = crba(&m, &mut d, &q).clone();
        prop_assert!(h.clone().symmetric_eigenvalues().min() > 0.0);
        let g = gravity(&m, &mut d, &q).clone();
        for k in 0..3 {
            let mut e = [0.0; 3];
            e[k] = 1.0;
            let col = rnea(&m, &mut d, &q, &[0.0; 3], &e).clone() - &g;
            prop_assert!((col - h.column(k)).abs().max() < 1e-12);
        }
        // Ḣ = C + Cᵀ (central differences along θ̇) and C θ̇ = RNEA's velocity terms
        let eps = 1e-6;
        let qp: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + eps * b).collect();
        let qm: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a - eps * b).collect();
        let hdot: DMatrix<f64> = (crba(&m, &mut d, &qp).clone() - crba(&m, &mut d, &qm).clone()) / (2.0 * eps);
        let c = coriolis_matrix(&m, &mut d, &q, &qd).clone();
        prop_assert!((&hdot - (&c + c.transpose())).abs().max() < 1e-7);
        let cqd = &c * DVector::from_column_slice(&qd);
        prop_assert!((cqd - coriolis_torque(&m, &mut d, &q, &qd).clone()).abs().max() < 1e-10);
        // The world-frame H of the Christoffel module equals CRBA's.
        prop_assert!((&d.H - &h).abs().max() < 1e-12);
        // g = ∂V/∂θ
        for k in 0..3 {
            let mut a = q.clone();
            let mut b = q.clone();
            a[k] += eps;
            b[k] -= eps;
            let dv = (potential_energy(&m, &a) - potential_energy(&m, &b)) / (2.0 * eps);
            prop_assert!((dv - g[k]).abs() < 1e-6);
        }
    }
}
