//! Friction treatments, energy, integrators, stops and the free-fall scenario of §3.2.

use crate::common;

use common::*;
use ftarm_dynamics::integrate::Rhs;
use ftarm_dynamics::scenario::{FreeFallOptions, free_fall};
use ftarm_dynamics::{
    CoulombFriction, Data, DormandPrince, DormandPrinceOptions, DynamicsError, DynamicsOptions,
    Fault, FaultEffects, FaultKind, FaultSet, Integrator, Rk4, SimOptions, SimulatedArm,
    StopOptions, actuated_forward_dynamics, gravity, simulate, state_derivative_vec, state_space,
    total_energy,
};
use proptest::prelude::*;
use std::sync::Arc;

const N: usize = 5;

fn frictionless() -> FaultSet {
    let mut f = FaultSet::new();
    for j in 0..N {
        f.push(Fault::new(
            FaultKind::ViscousScale {
                joint: j,
                factor: 0.0,
            },
            0.0,
        ));
    }
    f
}

fn energy_track(arm: &mut SimulatedArm, duration: f64, dt: f64) -> Vec<f64> {
    let model = arm.model().clone();
    let mut d = Data::new(&model);
    let mut e = vec![total_energy(&model, &mut d, arm.q(), arm.qd())];
    while arm.t() < duration - 1e-12 {
        arm.advance(&[0.0; N], dt).unwrap();
        e.push(total_energy(&model, &mut d, arm.q(), arm.qd()));
    }
    e
}

#[test]
fn below_friction_a_joint_stays_still() {
    // Joint 2 at θ = 0 with gravity 29.3 N·m and Coulomb × 100 (24 N·m): a voltage supplying
    // 15 N·m leaves a net 14.3 N·m < 24 N·m; all other joints locked. Karnopp: θ₂ does not
    // move at all. Smooth: it creeps no faster than σ·atanh(14.3/24).
    let m = model();
    let mut faults = FaultSet::new().with(Fault::new(
        FaultKind::CoulombScale {
            joint: 1,
            factor: 100.0,
        },
        0.0,
    ));
    for j in [0, 2, 3, 4] {
        faults.push(Fault::new(FaultKind::Locked { joint: j }, 0.0));
    }
    let v2 = 15.0 / m.input_gain()[1];
    let v = [0.0, v2, 0.0, 0.0, 0.0];
    for coulomb in [CoulombFriction::StickSlip, CoulombFriction::smooth()] {
        let mut o = SimOptions::default();
        o.dynamics.coulomb = coulomb;
        let mut a = SimulatedArm::new(m.clone(), &[0.0; N], &[0.0; N], faults.clone(), o).unwrap();
        for _ in 0..500 {
            a.advance(&v, 1e-3).unwrap();
        }
        let sigma = 0.01;
        let creep = sigma * (14.27f64 / 24.0).atanh();
        match coulomb {
            CoulombFriction::StickSlip => assert_eq!(a.q()[1], 0.0),
            _ => {
                assert!(
                    a.qd()[1].abs() <= creep * 1.01,
                    "creep {} > {creep}",
                    a.qd()[1]
                );
                assert!(a.q()[1].abs() <= creep * 0.5 * 1.01);
            }
        }
    }
}

#[test]
fn above_friction_a_joint_slips() {
    // Same setting with 0 V: net 29.3 N·m > 24 N·m, joint 2 falls, with both treatments.
    let m = model();
    let mut faults = FaultSet::new().with(Fault::new(
        FaultKind::CoulombScale {
            joint: 1,
            factor: 100.0,
        },
        0.0,
    ));
    for j in [0, 2, 3, 4] {
        faults.push(Fault::new(FaultKind::Locked { joint: j }, 0.0));
    }
    for coulomb in [
        CoulombFriction::StickSlip,
        CoulombFriction::smooth(),
        CoulombFriction::Sign,
    ] {
        let mut o = SimOptions::default();
        o.dynamics.coulomb = coulomb;
        let mut a = SimulatedArm::new(m.clone(), &[0.0; N], &[0.0; N], faults.clone(), o).unwrap();
        for _ in 0..200 {
            a.advance(&[0.0; N], 1e-3).unwrap();
        }
        assert!(a.q()[1] < -1e-3, "{coulomb:?}: {}", a.q()[1]);
    }
}

