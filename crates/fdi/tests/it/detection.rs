//! The paper's case (§4.3.1, Fig. 7): amplifier 3 stuck at +5 V from t = 3 s after the move
//! θ0 → θe. Done when: detected within 20 ms of the onset and isolated to joint 3, with no
//! alarm before 3 s, noise-free and quantised, continuous and 1 ms digital.

use crate::common;

use common::*;
use ftarm_control::{Arm, Implementation};
use ftarm_fdi::{Component, DetectionRun, detection_scenario};

fn arm() -> Arm {
    Arm::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/sirts.json"
    ))
    .unwrap()
}

/// The scenario cut 50 ms after the fault (enough for the 20 ms deadline).
fn run(implementation: Implementation, quantise: bool) -> DetectionRun {
    let mut o = paper_detection(3.05);
    o.implementation = implementation;
    o.noise.quantise = quantise;
    detection_scenario(&arm(), &o).unwrap()
}

fn check(run: &DetectionRun, what: &str) {
    let r = &run.report;
    assert_eq!(r.fault_time, 3.0);
    // No alarm before the onset, on any joint, in any sample.
    assert_eq!(r.false_alarms, 0, "{what}: false alarms");
    for (t, a) in run.series.t.iter().zip(&run.series.alarm) {
        if *t < 3.0 {
            assert!(a.iter().all(|x| !x), "{what}: alarm at t = {t}");
        }
    }
    // Detected within 20 ms, isolated to the actuator of joint 3 within 20 ms.
    let delay = r.detection_delay.expect("detected");
    assert!((0.0..=0.020).contains(&delay), "{what}: delay {delay}");
    assert_eq!(r.isolated_joint, Some(3), "{what}: {:?}", r.diagnosis);
    assert_eq!(r.isolated_component, Some(Component::Actuator), "{what}");
    let iso = r.isolation_delay.expect("isolated");
    assert!(iso <= 0.020, "{what}: isolation after {iso} s");
    // The estimated fault torque is what the stuck amplifier adds, N·Kc·K·(5 V − v_cmd):
    // 8.4 N·m/V × (5 − ≈0.8) V ≈ 35 N·m, within 20 %.
    let m = r.diagnosis.unwrap().magnitude;
    assert!((28.0..=42.0).contains(&m), "{what}: magnitude {m} N·m");
}

#[test]
fn paper_fault_digital_quantised() {
    let run = run(Implementation::Discrete, true);
    check(&run, "digital, quantised");
    // The paper's residual: large during the motion, settled before the fault, large after.
    let p = &run.report.paper_residual;
    let peak = p
        .peak_before_fault_rad
        .iter()
        .fold(0.0f64, |a, v| a.max(*v));
    let after = p.max_after_fault_rad.iter().fold(0.0f64, |a, v| a.max(*v));
    assert!(
        p.transient_end_s > 0.2 && p.transient_end_s < 1.5,
        "{}",
        p.transient_end_s
    );
    // From the series directly: from 1.5 s to the fault r stays within 5 % of its peak of its
    // settled value (a constant bias: the linear model cannot explain the friction-held pose).
    let s = &run.series;
    let settled_rows: Vec<usize> = (0..s.len())
        .filter(|&i| s.t[i] >= 1.5 && s.t[i] < 3.0)
        .collect();
    for j in 0..5 {
        let lo = settled_rows
            .iter()
            .map(|&i| s.residual[i][j])
            .fold(f64::INFINITY, f64::min);
        let hi = settled_rows
            .iter()
            .map(|&i| s.residual[i][j])
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(
            hi - lo < 0.05 * peak,
            "joint {}: r varies by {} after settling",
            j + 1,
            hi - lo
        );
        assert!(lo.abs().max(hi.abs()) < 0.2 * peak);
    }
    assert!(after > 2.0 * peak, "after {after} vs peak {peak}");
    // A fixed threshold on r alarms during the motion; the scheduled one does not.
    assert!(p.fixed_false_alarms > 0);
    assert_eq!(p.adaptive_false_alarms, 0);
}

#[test]
fn paper_fault_digital_noise_free() {
    check(&run(Implementation::Discrete, false), "digital, noise-free");
}

#[test]
fn paper_fault_continuous_quantised() {
    check(
        &run(Implementation::Continuous { step: 1e-4 }, true),
        "continuous, quantised",
    );
}

#[test]
fn paper_fault_continuous_noise_free() {
    check(
        &run(Implementation::Continuous { step: 1e-4 }, false),
        "continuous, noise-free",
    );
}

#[test]
fn a_case_that_does_not_fit_the_arm_is_a_typed_error() {
    // The caller gives the whole case: a start, or a faulty joint, the arm lacks is refused,
    // naming the field, before anything is simulated.
    let arm = arm();
    let mut short = paper_detection(0.1);
    short.q0 = vec![0.0; 4];
    match detection_scenario(&arm, &short) {
        Err(ftarm_fdi::FdiError::Invalid { field, .. }) => assert_eq!(field, "q0"),
        other => panic!("expected Invalid q0, got {other:?}"),
    }
    let mut joint6 = paper_detection(0.1);
    joint6.fault = ftarm_dynamics::Fault::new(
        ftarm_dynamics::FaultKind::AmplifierStuck {
            joint: 5,
            voltage: 5.0,
        },
        0.05,
    );
    assert!(detection_scenario(&arm, &joint6).is_err());
}
