//! The closed loop on the nonlinear simulated arm: the paper's move from θ0 = 0 to θe.

use ftarm_control::{
    Arm, ClosedLoop, Implementation, IntegralChoice, IntegralOptions, LoopOptions, ScenarioOptions,
    Target, operating_point, operating_point_scenario,
};
use ftarm_dynamics::{CoulombFriction, Data, Fault, FaultKind, FaultSet, gravity};
use nalgebra::DVector;

fn arm() -> Arm {
    Arm::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/sirts.json"
    ))
    .unwrap()
}

/// The paper's move (§4.1–4.2, Fig. 5; fixtures/scenarios/operating-point.json): from θ0 = 0 to
/// the closed-form IK of its target (P = (0.30, 0.30·tan 60°, 0.80) m, pitch 10°, yaw 0°).
fn paper_move() -> ScenarioOptions {
    let (p, pitch, yaw) = ftarm_paper::target();
    ScenarioOptions::new(vec![0.0; 5], Target::Cartesian { p, pitch, yaw })
}

/// Encoder resolution 2π/(2000·N) of the coarsest joint (N = 60) [deg].
fn encoder_step_deg() -> f64 {
    360.0_f64 / (2000.0 * 60.0)
}

#[test]
fn plain_state_feedback_settles_within_the_coulomb_dead_band() {
    // Default poles: within 1° in about 0.8 s, only joint 1 above 10 V, and every joint at rest
    // inside the dead band Coulomb friction allows (predicted from the linear model), which at
    // the default poles is itself below 0.5° on every joint — so ≤ 0.5° holds whatever side a
    // joint comes to rest from.
    let arm = arm();
    let run = operating_point_scenario(&arm, &paper_move()).unwrap();
    let r = &run.report;
    let settle = r
        .settling_time_abs_s
        .expect("every joint settles within 1°");
    assert!(settle > 0.5 && settle < 0.9, "settling time {settle} s");
    assert_eq!(r.saturated_joints, vec![1], "{:?}", r.joints);
    assert!(r.joints[0].time_saturated_s < 0.05);
    let band = run
        .design
        .coulomb_dead_band(arm.model().coulomb_joint().as_slice())
        .unwrap();
    let reported = r.coulomb_dead_band_deg.as_ref().expect("reported");
    for (a, b) in reported.iter().zip(&band) {
        assert!((a - b.to_degrees()).abs() < 1e-12);
    }
    let resolution = arm.model().encoder_resolution();
    for (i, (j, b)) in r.joints.iter().zip(&band).enumerate() {
        let b = b.to_degrees();
        assert!(b <= 0.5, "joint {}: dead band {b}° above 0.5°", j.joint);
        // The loop sees θ rounded to the nearest encoder count: the rest point may move by up
        // to half a count beyond the band of the exact-measurement analysis.
        let slack = 0.5 * resolution[i].to_degrees();
        assert!(
            j.steady_state_error_deg <= b + slack,
            "joint {}: {}° outside the dead band {b}°",
            j.joint,
            j.steady_state_error_deg,
        );
        assert!(
            j.steady_state_error_deg <= 0.5,
            "joint {}: {}°",
            j.joint,
            j.steady_state_error_deg
        );
        assert!(j.overshoot_deg < 0.5);
    }
}

#[test]
fn rest_offset_is_the_static_friction_map_through_the_observer() {
    // At rest (θ̇ = 0) eq. 1 reduces to N·Kc·K·v + f = g(θ): the friction torque holding the arm
    // is f = g(θ) − N·Kc·K·v, from the dynamics crate's gravity, not from the controller. The
    // linear analysis predicts the offset θ − θe = G·f, G through the observer, whose estimate
    // is biased at rest (it does not model f); feedback on the true state would give a much
    // smaller offset. Every holding torque is within its Coulomb level.
    let arm = arm();
    let opts = ScenarioOptions {
        duration: 3.0,
        ..paper_move()
    };
    let run = operating_point_scenario(&arm, &opts).unwrap();
    let s = &run.series;
    let last = s.len() - 1;
    let (q, v) = (&s.q[last], &s.v_command[last]);
    for w in &s.qd[last] {
        assert!(w.abs() < 1e-3, "not at rest: {:?}", s.qd[last]);
    }
    let model = arm.model();
    let mut data = Data::new(model);
    let g = gravity(model, &mut data, q).clone();
    let f = DVector::from_fn(5, |i, _| g[i] - model.input_gain()[i] * v[i]);
    let level = model.coulomb_joint();
    for i in 0..5 {
        assert!(
            f[i].abs() <= 1.01 * level[i],
            "joint {}: holding torque {} N·m beyond N·Fs = {}",
            i + 1,
            f[i],
            level[i]
        );
    }
    let offset = DVector::from_fn(5, |i, _| q[i] - run.design.op.q_e[i]);
    let through = run.design.friction_offset_gain(true).unwrap() * &f;
    let direct = run.design.friction_offset_gain(false).unwrap() * &f;
    for i in 0..5 {
        assert!(
            (offset[i] - through[i]).abs().to_degrees() < 0.01,
            "joint {}: offset {}°, predicted {}°",
            i + 1,
            offset[i].to_degrees(),
            through[i].to_degrees()
        );
    }
    // Joint 3: the observer's share of the offset is large (it is why the dead band is wider
    // than state feedback on the true state would give).
    assert!(
        (through[2] - direct[2]).abs().to_degrees() > 0.1,
        "through the observer {}°, true state {}°",
        through[2].to_degrees(),
        direct[2].to_degrees()
    );
}

