//! Every fault has an effect on the simulated arm, and only where and when it should.

use crate::common;

use common::*;
use ftarm_dynamics::{
    CoulombFriction, Data, DynamicsError, Fault, FaultEffects, FaultKind, FaultSet, SimOptions,
    SimulatedArm, equilibrium_voltage, gravity, mass_matrix_actuated, state_derivative_vec,
};
use std::sync::Arc;

const N: usize = 5;

fn q_op() -> Vec<f64> {
    [60.0f64, -4.0, 45.0, -31.0, 0.0]
        .iter()
        .map(|d| d.to_radians())
        .collect()
}

fn arm(faults: FaultSet, coulomb: CoulombFriction) -> SimulatedArm {
    let mut o = SimOptions::default();
    o.dynamics.coulomb = coulomb;
    SimulatedArm::new(model(), &q_op(), &[0.0; N], faults, o).unwrap()
}

/// Voltages that hold the arm still at the operating point (friction-free equilibrium).
fn v_eq() -> Vec<f64> {
    let m = model();
    let mut d = Data::new(&m);
    equilibrium_voltage(&m, &mut d, &q_op())
        .unwrap()
        .as_slice()
        .to_vec()
}

fn run(arm: &mut SimulatedArm, v: &[f64], until: f64) {
    while arm.t() < until - 1e-12 {
        arm.advance(v, 1e-3).unwrap();
    }
}

#[test]
fn nominal_arm_holds_at_equilibrium_voltage() {
    // v_e = (N Kc K)⁻¹ g(θe) holds the arm: no motion without a fault (the reference for the
    // tests below).
    let mut a = arm(FaultSet::new(), CoulombFriction::StickSlip);
    run(&mut a, &v_eq(), 0.5);
    assert!(max_abs_diff(a.q(), &q_op()) < 1e-12, "{:?}", a.q());
}

#[test]
fn additive_torque_accelerates_its_joint_from_onset() {
    // f_d on joint 3 from t = 0.2 s: nothing moves before, and right after the onset
    // θ̈ = M⁻¹ e₃ f_d (friction off, arm at rest at equilibrium).
    let f = Fault::new(
        FaultKind::AdditiveTorque {
            joint: 2,
            torque: 3.0,
        },
        0.2,
    );
    let mut a = arm(FaultSet::new().with(f), CoulombFriction::Off);
    run(&mut a, &v_eq(), 0.2);
    assert!(max_abs_diff(a.q(), &q_op()) < 1e-12);
    let m = model();
    let mut d = Data::new(&m);
    let mut effects = FaultEffects::nominal(N);
    FaultSet::new().with(f).effects_at(0.2, &mut effects);
    let mut x = q_op();
    x.extend([0.0; N]);
    let xd =
        state_derivative_vec(&m, &mut d, &a.options().dynamics, &x, &v_eq(), &effects).unwrap();
    let mm = mass_matrix_actuated(&m, &mut d, &q_op()).clone();
    let expected = mm
        .cholesky()
        .unwrap()
        .solve(&nalgebra::DVector::from_column_slice(&[
            0.0, 0.0, 3.0, 0.0, 0.0,
        ]));
    assert!(max_abs_diff(&xd.as_slice()[N..], expected.as_slice()) < 1e-12);
    run(&mut a, &v_eq(), 0.3);
    assert!(
        a.q()[2] - q_op()[2] > 1e-4,
        "joint 3 did not move: {:?}",
        a.q()
    );
}