#[test]
fn stick_slip_single_call_holds_a_joint_below_its_level() {
    // At rest, the Karnopp friction of a joint whose other torques are below N·Fs cancels them:
    // θ̈ = 0 on that joint, and the friction torque equals minus the net other torque.
    let m = model();
    let mut d = Data::new(&m);
    let opts = DynamicsOptions::default();
    let mut e = FaultEffects::nominal(N);
    for j in 0..N {
        e.apply(
            &Fault::new(
                FaultKind::CoulombScale {
                    joint: j,
                    factor: 1e4,
                },
                0.0,
            ),
            0.0,
        );
    }
    let x = [0.2, 0.4, -0.3, 0.6, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0];
    let xd = state_derivative_vec(&m, &mut d, &opts, &x, &[0.0; N], &e).unwrap();
    assert!(xd.iter().all(|v| *v == 0.0), "{xd}");
    assert!(d.stuck.iter().all(|s| *s));
    let g = gravity(&m, &mut Data::new(&m), &x[..N]).clone();
    for j in 0..N {
        assert!((d.friction_torque[j] - g[j]).abs() < 1e-9);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn coulomb_power_is_never_positive(q in angles(N), qd in speeds(N)) {
        // Sliding friction opposes motion: θ̇_j · f_j ≤ 0 for the sign, smooth and (outside the
        // band) stick–slip models.
        let m = model();
        let mut d = Data::new(&m);
        for coulomb in [CoulombFriction::Sign, CoulombFriction::smooth(), CoulombFriction::StickSlip] {
            let opts = DynamicsOptions { coulomb, ..Default::default() };
            let mut x = q.clone();
            x.extend(&qd);
            state_derivative_vec(&m, &mut d, &opts, &x, &[0.0; N], &FaultEffects::nominal(N)).unwrap();
            for j in 0..N {
                if !d.stuck[j] {
                    prop_assert!(qd[j] * d.friction_torque[j] <= 0.0);
                }
            }
        }
    }

    #[test]
    fn fast_and_general_state_derivatives_agree(q in angles(N), qd in proptest::collection::vec(-0.02..0.02f64, N), v in proptest::collection::vec(-12.0..12.0f64, N), lock in 0usize..N) {
        // The fixed-size and general paths of ẋ = f(x, v) agree, with joints in and out of the
        // stick band, saturating voltages, a lock, a stuck amplifier and an acceleration fault.
        let fast = model();
        let general = general_model();
        let mut df = Data::new(&fast);
        let mut dg = Data::new(&general);
        let mut e = FaultEffects::nominal(N);
        e.locked[lock] = true;
        e.stuck_voltage[(lock + 1) % N] = Some(5.0);
        e.additive_acceleration[(lock + 2) % N] = 0.7;
        // Speeds in the stick band (×1) and outside it (×100).
        for (scale, coulomb) in [1.0, 100.0].into_iter().flat_map(|k| {
            [CoulombFriction::StickSlip, CoulombFriction::smooth(), CoulombFriction::Off, CoulombFriction::Sign]
                .map(|c| (k, c))
        }) {
            let mut x = q.clone();
            x.extend(qd.iter().map(|w| w * scale));
            let opts = DynamicsOptions { coulomb, ..Default::default() };
            for effects in [&FaultEffects::nominal(N), &e] {
                let a = state_derivative_vec(&fast, &mut df, &opts, &x, &v, effects).unwrap();
                let b = state_derivative_vec(&general, &mut dg, &opts, &x, &v, effects).unwrap();
                prop_assert!((&a - &b).abs().max() < 1e-9 * (1.0 + a.abs().max()), "{coulomb:?}");
                prop_assert_eq!(&df.applied_voltage, &dg.applied_voltage);
                prop_assert_eq!(&df.motor_torque, &dg.motor_torque);
                prop_assert_eq!(&df.stuck, &dg.stuck);
                prop_assert!((&df.friction_torque - &dg.friction_torque).abs().max() < 1e-9);
                prop_assert!((&df.lock_torque - &dg.lock_torque).abs().max() < 1e-9);
            }
        }
    }

    #[test]
    fn eq3_state_space_matches_the_simulated_dynamics(q in angles(N), qd in speeds(N), v in proptest::collection::vec(-10.0..10.0f64, N)) {
        // Without Coulomb friction and faults, ẋ = [[0, I], [0, −A]] x + [0; B] v + [0; −G]
        // (eq. 3) equals the simulator's ẋ; with the sign model, eq. 2 + N·Fs·sgn(θ̇).
        let m = model();
        let mut d = Data::new(&m);
        let mut x = q.clone();
        x.extend(&qd);
        let ss = state_space(&m, &mut d, &q, &qd).unwrap();
        let xd3 = ss.derivative(&x, &v, None);
        let opts = DynamicsOptions { coulomb: CoulombFriction::Off, ..Default::default() };
        let xd = state_derivative_vec(&m, &mut d, &opts, &x, &v, &FaultEffects::nominal(N)).unwrap();
        prop_assert!((&xd3 - &xd).abs().max() < 1e-9 * (1.0 + xd.abs().max()));
        let opts = DynamicsOptions { coulomb: CoulombFriction::Sign, ..Default::default() };
        let xs = state_derivative_vec(&m, &mut d, &opts, &x, &v, &FaultEffects::nominal(N)).unwrap();
        let a2 = actuated_forward_dynamics(&m, &mut d, &q, &qd, &v, true).unwrap().clone();
        prop_assert!((xs.rows(N, N) - a2).abs().max() < 1e-9 * (1.0 + xs.abs().max()));
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(8))]

    #[test]
    fn energy_is_conserved_without_friction(q in angles(N), qd in speeds(N)) {
        // Inputs 0 V, viscous and Coulomb friction off: T + V is constant to RK4 accuracy
        // (0.5 ms substeps, 1 s).
        let mut o = SimOptions::default();
        o.dynamics.coulomb = CoulombFriction::Off;
        let mut a = SimulatedArm::new(model(), &q, &qd, frictionless(), o).unwrap();
        let e = energy_track(&mut a, 1.0, 0.01);
        let scale = e.iter().map(|v| v.abs()).fold(1.0, f64::max);
        let drift = e.iter().map(|v| (v - e[0]).abs()).fold(0.0, f64::max);
        prop_assert!(drift < 1e-6 * scale, "drift {drift} J of {scale} J");
    }

    #[test]
    fn energy_never_increases_with_friction(q in angles(N), qd in speeds(N)) {
        // Inputs 0 V, nominal friction: T + V never increases (beyond integrator error) for
        // every Coulomb treatment; it strictly decreases over the run.
        for coulomb in [CoulombFriction::smooth(), CoulombFriction::StickSlip, CoulombFriction::Sign] {
            let mut o = SimOptions::default();
            o.dynamics.coulomb = coulomb;
            let mut a = SimulatedArm::new(model(), &q, &qd, FaultSet::new(), o).unwrap();
            let e = energy_track(&mut a, 1.0, 0.01);
            for w in e.windows(2) {
                prop_assert!(w[1] <= w[0] + 1e-6, "{coulomb:?}: {} → {}", w[0], w[1]);
            }
            prop_assert!(e[e.len() - 1] < e[0]);
        }
    }
}

