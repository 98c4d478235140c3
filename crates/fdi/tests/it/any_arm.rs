//! Issue 13, "Done when", detection part: on the UR5 (6R) and the xArm7 (7R), from their URDFs
//! with (assumed) motor data, a detection run with no controller and no detector settings —
//! the fdi crate's defaults for the arm — after the move to a joint-space operating point:
//! the amplifier of joint 3 stuck at +5 V from t = 3 s is detected within 20 ms and isolated to
//! joint 3's actuator, with no false alarm, encoders quantised. And a small campaign on the 7R
//! arm: no failed run, no false alarm.

use crate::common;

use common::*;
use ftarm_control::{Arm, scenario::Target};
use ftarm_fdi::{
    CampaignSetup, Component, DetectionOptions, DetectionRun, FaultFamily, FaultKind, Monitor,
    MonitorOptions, NoiseOptions, detection_scenario,
};
use ftarm_kinematics::Robot;

/// The robot files with assumed motor data (URDF unchanged, see their notes).
fn arm(file: &str) -> Arm {
    let path = format!(
        "{}/../../fixtures/robots/{file}",
        env!("CARGO_MANIFEST_DIR")
    );
    Arm::new(Robot::from_file(&path).unwrap()).unwrap()
}

fn ur5() -> Arm {
    arm("ur5_assumed_motors.json")
}
fn xarm7() -> Arm {
    arm("xarm7_assumed_motors.json")
}

/// Operating points well inside the limits, away from singular configurations [deg].
const UR5_QE_DEG: [f64; 6] = [20.0, -30.0, 45.0, -20.0, 30.0, 0.0];
const XARM7_QE_DEG: [f64; 7] = [20.0, 15.0, -20.0, 60.0, 10.0, 40.0, 0.0];

fn detect(arm: &Arm, q_e_deg: &[f64]) -> DetectionRun {
    let o = DetectionOptions::new(
        vec![0.0; arm.dof()],
        Target::Joints(q_e_deg.iter().map(|d| d.to_radians()).collect()),
        joint3_stuck_at_3s(),
        3.05,
    );
    assert!(o.design.is_none() && o.monitor.is_none() && o.noise.quantise);
    detection_scenario(arm, &o).unwrap()
}

fn check(run: &DetectionRun, what: &str) {
    let r = &run.report;
    assert_eq!(r.false_alarms, 0, "{what}: false alarms");
    for (t, a) in run.series.t.iter().zip(&run.series.alarm) {
        if *t < 3.0 {
            assert!(a.iter().all(|x| !x), "{what}: alarm at t = {t}");
        }
    }
    let delay = r.detection_delay.expect("detected");
    assert!((0.0..=0.020).contains(&delay), "{what}: delay {delay}");
    assert_eq!(r.isolated_joint, Some(3), "{what}: {:?}", r.diagnosis);
    assert_eq!(r.isolated_component, Some(Component::Actuator), "{what}");
    let iso = r.isolation_delay.expect("isolated");
    assert!(iso <= 0.020, "{what}: isolation delay {iso}");
    // The arm did make its move to the operating point before the fault: at 2.9 s every joint
    // is within half of its move of θe (the default design has no integral action, so
    // Coulomb friction and the derived poles' stiffness leave up to ~6° on the xArm7's joint 3).
    let k = run.series.t.iter().position(|t| *t >= 2.9).unwrap();
    let q0 = &run.series.theta[0];
    for (j, (q, qe)) in run.series.theta[k].iter().zip(&r.q_e).enumerate() {
        let moved = (qe - q0[j]).abs();
        assert!(
            (q - qe).abs() <= 0.5 * moved + 0.5f64.to_radians(),
            "{what}: joint {} at {:.3}° for θe = {:.3}°",
            j + 1,
            q.to_degrees(),
            qe.to_degrees()
        );
    }
}

#[test]
fn ur5_stuck_amplifier_3_is_detected_and_isolated_with_the_defaults() {
    let arm = ur5();
    assert_eq!(arm.dof(), 6);
    check(&detect(&arm, &UR5_QE_DEG), "UR5");
}

#[test]
fn xarm7_stuck_amplifier_3_is_detected_and_isolated_with_the_defaults() {
    let arm = xarm7();
    assert_eq!(arm.dof(), 7);
    check(&detect(&arm, &XARM7_QE_DEG), "xArm7");
}

#[test]
fn the_monitor_is_sized_on_the_arm() {
    // Runtime sizes: 2n channels, n-joint samples; a wrong-length measurement is an error.
    for arm in [ur5(), xarm7()] {
        let n = arm.dof();
        let noise = NoiseOptions::default();
        let opts = MonitorOptions::for_model(arm.model(), &noise).unwrap();
        assert_eq!(opts.channel_rules(n).unwrap().len(), 2 * n);
        let mut m = Monitor::new(arm.model(), 1e-3, &noise, &opts).unwrap();
        let q = vec![0.1; n];
        m.reset(&q, &vec![0.0; n]).unwrap();
        let s = m.step(0.0, &q, &vec![0.0; n], 0.0).unwrap();
        assert_eq!((s.tau_f.len(), s.torque_alarm.len()), (n, n));
        assert!(m.step(1e-3, &q[1..], &vec![0.0; n], 0.0).is_err());
    }
}

#[test]
fn a_small_campaign_on_the_7r_arm_has_no_failed_run_and_no_false_alarm() {
    let arm = xarm7();
    let mut spec = reference_campaign(20, 3);
    spec.operating_point_deg = Some(XARM7_QE_DEG.to_vec());
    spec.controller = None; // the paper arm's poles are for five joints: the arm's defaults
    let all: Vec<usize> = (0..7).collect();
    for f in &mut spec.families {
        f.joints = all.clone();
    }
    spec.families
        .retain(|f: &FaultFamily| f.kind != FaultKind::ActuatorGainLoss);
    spec.calibration.runs = 4;
    spec.duration_s = 0.6;
    for f in &mut spec.families {
        f.onset_s = [0.2, 0.4];
    }
    let setup = CampaignSetup::new(&arm, &spec, None).unwrap();
    let (_, monitor) = setup.calibrate(&spec.calibration).unwrap();
    let setup = setup.with_monitor(monitor);
    for id in 0..spec.runs {
        let run = spec.run_for(id, 7);
        assert_eq!(run.start_offset_rad.len(), 7);
        let r = setup.simulate(&run).unwrap();
        assert!(r.error.is_none(), "run {id}: {:?}", r.error);
        assert_eq!(r.false_alarms, 0, "run {id}");
    }
}