#[test]
fn additive_acceleration_is_eq4_literally() {
    // Eq. 4: θ̈ gains exactly K_d f_d on the faulty joint and nothing elsewhere.
    let m = model();
    let mut d = Data::new(&m);
    let opts = ftarm_dynamics::DynamicsOptions {
        coulomb: CoulombFriction::Off,
        ..Default::default()
    };
    let x: Vec<f64> = [0.3, -0.2, 0.9, 0.1, -0.4, 0.5, -0.7, 0.2, 1.1, -0.3].to_vec();
    let v = [1.0, -2.0, 0.5, 0.0, 3.0];
    let nominal =
        state_derivative_vec(&m, &mut d, &opts, &x, &v, &FaultEffects::nominal(N)).unwrap();
    let mut e = FaultEffects::nominal(N);
    e.apply(
        &Fault::new(
            FaultKind::AdditiveAcceleration {
                joint: 3,
                acceleration: 2.5,
            },
            0.0,
        ),
        0.0,
    );
    let faulty = state_derivative_vec(&m, &mut d, &opts, &x, &v, &e).unwrap();
    let diff = faulty - nominal;
    for i in 0..2 * N {
        let want = if i == N + 3 { 2.5 } else { 0.0 };
        assert!((diff[i] - want).abs() < 1e-10, "entry {i}: {}", diff[i]);
    }
}

#[test]
fn encoder_offset_and_drift_affect_measurements_only() {
    // y = C x + K_m f_m: the true state is that of the fault-free arm; the measurement reads
    // θ + offset (joint 1) and θ + rate (t − onset) (joint 4).
    let faults = FaultSet::new()
        .with(Fault::new(
            FaultKind::EncoderOffset {
                joint: 0,
                offset: 0.01,
            },
            0.1,
        ))
        .with(Fault::new(
            FaultKind::EncoderDrift {
                joint: 3,
                rate: 0.02,
            },
            0.2,
        ));
    let v = [0.5, 1.0, -1.0, 0.3, 0.0];
    let mut a = arm(faults, CoulombFriction::StickSlip);
    let mut b = arm(FaultSet::new(), CoulombFriction::StickSlip);
    run(&mut a, &v, 0.05);
    assert_eq!(a.measured_q(), a.q().to_vec());
    run(&mut a, &v, 0.5);
    run(&mut b, &v, 0.5);
    // (the faulty run's steps are split at the onsets: equal to rounding)
    assert!(max_abs_diff(a.state(), b.state()) < 1e-12);
    let y = a.measured_q();
    assert!((y[0] - a.q()[0] - 0.01).abs() < 1e-15);
    assert!((y[3] - a.q()[3] - 0.02 * 0.3).abs() < 1e-12);
    assert_eq!(y[1], a.q()[1]);
}

#[test]
fn encoder_quantisation_rounds_to_the_resolution() {
    // With quantisation on, y is an integer number of counts 2π/(2000·N).
    let o = SimOptions {
        quantize_encoders: true,
        ..Default::default()
    };
    let mut a = SimulatedArm::new(model(), &q_op(), &[0.0; N], FaultSet::new(), o).unwrap();
    let y = a.measured_q();
    let m = model();
    for i in 0..N {
        let res = std::f64::consts::TAU / (2000.0 * m.actuator(i).unwrap().gear_ratio);
        assert!((res - m.encoder_resolution()[i]).abs() < 1e-18);
        let counts = y[i] / res;
        assert!((counts - counts.round()).abs() < 1e-6);
        assert!((y[i] - a.q()[i]).abs() <= 0.5 * res + 1e-15);
    }
}

#[test]
fn coulomb_scale_multiplies_the_level_and_composes() {
    // Two ×10 faults on joint 2 act as ×100: holding torque 24 N·m at the joint.
    let mut e = FaultEffects::nominal(N);
    FaultSet::new()
        .with(Fault::new(
            FaultKind::CoulombScale {
                joint: 1,
                factor: 10.0,
            },
            0.0,
        ))
        .with(Fault::new(
            FaultKind::CoulombScale {
                joint: 1,
                factor: 10.0,
            },
            0.0,
        ))
        .effects_at(1.0, &mut e);
    assert!((e.coulomb_scale[1] - 100.0).abs() < 1e-12);
    // Effect on the arm: with 0 V from θ = 0 (gravity 29.3 N·m on joint 2), a ×200 Coulomb
    // (48 N·m) on every joint keeps the whole arm still (stick–slip).
    let mut faults = FaultSet::new();
    for j in 0..N {
        faults.push(Fault::new(
            FaultKind::CoulombScale {
                joint: j,
                factor: 200.0,
            },
            0.0,
        ));
    }
    let mut o = SimOptions::default();
    o.dynamics.coulomb = CoulombFriction::StickSlip;
    let mut a = SimulatedArm::new(model(), &[0.0; N], &[0.0; N], faults, o).unwrap();
    run(&mut a, &[0.0; N], 0.5);
    assert!(a.q().iter().all(|v| v.abs() < 1e-12), "{:?}", a.q());
}