#[test]
fn reference_poles_leave_joint_3_at_the_edge_of_a_wider_band() {
    // The reference poles (joints 2–3 at (−12, −14)): joint 3's dead band exceeds 0.5°
    // and the overdamped approach ends near its edge — the reason the defaults are stiffer.
    let arm = arm();
    let mut opts = paper_move();
    opts.design.controller_poles = ftarm_paper::reference_controller_poles();
    let run = operating_point_scenario(&arm, &opts).unwrap();
    let band = run
        .design
        .coulomb_dead_band(arm.model().coulomb_joint().as_slice())
        .unwrap();
    let (b3, e3) = (
        band[2].to_degrees(),
        run.report.joints[2].steady_state_error_deg,
    );
    assert!(b3 > 0.5 && b3 < 0.6, "joint 3 band {b3}°");
    assert!(e3 <= b3 && e3 > 0.9 * b3, "joint 3 at {e3}°, band {b3}°");
    assert!(run.report.settling_time_abs_s.unwrap() < 0.9);
}

#[test]
fn without_coulomb_friction_the_offset_vanishes() {
    // The offset is Coulomb friction's: with it off (and exact encoders) the loop reaches θe.
    let arm = arm();
    let mut opts = paper_move();
    opts.loop_options.sim.dynamics.coulomb = CoulombFriction::Off;
    opts.loop_options.sim.quantize_encoders = false;
    opts.duration = 2.5;
    let run = operating_point_scenario(&arm, &opts).unwrap();
    assert!(
        run.report.max_steady_state_error_deg < 0.005,
        "{:?}",
        run.report.joints
    );
}

#[test]
fn integral_action_reaches_two_hundredths_of_a_degree() {
    let arm = arm();
    let mut opts = paper_move();
    opts.design.integral = IntegralChoice::On(IntegralOptions::default());
    opts.duration = 3.0;
    let run = operating_point_scenario(&arm, &opts).unwrap();
    assert!(
        run.report.max_steady_state_error_deg <= 0.02,
        "{:?}",
        run.report.joints
    );
    assert!(run.report.settling_time_abs_s.unwrap() < 0.9);
    // No dead band with integral action: the report says so rather than give a figure.
    assert!(run.report.coulomb_dead_band_deg.is_none());
}

#[test]
fn continuous_and_digital_implementations_agree() {
    // At 1 ms against 0.1 ms the trajectories differ by little.
    let arm = arm();
    let mut opts = ScenarioOptions {
        duration: 1.0,
        ..paper_move()
    };
    let d = operating_point_scenario(&arm, &opts).unwrap();
    opts.loop_options.implementation = Implementation::Continuous { step: 1e-4 };
    opts.record_every = 10;
    let c = operating_point_scenario(&arm, &opts).unwrap();
    let mut worst = 0.0_f64;
    for (r, t) in c.series.t.iter().enumerate() {
        let k = (t / 1e-3).round() as usize;
        if k >= d.series.len() {
            break;
        }
        assert!((d.series.t[k] - t).abs() < 1e-9);
        for j in 0..5 {
            worst = worst.max((d.series.q[k][j] - c.series.q[r][j]).abs());
        }
    }
    assert!(
        worst.to_degrees() < 0.2,
        "largest difference {}°",
        worst.to_degrees()
    );
}

#[test]
fn tick_api_reports_a_consistent_loop() {
    let arm = arm();
    let op = operating_point::from_joints(&arm, &ftarm_paper::q_e()).unwrap();
    let d = ftarm_control::design(&arm, &op, &Default::default()).unwrap();
    let mut cl =
        ClosedLoop::new(d, arm.model().clone(), &[0.0; 5], &LoopOptions::default()).unwrap();
    let dt = cl.dt();
    assert_eq!(dt, 1e-3);
    for k in 0..1500 {
        let t = cl.tick().unwrap();
        assert_eq!(t.k, k);
        assert!((t.t - k as f64 * dt).abs() < 1e-9);
        for j in 0..5 {
            // The observer gets the saturated command; without faults the arm applies it.
            let sat = t.v_command[j].clamp(-10.0, 10.0);
            assert_eq!(t.v_saturated[j], sat);
            assert!((t.v_applied[j] - sat).abs() < 1e-12);
            // The measurement is the true angle to within half an encoder count.
            assert!((t.y[j] - t.q[j]).abs().to_degrees() <= 0.5 * encoder_step_deg() + 1e-12);
        }
    }
    // After the transient the residual y − θ̂ is a few encoder counts at most.
    let r = cl.last().residual.amax().to_degrees();
    assert!(r < 0.05, "residual {r}°");
    assert!((cl.t() - 1.5).abs() < 1e-9);
}

