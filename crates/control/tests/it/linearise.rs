//! Linearisation (eqs. 5–6) and operating point of the reference arm, checked against the
//! dynamics crate's nonlinear model by central finite differences.

use ftarm_control::{
    Arm, ControlError, gravity_jacobian, linearise, linearise_at, operating_point,
};
use ftarm_dynamics::{
    CoulombFriction, Data, DynamicsOptions, FaultEffects, gravity, state_derivative_vec,
};
use ftarm_kinematics::Robot;
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

fn arm() -> Arm {
    Arm::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/sirts.json"
    ))
    .unwrap()
}

/// ẋ = f(x, v) of the dynamics crate, without Coulomb friction (paper-notes #2).
fn f(arm: &Arm, x: &[f64], v: &[f64]) -> DVector<f64> {
    let model = arm.model();
    let mut data = Data::new(model);
    let opts = DynamicsOptions {
        coulomb: CoulombFriction::Off,
        ..DynamicsOptions::default()
    };
    state_derivative_vec(
        model,
        &mut data,
        &opts,
        x,
        v,
        &FaultEffects::nominal(model.dof()),
    )
    .unwrap()
}

/// Central differences ∂f/∂x and ∂f/∂v at (x0, v0), step h.
fn fd_jacobians(arm: &Arm, x0: &[f64], v0: &[f64], h: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let (nx, nv) = (x0.len(), v0.len());
    let mut a = DMatrix::zeros(nx, nx);
    let mut b = DMatrix::zeros(nx, nv);
    for j in 0..nx {
        let (mut xp, mut xm) = (x0.to_vec(), x0.to_vec());
        xp[j] += h;
        xm[j] -= h;
        a.set_column(j, &((f(arm, &xp, v0) - f(arm, &xm, v0)) / (2.0 * h)));
    }
    for j in 0..nv {
        let (mut vp, mut vm) = (v0.to_vec(), v0.to_vec());
        vp[j] += h;
        vm[j] -= h;
        b.set_column(j, &((f(arm, x0, &vp) - f(arm, x0, &vm)) / (2.0 * h)));
    }
    (a, b)
}

fn assert_close(what: &str, got: &DMatrix<f64>, want: &DMatrix<f64>, tol: f64) {
    let scale = want.abs().max().max(1.0);
    let err = (got - want).abs().max();
    assert!(
        err <= tol * scale,
        "{what}: max error {err:e} (scale {scale:e})\ngot {got:.6}\nwant {want:.6}"
    );
}

#[test]
fn equilibrium_linearisation_matches_finite_differences() {
    // A_lin = ∂f/∂x, B_lin = ∂f/∂v at (θe, 0, v_e), f the Coulomb-free eq. 2; C_lin = [I 0].
    let arm = arm();
    let op = operating_point::from_joints(&arm, &ftarm_paper::q_e()).unwrap();
    let lin = linearise_at(&arm, &op).unwrap();
    let x0 = op.x_e();
    let (a, b) = fd_jacobians(&arm, x0.as_slice(), op.v_e.as_slice(), 1e-6);
    assert_close("A_lin", &lin.A, &a, 1e-6);
    assert_close("B_lin", &lin.B, &b, 1e-6);
    let mut c = DMatrix::zeros(5, 10);
    c.view_mut((0, 0), (5, 5)).fill_with_identity();
    assert_eq!(lin.C, c);
    // At the equilibrium the drift f(x_e, v_e) vanishes, in the crate and in the dynamics.
    assert!(lin.drift.amax() < 1e-10);
    assert!(f(&arm, x0.as_slice(), op.v_e.as_slice()).amax() < 1e-10);
    // Structure of eq. 6: [[0, I], [·, ·]], [[0], [·]].
    assert_eq!(lin.A.view((0, 0), (5, 5)).amax(), 0.0);
    assert_eq!(lin.A.view((0, 5), (5, 5)), DMatrix::<f64>::identity(5, 5));
    assert_eq!(lin.B.rows(0, 5).amax(), 0.0);
}

#[test]
fn holding_voltage_is_gravity_over_gain() {
    // v_e = (N·Kc·K)⁻¹ g(θe): the motor torque N·Kc·K·v_e equals the gravity torque.
    let arm = arm();
    let op = operating_point::from_joints(&arm, &ftarm_paper::q_e()).unwrap();
    let mut data = Data::new(arm.model());
    let g = gravity(arm.model(), &mut data, op.q_e.as_slice()).clone();
    for j in 0..5 {
        let a = arm.robot().actuator(j).unwrap();
        let torque = a.gear_ratio * a.torque_constant * a.amplifier_gain * op.v_e[j];
        assert!((torque - g[j]).abs() < 1e-12 * (1.0 + g[j].abs()));
    }
    // Joint 2 carries the outstretched arm: a few volts; joint 1 turns about the vertical: none.
    assert!(op.v_e[0].abs() < 1e-9 && op.v_e[1] > 1.0 && op.v_e[1] < 10.0);
}