#[test]
fn viscous_scale_changes_the_damping() {
    // θ̈ difference = M⁻¹ e_j (1 − k) N²Fv θ̇_j.
    let m = model();
    let mut d = Data::new(&m);
    let opts = ftarm_dynamics::DynamicsOptions {
        coulomb: CoulombFriction::Off,
        ..Default::default()
    };
    let x = [0.1, 0.2, 0.3, 0.4, 0.5, 0.0, 1.0, 0.0, 0.0, 0.0];
    let v = [0.0; N];
    let a0 = state_derivative_vec(&m, &mut d, &opts, &x, &v, &FaultEffects::nominal(N)).unwrap();
    let mut e = FaultEffects::nominal(N);
    e.apply(
        &Fault::new(
            FaultKind::ViscousScale {
                joint: 1,
                factor: 3.0,
            },
            0.0,
        ),
        0.0,
    );
    let a1 = state_derivative_vec(&m, &mut d, &opts, &x, &v, &e).unwrap();
    let mm = mass_matrix_actuated(&m, &mut d, &x[..N]).clone();
    let mut df = nalgebra::DVector::zeros(N);
    df[1] = -2.0 * m.viscous_joint()[1] * 1.0;
    let want = mm.cholesky().unwrap().solve(&df);
    assert!(max_abs_diff(&(a1 - a0).as_slice()[N..], want.as_slice()) < 1e-12);
}

#[test]
fn amplifier_stuck_overrides_the_command_from_onset() {
    // Paper §3.3: joint 3's amplifier stuck at +5 V from t = 0.3 s. Before: identical to the
    // nominal arm; after: the amplifier outputs 5 V whatever the command, and joint 3 leaves
    // the operating point.
    let f = Fault::new(
        FaultKind::AmplifierStuck {
            joint: 2,
            voltage: 5.0,
        },
        0.3,
    );
    let mut a = arm(FaultSet::new().with(f), CoulombFriction::StickSlip);
    let mut b = arm(FaultSet::new(), CoulombFriction::StickSlip);
    let v = v_eq();
    run(&mut a, &v, 0.3);
    run(&mut b, &v, 0.3);
    assert_eq!(a.q(), b.q());
    assert!((a.applied_voltage()[2] - v[2]).abs() < 1e-12);
    run(&mut a, &v, 0.5);
    assert_eq!(a.applied_voltage()[2], 5.0);
    assert_eq!(a.applied_voltage()[0], v[0]);
    assert!((a.q()[2] - q_op()[2]).abs() > 1e-3);
    let m = model();
    assert!((a.joint_torque()[2] - 5.0 * m.input_gain()[2]).abs() < 1e-12);
}

#[test]
fn amplifier_saturates_at_its_rails() {
    // |v| ≤ voltage_limit = 10 V, the stuck value included.
    let f = Fault::new(
        FaultKind::AmplifierStuck {
            joint: 0,
            voltage: 15.0,
        },
        0.0,
    );
    let mut a = arm(FaultSet::new().with(f), CoulombFriction::StickSlip);
    a.advance(&[0.0, 20.0, -30.0, 3.0, 0.0], 1e-3).unwrap();
    assert_eq!(a.applied_voltage(), &[10.0, 10.0, -10.0, 3.0, 0.0]);
}

