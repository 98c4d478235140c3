//! The momentum terms (p = M·θ̇, Cᵀ·θ̇, g) against independent computations: CRBA·θ̇, the
//! Christoffel C of crate::coriolis, central finite differences of the kinetic energy
//! (Cᵀθ̇ = ∂T/∂θ), gravity(); and ṗ = τ + Cᵀθ̇ − g along forward dynamics, on the paper's 5R,
//! the UR5 and the Panda. Also the torque-level model: friction laws and its three sources.

use crate::common;

use common::*;
use ftarm_dynamics::{
    Data, JointFriction, Model, MomentumTerms, TorqueModel, coriolis_matrix, crba,
    forward_dynamics, gravity, momentum_terms,
};
use ftarm_kinematics::Robot;
use proptest::prelude::*;

fn fixture(rel: &str) -> String {
    format!("{}/../../fixtures/{rel}", env!("CARGO_MANIFEST_DIR"))
}

fn models() -> Vec<Model> {
    vec![
        model(),
        Model::new(&Robot::from_file(fixture("robots/ur5.json")).unwrap()).unwrap(),
        Model::new(&Robot::from_file(fixture("robots/panda.json")).unwrap()).unwrap(),
    ]
}

/// Rigid kinetic energy ½θ̇ᵀHθ̇ (no armature).
fn rigid_t(model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) -> f64 {
    let h = crba(model, data, q);
    let v = nalgebra::DVector::from_column_slice(qd);
    0.5 * v.dot(&(h * &v))
}