#[test]
fn dormand_prince_conserves_energy_tightly() {
    // Adaptive DP5(4), rtol 1e-10: T + V drifts less than 1e-8 relative over 2 s of swinging.
    let mut o = SimOptions::default();
    o.dynamics.coulomb = CoulombFriction::Off;
    o.integrator = Integrator::DormandPrince(DormandPrinceOptions {
        rtol: 1e-10,
        atol: 1e-12,
        ..Default::default()
    });
    let q = [0.3, 0.5, -0.8, 1.2, 0.4];
    let qd = [1.0, -2.0, 1.5, 0.5, -1.0];
    let mut a = SimulatedArm::new(model(), &q, &qd, frictionless(), o).unwrap();
    let e = energy_track(&mut a, 2.0, 0.05);
    let drift = e.iter().map(|v| (v - e[0]).abs()).fold(0.0, f64::max);
    assert!(drift < 1e-8 * e[0].abs().max(1.0), "drift {drift}");
    assert!(a.stats().rejected < a.stats().accepted);
}

/// The arm without friction from a swinging state, integrated to t = 0.5 s by RK4 at step h.
fn rk4_final(h: f64) -> Vec<f64> {
    let mut o = SimOptions::default();
    o.dynamics.coulomb = CoulombFriction::Off;
    o.integrator = Integrator::Rk4 { max_step: h };
    let mut a = SimulatedArm::new(
        model(),
        &[0.3, 0.5, -0.8, 1.2, 0.4],
        &[1.0, -2.0, 1.5, 0.5, -1.0],
        frictionless(),
        o,
    )
    .unwrap();
    a.advance(&[0.0; N], 0.5).unwrap();
    a.state().to_vec()
}