#[test]
fn amplifier_gain_loss_scales_the_torque() {
    // Gain × 0.5 on joint 2: the motor torque halves, and the arm sags.
    let f = Fault::new(
        FaultKind::AmplifierGain {
            joint: 1,
            factor: 0.5,
        },
        0.0,
    );
    let mut a = arm(FaultSet::new().with(f), CoulombFriction::StickSlip);
    let v = v_eq();
    a.advance(&v, 1e-3).unwrap();
    let m = model();
    assert!((a.joint_torque()[1] - 0.5 * m.input_gain()[1] * v[1]).abs() < 1e-12);
    run(&mut a, &v, 0.3);
    assert!(
        a.q()[1] < q_op()[1] - 1e-3,
        "joint 2 did not sag: {}",
        a.q()[1]
    );
}

#[test]
fn torque_loss_drops_the_arm() {
    // Loss of torque on joint 2: no motor torque, the arm falls under gravity.
    let f = Fault::new(FaultKind::TorqueLoss { joint: 1 }, 0.1);
    let mut a = arm(FaultSet::new().with(f), CoulombFriction::StickSlip);
    let v = v_eq();
    run(&mut a, &v, 0.1);
    assert!(max_abs_diff(a.q(), &q_op()) < 1e-12);
    run(&mut a, &v, 0.4);
    assert_eq!(a.joint_torque()[1], 0.0);
    assert!(a.q()[1] < q_op()[1] - 0.01);
}

#[test]
fn locked_arm_reports_gravity_as_reaction() {
    // Every joint locked at rest with 0 V: nothing moves and each lock holds g(θ) (static
    // balance: reaction = M θ̈ − τ = g).
    let mut faults = FaultSet::new();
    for j in 0..N {
        faults.push(Fault::new(FaultKind::Locked { joint: j }, 0.0));
    }
    let mut a = arm(faults, CoulombFriction::StickSlip);
    run(&mut a, &[0.0; N], 0.2);
    assert!(max_abs_diff(a.q(), &q_op()) < 1e-15);
    let m = model();
    let mut d = Data::new(&m);
    let g = gravity(&m, &mut d, &q_op()).clone();
    for j in 0..N {
        let r = a.locked_reaction()[j].unwrap();
        assert!((r - g[j]).abs() < 1e-9, "joint {j}: {r} vs {}", g[j]);
    }
}

#[test]
fn locking_a_moving_joint_stops_it_and_keeps_the_free_momentum() {
    // A rigid lock on joint 3 engaging at t = 0.1 s while the arm moves: θ̇₃ = 0 from then on,
    // θ₃ constant, and the plastic impact conserves (M θ̇) on the free joints.
    let v: Vec<f64> = v_eq()
        .iter()
        .zip([2.0, -3.0, 4.0, 1.0, 1.0])
        .map(|(a, b)| a + b)
        .collect();
    let f = Fault::new(FaultKind::Locked { joint: 2 }, 0.1);
    let mut a = arm(FaultSet::new().with(f), CoulombFriction::Off);
    run(&mut a, &v, 0.1);
    assert!(a.qd()[2].abs() > 0.01, "{:?}", a.qd());
    let m = model();
    let mut d = Data::new(&m);
    let p_before = mass_matrix_actuated(&m, &mut d, a.q()).clone()
        * nalgebra::DVector::from_column_slice(a.qd());
    a.advance(&v, 1e-12).unwrap();
    let p_after = mass_matrix_actuated(&m, &mut d, a.q()).clone()
        * nalgebra::DVector::from_column_slice(a.qd());
    assert_eq!(a.qd()[2], 0.0);
    for i in [0, 1, 3, 4] {
        assert!((p_before[i] - p_after[i]).abs() < 1e-9, "joint {i}");
    }
    let q3 = a.q()[2];
    run(&mut a, &v, 0.4);
    assert!((a.q()[2] - q3).abs() < 1e-12);
    assert!(a.locked_reaction()[2].is_some() && a.locked_reaction()[0].is_none());
}