#[test]
fn a_stuck_amplifier_shows_in_the_residual() {
    // §4.3.1: joint 3's amplifier stuck at +5 V from t = 1.5 s. The observer is fed the command
    // the controller believes applied, so its residual on joint 3 grows; the arm reports the
    // stuck voltage as applied.
    let arm = arm();
    let op = operating_point::from_joints(&arm, &ftarm_paper::q_e()).unwrap();
    let d = ftarm_control::design(&arm, &op, &Default::default()).unwrap();
    let opts = LoopOptions {
        faults: FaultSet::new().with(Fault::new(
            FaultKind::AmplifierStuck {
                joint: 2,
                voltage: 5.0,
            },
            1.5,
        )),
        ..LoopOptions::default()
    };
    let mut cl = ClosedLoop::new(d, arm.model().clone(), &[0.0; 5], &opts).unwrap();
    let before = cl.run(1.5, 1).unwrap();
    let r_before = before.residual.last().unwrap()[2].abs();
    let after = cl.run(0.3, 1).unwrap();
    let last = after.v_applied.last().unwrap();
    assert!((last[2] - 5.0).abs() < 1e-12);
    let r_after = after
        .residual
        .iter()
        .map(|r| r[2].abs())
        .fold(0.0, f64::max);
    assert!(
        r_after > 20.0 * r_before.max(1e-5),
        "residual before {r_before}, after {r_after}"
    );
}

#[test]
fn joint_target_and_bad_inputs() {
    let arm = arm();
    let opts = ScenarioOptions {
        target: Target::Joints(ftarm_paper::q_e().to_vec()),
        duration: 0.2,
        ..paper_move()
    };
    let run = operating_point_scenario(&arm, &opts).unwrap();
    assert_eq!(run.series.len(), 200);
    let bad_q0 = ScenarioOptions {
        q0: vec![0.0; 3],
        ..opts.clone()
    };
    assert!(operating_point_scenario(&arm, &bad_q0).is_err());
    let bad_duration = ScenarioOptions {
        duration: f64::NAN,
        ..opts.clone()
    };
    assert!(operating_point_scenario(&arm, &bad_duration).is_err());
    let mut bad_step = opts;
    bad_step.loop_options.implementation = Implementation::Continuous { step: -1.0 };
    assert!(operating_point_scenario(&arm, &bad_step).is_err());
}

/// Conditional integration: a joint whose amplifier is saturated does not integrate, so that a
/// joint held off target against a rail cannot wind up. The paper arm's design with integral
/// action (band wide enough to cover the offset), fed a measurement held 40° off θe on joint 2
/// (twice the step the paper arm's poles are sized to take within the amplifier's range):
/// the command saturates after a few samples, and from then on z₂ stays put; the same offset
/// with no rail in reach (0.01°) keeps integrating.
#[test]
fn a_saturated_joint_does_not_wind_up_its_integrator() {
    use ftarm_control::{Controller, DesignOptions, design};
    let arm = arm();
    let (p, pitch, yaw) = ftarm_paper::target();
    let op = operating_point::from_cartesian(&arm, p, pitch, yaw).unwrap();
    let opts = DesignOptions {
        integral: IntegralChoice::On(IntegralOptions {
            band: 60f64.to_radians(),
            ..IntegralOptions::default()
        }),
        ..DesignOptions::default()
    };
    let d = design(&arm, &op, &opts).unwrap();
    let run = |offset_deg: f64| {
        let mut y: Vec<f64> = op.q_e.iter().copied().collect();
        y[1] += offset_deg.to_radians();
        let mut c = Controller::new(d.clone(), Implementation::Discrete, &y).unwrap();
        let mut z = Vec::new();
        let mut saturated = Vec::new();
        for _ in 0..200 {
            c.update(&y);
            saturated.push(c.v_saturated()[1] != c.v_command()[1]);
            z.push(c.z()[1]);
        }
        (z, saturated)
    };
    let (z, sat) = run(40.0);
    let first = sat
        .iter()
        .position(|&s| s)
        .expect("a 40° offset saturates joint 2");
    assert!(sat[first..].iter().all(|&s| s), "stays saturated");
    assert!(
        z[first..].windows(2).all(|w| w[1] == w[0]),
        "z₂ moved while saturated"
    );
    let (z, sat) = run(0.01);
    assert!(sat.iter().all(|&s| !s));
    assert!(
        z[199].abs() > z[10].abs(),
        "an unsaturated joint integrates"
    );
}