#[test]
fn rk4_is_fourth_order_and_dormand_prince_agrees() {
    // Error(h) / Error(h/2) ≈ 2⁴ against a fine reference; DP5(4) at rtol 1e-11 matches it.
    let reference = rk4_final(1.25e-5);
    let e1 = max_abs_diff(&rk4_final(4e-3), &reference);
    let e2 = max_abs_diff(&rk4_final(2e-3), &reference);
    let ratio = e1 / e2;
    assert!((12.0..20.0).contains(&ratio), "ratio {ratio} ({e1}, {e2})");
    let mut o = SimOptions::default();
    o.dynamics.coulomb = CoulombFriction::Off;
    o.integrator = Integrator::DormandPrince(DormandPrinceOptions {
        rtol: 1e-11,
        atol: 1e-13,
        ..Default::default()
    });
    let mut a = SimulatedArm::new(
        model(),
        &[0.3, 0.5, -0.8, 1.2, 0.4],
        &[1.0, -2.0, 1.5, 0.5, -1.0],
        frictionless(),
        o,
    )
    .unwrap();
    a.advance(&[0.0; N], 0.5).unwrap();
    assert!(max_abs_diff(a.state(), &reference) < 1e-8);
}

#[test]
fn integrators_report_blow_up_and_underflow() {
    // ẋ = x² from x(0) = 1 blows up at t = 1: RK4 ends in a typed non-finite-state error (or a
    // non-finite input at a stage), DP5(4) in a step-size underflow — never a silent NaN.
    let mut f = |_t: f64, x: &[f64], xd: &mut [f64]| -> ftarm_dynamics::Result<()> {
        if !x[0].is_finite() {
            return Err(DynamicsError::NonFiniteInput {
                what: "x".into(),
                index: 0,
                value: x[0],
            });
        }
        xd[0] = x[0] * x[0];
        Ok(())
    };
    let rhs: &mut Rhs<'_> = &mut f;
    let mut x = [1.0];
    let e = Rk4::new(1)
        .integrate(rhs, 0.0, 2.0, &mut x, 0.01)
        .unwrap_err();
    assert!(matches!(e, DynamicsError::NonFiniteState { .. }), "{e}");
    let mut x = [1.0];
    let mut dp = DormandPrince::new(
        1,
        DormandPrinceOptions {
            h_min: 1e-9,
            ..Default::default()
        },
    );
    let e = dp.integrate(rhs, 0.0, 2.0, &mut x).unwrap_err();
    assert!(
        matches!(e, DynamicsError::StepUnderflow { t, .. } if t > 0.99 && t < 1.0),
        "{e}"
    );
}