#[test]
fn weak_brake_slips_under_gravity_and_strong_one_holds() {
    // Joint 2 locked at θ = 0 where gravity is 29.3 N·m: a brake holding 50 N·m keeps it, one
    // holding 10 N·m lets the arm slide down; with the lock it slides slower than without.
    let run_with = |capacity: Option<f64>, locked: bool| {
        let mut faults = FaultSet::new();
        if locked {
            faults.push(Fault::new(FaultKind::Locked { joint: 1 }, 0.0));
        }
        if let Some(c) = capacity {
            faults.push(Fault::new(
                FaultKind::BrakeWeak {
                    joint: 1,
                    capacity: c,
                },
                0.0,
            ));
        }
        // Lock every other joint rigidly so joint 2 alone is in question.
        for j in [0, 2, 3, 4] {
            faults.push(Fault::new(FaultKind::Locked { joint: j }, 0.0));
        }
        let mut a = SimulatedArm::new(model(), &[0.0; N], &[0.0; N], faults, SimOptions::default())
            .unwrap();
        run(&mut a, &[0.0; N], 0.3);
        (a.q()[1], a.locked_reaction()[1])
    };
    let (q_strong, r_strong) = run_with(Some(50.0), true);
    assert!(q_strong.abs() < 1e-12);
    assert!((r_strong.unwrap() - 29.27).abs() < 0.01);
    let (q_weak, r_weak) = run_with(Some(10.0), true);
    assert!(q_weak < -0.01, "weak brake held: {q_weak}");
    // While sliding, the brake torque is its capacity plus the joint's Coulomb level.
    assert!((r_weak.unwrap() - (10.0 + 0.24)).abs() < 1e-9, "{r_weak:?}");
    let (q_free, _) = run_with(None, false);
    assert!(q_free < q_weak, "free {q_free} vs weak brake {q_weak}");
}

#[test]
fn a_strong_finite_brake_stops_a_moving_joint_and_holds_it() {
    // Joint 3 of the paper arm, moving at 1.5 rad/s, locked at t = 0 by a brake of 200 N·m:
    // its deceleration, ≈ 200/M₃₃ rad/s², changes θ̇₃ by far more than the stick band
    // (0.01 rad/s) in one 0.5 ms step, so the explicit step alone jumps over the band and the
    // joint chatters. The brake must stop it within about |θ̇₃|·M₃₃/200 s (+ a step) and then
    // hold it: the load (gravity and the other joints' coupling, well under 200 N·m) stays
    // within its capacity.
    let m = model();
    let mut d = Data::new(&m);
    let m33 = mass_matrix_actuated(&m, &mut d, &q_op())[(2, 2)];
    let capacity = 200.0;
    let step_change = capacity / m33 * 5e-4;
    assert!(
        step_change > 10.0 * 1e-2,
        "the case must defeat the band: {step_change}"
    );
    let faults = FaultSet::new()
        .with(Fault::new(FaultKind::Locked { joint: 2 }, 0.0))
        .with(Fault::new(FaultKind::BrakeWeak { joint: 2, capacity }, 0.0));
    let mut qd0 = [0.0; N];
    qd0[2] = 1.5;
    let mut a = SimulatedArm::new(m.clone(), &q_op(), &qd0, faults, SimOptions::default()).unwrap();
    let v = v_eq();
    let t_stop = 1.5 * m33 / capacity;
    run(&mut a, &v, 2.0 * t_stop + 2e-3);
    assert!(a.qd()[2].abs() < 1e-2, "still moving: {:?}", a.qd());
    let q3 = a.q()[2];
    run(&mut a, &v, 0.2);
    assert!((a.q()[2] - q3).abs() < 1e-4, "crept {} rad", a.q()[2] - q3);
    assert!(a.qd()[2].abs() < 1e-2, "{:?}", a.qd());
    let r = a.locked_reaction()[2].unwrap();
    assert!(r.abs() < capacity, "holding {r} N·m");
}