fn check_state(model: &Model, q: &[f64], qd: &[f64]) {
    let n = model.dof();
    let mut data = Data::new(model);
    let mut terms = MomentumTerms::new(model);
    let arm: Vec<f64> = (0..n).map(|j| 0.01 * (j + 1) as f64).collect();
    momentum_terms(model, &mut terms, q, qd, &arm);
    let v = nalgebra::DVector::from_column_slice(qd);
    // p = (H + diag a)·θ̇.
    let mut p = crba(model, &mut data, q) * &v;
    for j in 0..n {
        p[j] += arm[j] * qd[j];
    }
    let scale = 1.0 + p.amax();
    assert!(
        (&terms.p - &p).amax() < 1e-11 * scale,
        "p: {}",
        (&terms.p - &p).amax()
    );
    // Cᵀθ̇ from the Christoffel matrix.
    let ctqd = coriolis_matrix(model, &mut data, q, qd).transpose() * &v;
    let s = 1.0 + ctqd.amax();
    let d = (&terms.coriolis_transpose_qd - &ctqd).amax();
    assert!(d < 1e-10 * s, "Cᵀθ̇ vs Christoffel: {d}");
    // Cᵀθ̇ = ∂T/∂θ by central differences (step 1e-6: error O(h²) ≈ 1e-12 relative).
    let h = 1e-6;
    for i in 0..n {
        let (mut a, mut b) = (q.to_vec(), q.to_vec());
        a[i] += h;
        b[i] -= h;
        let fd =
            (rigid_t(model, &mut data, &a, qd) - rigid_t(model, &mut data, &b, qd)) / (2.0 * h);
        let got = terms.coriolis_transpose_qd[i];
        assert!((fd - got).abs() < 1e-6 * s, "∂T/∂θ_{i}: fd {fd} vs {got}");
    }
    let g = gravity(model, &mut data, q).clone();
    assert!((&terms.g - &g).amax() < 1e-11 * (1.0 + g.amax()), "g");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    #[test]
    fn momentum_terms_agree_with_crba_christoffel_and_finite_differences(
        q in angles(7), qd in speeds(7)
    ) {
        for m in models() {
            let n = m.dof();
            check_state(&m, &q[..n], &qd[..n]);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    /// The fixed-size instances (`Model::new`: `Const<6>` for the UR5, `Const<7>` for the
    /// Panda) and the general one (`Model::new_general`, `Dyn`) run one source: the same bits.
    #[test]
    fn momentum_terms_are_the_same_bits_at_every_size_instance(
        q in angles(7), qd in speeds(7)
    ) {
        for rel in ["robots/ur5.json", "robots/panda.json"] {
            let robot = Robot::from_file(fixture(rel)).unwrap();
            let (fixed, general) = (Model::new(&robot).unwrap(), Model::new_general(&robot).unwrap());
            prop_assert_ne!(fixed.instance_name(), general.instance_name());
            let n = fixed.dof();
            let arm: Vec<f64> = (0..n).map(|j| 0.01 * (j + 1) as f64).collect();
            let (mut a, mut b) = (MomentumTerms::new(&fixed), MomentumTerms::new(&general));
            momentum_terms(&fixed, &mut a, &q[..n], &qd[..n], &arm);
            momentum_terms(&general, &mut b, &q[..n], &qd[..n], &arm);
            for (x, y) in [(&a.p, &b.p), (&a.coriolis_transpose_qd, &b.coriolis_transpose_qd), (&a.g, &b.g)] {
                let bits = |v: &nalgebra::DVector<f64>| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                prop_assert_eq!(bits(x), bits(y), "{}", rel);
            }
        }
    }
}

/// ṗ = τ + Cᵀθ̇ − g along the rigid dynamics (forward_dynamics gives θ̈ for a τ): dp/dt by
/// central differences of p along a short RK4-free step pair θ ± θ̇·h + ½θ̈h², θ̇ ± θ̈·h.
#[test]
fn momentum_rate_is_tau_plus_ct_qd_minus_g() {
    for model in models() {
        let n = model.dof();
        let mut data = Data::new(&model);
        let mut terms = MomentumTerms::new(&model);
        let zero = vec![0.0; n];
        let q: Vec<f64> = (0..n).map(|j| 0.3 - 0.17 * j as f64).collect();
        let qd: Vec<f64> = (0..n).map(|j| 0.8 - 0.31 * j as f64).collect();
        let tau: Vec<f64> = (0..n).map(|j| 2.0 - 0.5 * j as f64).collect();
        let qdd = forward_dynamics(&model, &mut data, &q, &qd, &tau)
            .unwrap()
            .clone();
        let h = 1e-5;
        let at = |s: f64, terms: &mut MomentumTerms| {
            let qs: Vec<f64> = (0..n)
                .map(|j| q[j] + qd[j] * s + 0.5 * qdd[j] * s * s)
                .collect();
            let vs: Vec<f64> = (0..n).map(|j| qd[j] + qdd[j] * s).collect();
            momentum_terms(&model, terms, &qs, &vs, &zero).p.clone()
        };
        let pdot = (at(h, &mut terms) - at(-h, &mut terms)) / (2.0 * h);
        let t = momentum_terms(&model, &mut terms, &q, &qd, &zero);
        let rhs = nalgebra::DVector::from_column_slice(&tau) + &t.coriolis_transpose_qd - &t.g;
        let d = (&pdot - &rhs).amax();
        assert!(
            d < 1e-5 * (1.0 + rhs.amax()),
            "{}: ṗ − (τ + Cᵀθ̇ − g) = {d}",
            model.name()
        );
    }
}

#[test]
fn the_first_joint_of_a_fixed_base_has_no_ct_qd() {
    // T does not depend on θ₁ when the base is fixed: ∂T/∂θ₁ = 0 whatever the state.
    for model in models() {
        let n = model.dof();
        let mut terms = MomentumTerms::new(&model);
        let q: Vec<f64> = (0..n).map(|j| 0.7 * j as f64).collect();
        let qd = vec![1.3; n];
        let t = momentum_terms(&model, &mut terms, &q, &qd, &vec![0.0; n]);
        assert!(t.coriolis_transpose_qd[0].abs() < 1e-12);
    }
}

#[test]
fn friction_laws_are_the_stated_formulas() {
    let f = JointFriction {
        viscous: 0.5,
        coulomb: 2.0,
        coulomb_velocity: 0.0,
        offset: -0.1,
        sigmoid: Some([0.54615, 5.1181, 0.039533]),
    };
    assert_eq!(f.torque(0.0), -0.1);
    let qd = 0.7_f64;
    let sig = 0.54615 / (1.0 + (-5.1181 * (qd + 0.039533)).exp())
        - 0.54615 / (1.0 + (-5.1181 * 0.039533_f64).exp());
    assert!((f.torque(qd) - (0.5 * qd + 2.0 - 0.1 + sig)).abs() < 1e-15);
    let sig_neg = 0.54615 / (1.0 + (-5.1181 * (-qd + 0.039533)).exp())
        - 0.54615 / (1.0 + (-5.1181 * 0.039533_f64).exp());
    assert!((f.torque(-qd) - (-0.5 * qd - 2.0 - 0.1 + sig_neg)).abs() < 1e-15);
    let smooth = JointFriction {
        coulomb: 2.0,
        coulomb_velocity: 0.01,
        ..Default::default()
    };
    assert!((smooth.torque(0.01) - 2.0 * 1.0_f64.tanh()).abs() < 1e-15);
}

#[test]
fn torque_model_from_urdf_dynamics_from_actuators_and_from_a_file() {
    let panda = Model::new(&Robot::from_file(fixture("robots/panda.json")).unwrap()).unwrap();
    let text = std::fs::read_to_string(fixture("robots/panda.urdf")).unwrap();
    let tm = TorqueModel::from_urdf_str(&panda, "panda.urdf", &text).unwrap();
    assert!(
        tm.friction()
            .iter()
            .all(|f| f.viscous == 0.003 && f.coulomb == 0.0)
    );
    assert!(tm.armature().iter().all(|&a| a == 0.0));

    let paper = model();
    let tm = TorqueModel::from_actuators(&paper).unwrap();
    let a = paper.actuator(1).unwrap();
    assert_eq!(tm.friction()[1].coulomb, a.coulomb * a.gear_ratio);
    assert_eq!(tm.armature()[1], a.rotor_inertia * a.gear_ratio.powi(2));
    assert_eq!(tm.drive_gain(1), Some(a.gear_ratio * a.torque_constant));
    let ur5 = Model::new(&Robot::from_file(fixture("robots/ur5.json")).unwrap()).unwrap();
    assert!(TorqueModel::from_actuators(&ur5).is_err());

    let names = panda.joint_names();
    let mut json = String::from(r#"{"joints": {"#);
    for (j, n) in names.iter().enumerate() {
        if j > 0 {
            json += ",";
        }
        json += &format!(
            r#""{n}": {{"armature": 0.1, "sigmoid": [0.5, 5.0, 0.04], "drive_gain": 2.5}}"#
        );
    }
    json += "}}";
    let tm = TorqueModel::from_json_str(&panda, "t.json", &json).unwrap();
    assert_eq!(tm.drive_gain(6), Some(2.5));
    assert_eq!(tm.friction()[3].sigmoid, Some([0.5, 5.0, 0.04]));

    // Errors name the file and the field.
    let missing = json.replacen(&format!(r#""{}": "#, names[2]), r#""elbow": "#, 1);
    let e = TorqueModel::from_json_str(&panda, "t.json", &missing)
        .unwrap_err()
        .to_string();
    assert!(e.contains("t.json") && e.contains("joints.elbow"), "{e}");
    let neg = json.replacen("\"armature\": 0.1", "\"armature\": -1", 1);
    let e = TorqueModel::from_json_str(&panda, "t.json", &neg)
        .unwrap_err()
        .to_string();
    assert!(e.contains(&format!("joints.{}.armature", names[0])), "{e}");
    let bad = json.replacen(
        "\"sigmoid\": [0.5, 5.0, 0.04]",
        "\"sigmoid\": [0.5, 0.0, 0.04]",
        1,
    );
    let e = TorqueModel::from_json_str(&panda, "t.json", &bad)
        .unwrap_err()
        .to_string();
    assert!(e.contains("sigmoid"), "{e}");
    let unknown = json.replacen("\"armature\"", "\"armatur\"", 1);
    assert!(TorqueModel::from_json_str(&panda, "t.json", &unknown).is_err());
}