#[test]
fn bad_inputs_are_typed_errors() {
    // NaN command, wrong length, dt ≤ 0, NaN initial state.
    let mut a = SimulatedArm::new(
        model(),
        &[0.0; N],
        &[0.0; N],
        FaultSet::new(),
        SimOptions::default(),
    )
    .unwrap();
    assert!(matches!(
        a.advance(&[0.0, f64::NAN, 0.0, 0.0, 0.0], 1e-3),
        Err(DynamicsError::NonFiniteInput { .. })
    ));
    assert!(matches!(
        a.advance(&[0.0; 4], 1e-3),
        Err(DynamicsError::DofMismatch { .. })
    ));
    assert!(matches!(
        a.advance(&[0.0; N], 0.0),
        Err(DynamicsError::InvalidOption { .. })
    ));
    assert!(
        SimulatedArm::new(
            model(),
            &[f64::NAN; N],
            &[0.0; N],
            FaultSet::new(),
            SimOptions::default()
        )
        .is_err()
    );
}

#[test]
fn free_fall_matches_section_3_2() {
    // §3.2 / Fig. 3: 0 V for 5 s from θ0 = 0. Nominal: joint 1 does not move, joint 2 hangs
    // within a few degrees of −90° (limits ignored, paper-notes #8), joint 4 creeps; Coulomb ×
    // 100 on joint 2: joint 2 moves far less — for both friction treatments.
    let report = free_fall(&Arc::new(model()), &paper_free_fall()).unwrap();
    assert!((report.gravity_torque_at_start - 29.27).abs() < 0.01);
    assert!((report.faulty_coulomb_level - 24.0).abs() < 1e-9);
    for friction in ["smooth", "stick_slip"] {
        let nominal = report.case(friction, false).unwrap();
        let faulty = report.case(friction, true).unwrap();
        let qn = &nominal.final_q_deg;
        let qf = &faulty.final_q_deg;
        assert!(qn[0].abs() < 1e-6 && qf[0].abs() < 1e-6, "joint 1 moved");
        assert!(
            (qn[1] + 90.0).abs() < 3.0,
            "{friction}: nominal θ2 = {}",
            qn[1]
        );
        assert!(qn[3].abs() > 1.0, "{friction}: joint 4 did not creep");
        assert!(
            qf[1].abs() < 0.5 * qn[1].abs(),
            "{friction}: faulty θ2 = {}",
            qf[1]
        );
        assert!(
            qf[1] < -1.0,
            "{friction}: faulty joint 2 must still slip (29 > 24 N·m)"
        );
        assert_eq!(nominal.series.samples.len(), 501);
        assert!((nominal.series.last().unwrap().t - 5.0).abs() < 1e-9);
    }
    // The report serialises.
    let json = serde_json::to_string(&report).unwrap();
    assert!(json.contains("stick_slip"));
}

#[test]
fn stops_keep_joints_near_their_limits() {
    // With mechanical stops, the falling joint 2 rests near its −15° limit instead of −90°
    // (penetration g/k ≈ 29/1e4 rad ≈ 0.2° at rest).
    let options = FreeFallOptions {
        stops: Some(StopOptions::default()),
        treatments: vec![CoulombFriction::StickSlip],
        duration: 2.0,
        ..paper_free_fall()
    };
    let report = free_fall(&Arc::new(model()), &options).unwrap();
    let q2 = report.case("stick_slip", false).unwrap().final_q_deg[1];
    assert!(q2 < -15.0 && q2 > -16.0, "θ2 = {q2}");
}

#[test]
fn simulate_records_at_the_output_rate() {
    // 0.1 s at 100 Hz: 11 samples at t = 0, 0.01, …, 0.1, with applied voltages and faults.
    let f = Fault::new(
        FaultKind::AmplifierStuck {
            joint: 2,
            voltage: 5.0,
        },
        0.05,
    );
    let mut a = SimulatedArm::new(
        model(),
        &[0.0; N],
        &[0.0; N],
        FaultSet::new().with(f),
        SimOptions::default(),
    )
    .unwrap();
    let s = simulate(&mut a, 0.1, 0.01, |_, _| vec![1.0; N]).unwrap();
    assert_eq!(s.samples.len(), 11);
    for (k, smp) in s.samples.iter().enumerate() {
        assert!((smp.t - 0.01 * k as f64).abs() < 1e-12);
        let stuck = smp.t >= 0.05 - 1e-12;
        assert_eq!(smp.v[2], if stuck { 5.0 } else { 1.0 }, "t = {}", smp.t);
        assert_eq!(smp.faults.len(), usize::from(stuck));
    }
}