#[test]
fn gravity_jacobian_is_symmetric_and_matches_finite_differences() {
    // ∂g/∂θ is the Hessian of the potential energy: symmetric, and the derivative of g.
    let arm = arm();
    let mut data = Data::new(arm.model());
    let q = [0.3, -0.2, 0.9, -0.5, 0.4];
    let dg = gravity_jacobian(&arm, &q).unwrap();
    assert!((&dg - dg.transpose()).amax() < 1e-12);
    let h = 1e-6;
    let mut fd = DMatrix::zeros(5, 5);
    for j in 0..5 {
        let (mut qp, mut qm) = (q, q);
        qp[j] += h;
        qm[j] -= h;
        let gp = gravity(arm.model(), &mut data, &qp).clone();
        let gm = gravity(arm.model(), &mut data, &qm).clone();
        fd.set_column(j, &((gp - gm) / (2.0 * h)));
    }
    assert_close("dg/dq", &dg, &fd, 1e-7);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, rng_seed: proptest::test_runner::RngSeed::Fixed(0x1713), ..ProptestConfig::default() })]

    /// Away from equilibrium: A, B equal the finite-difference Jacobians of f, and the reported
    /// drift is f(x0, v0).
    #[test]
    fn non_equilibrium_linearisation_matches_finite_differences(
        q in prop::collection::vec(-1.5..1.5_f64, 5),
        qd in prop::collection::vec(-1.0..1.0_f64, 5),
        v in prop::collection::vec(-5.0..5.0_f64, 5),
    ) {
        let arm = arm();
        let lin = linearise(&arm, &q, &qd, &v).unwrap();
        let mut x0 = q.clone();
        x0.extend_from_slice(&qd);
        let (a, b) = fd_jacobians(&arm, &x0, &v, 1e-6);
        assert_close("A", &lin.A, &a, 1e-6);
        assert_close("B", &lin.B, &b, 1e-6);
        let drift = f(&arm, &x0, &v);
        prop_assert!((&lin.drift - drift).amax() < 1e-9);
    }
}

#[test]
fn cartesian_operating_point_is_the_papers() {
    // P = (0.30, 0.30·tan 60°, 0.80) m, pitch 10°, yaw 0° gives θe = (60°, −4°, 45°, −31°, 0°) to
    // the paper's rounding (half a degree), and FK(θe) is the target.
    let arm = arm();
    let (p, pitch, yaw) = ftarm_paper::target();
    let op = operating_point::from_cartesian(&arm, p, pitch, yaw).unwrap();
    let paper = [60.0, -4.0, 45.0, -31.0, 0.0];
    for (q, want) in op.q_e.iter().zip(paper) {
        assert!(
            (q.to_degrees() - want).abs() < 0.5,
            "θe = {:?}",
            op.q_e.map(f64::to_degrees)
        );
    }
    let x = arm.robot().chain().forward(op.q_e.as_slice()).unwrap();
    let err = (x.translation.vector - nalgebra::Vector3::from(p)).norm();
    assert!(err < 1e-9);
    // Pitch θ234 = 10° and yaw θ5 = 0°.
    assert!((op.q_e[1] + op.q_e[2] + op.q_e[3] - pitch).abs() < 1e-9);
    assert!((op.q_e[4] - yaw).abs() < 1e-9);
}

#[test]
fn saturating_equilibrium_is_a_typed_error() {
    // With a ±1 V amplifier, joint 2 cannot hold the arm at θe (it needs about 3.2 V).
    let mut file = Robot::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/sirts.json"
    ))
    .unwrap()
    .description()
    .clone();
    file.joints[1].actuator.as_mut().unwrap().voltage_limit = 1.0;
    let arm = Arm::new(Robot::new(file).unwrap()).unwrap();
    match operating_point::from_joints(&arm, &ftarm_paper::q_e()) {
        Err(ControlError::EquilibriumSaturates {
            joint: 2,
            voltage,
            limit,
        }) => {
            assert!(voltage > 3.0 && limit == 1.0);
        }
        other => panic!("expected EquilibriumSaturates, got {other:?}"),
    }
}

#[test]
fn bad_operating_points_are_typed_errors() {
    let arm = arm();
    // Joint 2 beyond its 80° limit.
    let mut q = ftarm_paper::q_e();
    q[1] = 85f64.to_radians();
    assert!(matches!(
        operating_point::from_joints(&arm, &q),
        Err(ControlError::Kinematics(_))
    ));
    // NaN and wrong length.
    q[1] = f64::NAN;
    assert!(operating_point::from_joints(&arm, &q).is_err());
    assert!(operating_point::from_joints(&arm, &q[..4]).is_err());
    // Out of reach.
    assert!(operating_point::from_cartesian(&arm, [3.0, 0.0, 0.8], 0.0, 0.0).is_err());
    // Linearisation inputs.
    let ok = ftarm_paper::q_e();
    assert!(matches!(
        linearise(&arm, &ok, &[0.0; 4], &[0.0; 5]),
        Err(ControlError::Dimension { .. })
    ));
    assert!(matches!(
        linearise(&arm, &ok, &[0.0; 5], &[f64::INFINITY, 0.0, 0.0, 0.0, 0.0]),
        Err(ControlError::NonFinite { .. })
    ));
}