#[test]
fn fault_end_restores_the_nominal_arm() {
    // An additive torque active on [0.1, 0.2) s: its effect starts and stops there (the
    // accelerations after 0.2 s equal the nominal ones at the same state).
    let f = Fault::new(
        FaultKind::AdditiveTorque {
            joint: 0,
            torque: 5.0,
        },
        0.1,
    )
    .until(0.2);
    let mut a = arm(FaultSet::new().with(f), CoulombFriction::Off);
    run(&mut a, &v_eq(), 0.1);
    assert!(max_abs_diff(a.q(), &q_op()) < 1e-12);
    run(&mut a, &v_eq(), 0.2);
    let q1_mid = a.q()[0];
    let qd1_mid = a.qd()[0];
    assert!(qd1_mid > 0.0);
    run(&mut a, &v_eq(), 0.3);
    assert!(a.active_fault_labels().is_empty());
    // No torque any more: joint 1 (vertical axis, no gravity) coasts, slowed by viscous friction.
    assert!(a.qd()[0] < qd1_mid && a.q()[0] > q1_mid);
}

#[test]
fn onset_inside_a_step_is_split_exactly() {
    // One advance of 10 ms with an onset at 3.7 ms equals advancing 3.7 ms then 6.3 ms.
    let f = Fault::new(
        FaultKind::AmplifierStuck {
            joint: 2,
            voltage: 5.0,
        },
        0.0037,
    );
    let v = v_eq();
    let mut a = arm(FaultSet::new().with(f), CoulombFriction::Off);
    let mut b = arm(FaultSet::new().with(f), CoulombFriction::Off);
    a.advance(&v, 0.01).unwrap();
    b.advance(&v, 0.0037).unwrap();
    b.advance(&v, 0.01 - 0.0037).unwrap();
    assert!(max_abs_diff(a.state(), b.state()) < 1e-13);
    assert!((a.t() - 0.01).abs() < 1e-15);
}

#[test]
fn faults_are_validated() {
    // A fault on joint 6 of a 5-joint arm, a negative factor, a NaN value → typed errors.
    for f in [
        Fault::new(FaultKind::TorqueLoss { joint: 5 }, 0.0),
        Fault::new(
            FaultKind::CoulombScale {
                joint: 1,
                factor: -1.0,
            },
            0.0,
        ),
        Fault::new(
            FaultKind::AdditiveTorque {
                joint: 1,
                torque: f64::NAN,
            },
            0.0,
        ),
        Fault::new(FaultKind::TorqueLoss { joint: 1 }, 1.0).until(0.5),
    ] {
        let e = SimulatedArm::new(
            model(),
            &[0.0; N],
            &[0.0; N],
            FaultSet::new().with(f),
            SimOptions::default(),
        )
        .unwrap_err();
        assert!(matches!(e, DynamicsError::InvalidFault { .. }), "{e}");
    }
}

#[test]
fn fault_json_is_one_based() {
    // Files number joints from 1: {"type":"amplifier_stuck","joint":3,...} is joint index 2.
    let f: Fault =
        serde_json::from_str(r#"{"type":"amplifier_stuck","joint":3,"voltage":5.0,"onset":3.0}"#)
            .unwrap();
    assert_eq!(
        f.kind,
        FaultKind::AmplifierStuck {
            joint: 2,
            voltage: 5.0
        }
    );
    let back = serde_json::to_string(&f).unwrap();
    assert!(back.contains("\"joint\":3"), "{back}");
    assert!(serde_json::from_str::<Fault>(r#"{"type":"locked","joint":0,"onset":0}"#).is_err());
    let _ = Arc::new(model());
}