#[test]
fn free_fall_does_not_depend_on_the_integrator() {
    // The §3.2 postures from adaptive DP5(4) (rtol 1e-6) agree with RK4's to a fraction of a
    // degree, through the stick–slip switches, for both friction treatments.
    let model = Arc::new(model());
    let rk4 = free_fall(&model, &paper_free_fall()).unwrap();
    let options = FreeFallOptions {
        integrator: Integrator::DormandPrince(DormandPrinceOptions {
            rtol: 1e-6,
            atol: 1e-8,
            ..Default::default()
        }),
        ..paper_free_fall()
    };
    let dp = free_fall(&model, &options).unwrap();
    for (a, b) in rk4.cases.iter().zip(&dp.cases) {
        let d = max_abs_diff(&a.final_q_deg, &b.final_q_deg);
        assert!(
            d < 0.5,
            "{} {}: {:?} vs {:?}",
            a.friction.name(),
            a.label,
            a.final_q_deg,
            b.final_q_deg
        );
    }
}

/// Every non-finite entry of x or v — NaN, +∞, −∞, on either the fixed-size or the general
/// path — is a typed error naming the vector and the index. (+∞ volts would otherwise be
/// clamped to the rail and pass as a valid command.)
#[test]
fn non_finite_inputs_are_named_on_both_paths() {
    for model in [model(), general_model()] {
        let mut data = Data::new(&model);
        let opts = DynamicsOptions::default();
        let effects = FaultEffects::nominal(N);
        let mut xd = [7.0; 2 * N];
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for i in 0..2 * N {
                let mut x = [0.1; 2 * N];
                x[i] = bad;
                let e = ftarm_dynamics::state_derivative(
                    &model, &mut data, &opts, &x, &[1.0; N], &effects, &mut xd,
                );
                match e {
                    Err(DynamicsError::NonFiniteInput { what, index, .. }) => {
                        assert_eq!((what.as_str(), index), ("x", i))
                    }
                    other => panic!("x[{i}] = {bad}: {other:?}"),
                }
            }
            for j in 0..N {
                let mut v = [1.0; N];
                v[j] = bad;
                let e = ftarm_dynamics::state_derivative(
                    &model,
                    &mut data,
                    &opts,
                    &[0.1; 2 * N],
                    &v,
                    &effects,
                    &mut xd,
                );
                match e {
                    Err(DynamicsError::NonFiniteInput { what, index, .. }) => {
                        assert_eq!((what.as_str(), index), ("voltage", j))
                    }
                    other => panic!("v[{j}] = {bad}: {other:?}"),
                }
            }
        }
    }
}

/// A span that is a whole number of `max_step`s up to the rounding of an accumulated time
/// takes that many steps: 1 ms ticks with 0.5 ms substeps are two substeps each, for a
/// thousand ticks from t = 0 (before the fix, (t + 1 ms) − t ≠ 1 ms gave most ticks three).
/// A span really longer than a whole number of steps still takes one more.
#[test]
fn rk4_step_count_ignores_the_rounding_of_accumulated_time() {
    let mut f = |_t: f64, _x: &[f64], xd: &mut [f64]| -> ftarm_dynamics::Result<()> {
        xd[0] = 1.0;
        Ok(())
    };
    let rhs: &mut Rhs<'_> = &mut f;
    let mut rk4 = Rk4::new(1);
    let (mut t, mut x, mut steps) = (0.0f64, [0.0], 0);
    let mut uneven = 0;
    for _ in 0..1000 {
        let t1 = t + 1e-3;
        if t1 - t != 1e-3 {
            uneven += 1;
        }
        steps += rk4.integrate(rhs, t, t1, &mut x, 5e-4).unwrap();
        t = t1;
    }
    assert!(
        uneven > 100,
        "the test needs spans that are not exactly 1 ms"
    );
    assert_eq!(steps, 2000);
    assert!((x[0] - t).abs() < 1e-12);
    assert_eq!(
        rk4.integrate(rhs, 0.0, 1.0e-3 * (1.0 + 1e-6), &mut x, 5e-4)
            .unwrap(),
        3
    );
}
