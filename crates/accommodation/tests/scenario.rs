//! The end-to-end accommodation scenario on the reference robot: what must hold of the run,
//! checked on the time series (not on the summary's own claims) and against the locked-joint IK
//! solved on its own.

use ftarm_accommodation::scenario::Phase;
use ftarm_accommodation::{
    Lock, LockMode, LockedIk, LockedIkOptions, LockedIkRequest, Priority, ScenarioOptions, Target,
    accommodation_scenario,
};
use ftarm_kinematics::Robot;

fn robot() -> Robot {
    Robot::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/sirts.json"
    ))
    .unwrap()
}

#[test]
fn paper_scenario_end_to_end() {
    let r = robot();
    let opts = ScenarioOptions::default();
    let run = accommodation_scenario(&r, &opts).unwrap();
    let (rep, s) = (&run.report, &run.series);
    // Detection of the stuck amplifier of joint 3, shortly after 3 s, no false alarm.
    assert_eq!(rep.detection.joint, 3);
    assert_eq!(rep.detection.false_alarms, 0);
    assert!(
        rep.detection.delay_s > 0.0 && rep.detection.delay_s < 0.05,
        "{:?}",
        rep.detection
    );
    // Law: after the power cut joint 3 receives no command; once stopped it does not move
    // (brake), and after the maintenance repositioning it sits at 0 for good.
    let k_cut = s.t.iter().position(|&t| t >= rep.power_cut_s).unwrap();
    assert!(s.v_command[k_cut..].iter().all(|v| v[2] == 0.0));
    let k_stop = s.t.iter().position(|&t| t >= rep.stopped_s).unwrap();
    assert!(s.qd[k_stop..].iter().all(|qd| qd[2].abs() < 1e-3));
    let k_hold = s.phase.iter().position(|p| *p == Phase::Hold).unwrap();
    assert!(s.q[k_hold..].iter().all(|q| q[2] == 0.0));
    // The brake stopped it close to where it was at detection (a few tenths of a degree).
    assert!((rep.braking_angle_deg - rep.angle_at_detection_deg).abs() < 2.0);
    // The alternative configuration is the locked-joint IK's, solved here independently of the
    // scenario (orientation first, joint 3 at 0, the pose of θe as target).
    let qe: Vec<f64> = rep.q_e_deg.iter().map(|d| d.to_radians()).collect();
    let target = Target::from_pose(&r.chain().forward(&qe).unwrap());
    let ik = LockedIk::new(r.chain(), LockedIkOptions::default()).unwrap();
    let sol = ik
        .solve(&LockedIkRequest::new(
            target,
            Lock {
                joint: 2,
                angle: 0.0,
            },
            Priority::OrientationFirst,
        ))
        .unwrap();
    for (a, b) in rep.alternative.q_deg.iter().zip(&sol.q) {
        assert!(
            (a - b.to_degrees()).abs() < 1e-6,
            "{:?}",
            rep.alternative.q_deg
        );
    }
    // The arm reached it: final joints within 0.05° and the tool error the IK's, to 1 mm.
    let last = s.q.last().unwrap();
    for (a, b) in last.iter().zip(&sol.q) {
        assert!((a - b).abs() < 0.05f64.to_radians(), "{last:?}");
    }
    let e_last = *s.position_error.last().unwrap();
    assert!((e_last - sol.position_error).abs() < 1e-3, "{e_last}");
    assert!(*s.orientation_error.last().unwrap() < 1e-3);
    // The task resumed after the move started, and the tool stays near the target thereafter.
    let t_res = rep.task_resumed_s.unwrap();
    assert!(
        t_res > rep.trajectory_start_s
            && t_res < rep.trajectory_start_s + rep.trajectory_duration_s + 1.0
    );
    // Limits: never violated by the true joint angles; no amplifier saturated after the fault.
    for q in &s.q {
        r.chain().check_limits(q).unwrap();
    }
    assert!(rep.limits_respected);
    let k_move = s
        .phase
        .iter()
        .position(|p| *p == Phase::Reconfiguring)
        .unwrap();
    assert!(
        s.v_command[k_move..]
            .iter()
            .flatten()
            .all(|v| v.abs() < 10.0)
    );
    // The reference is continuous (a planned trajectory, no jump) during the move.
    for w in s.q_ref[k_move..].windows(2) {
        for j in 0..5 {
            assert!((w[1][j] - w[0][j]).abs() < 1e-3);
        }
    }
    // The reduced controller has 8 states and the full arm's poles minus joint 3's pair.
    assert_eq!(rep.reduced_states, 8);
    // (The control crate's defaults, joint by joint: pair j is entries 2j and 2j + 1.)
    let full: Vec<f64> = ftarm_control::paper_controller_poles()
        .iter()
        .map(|p| p.re)
        .collect();
    let expected: Vec<f64> = full
        .iter()
        .enumerate()
        .filter(|(i, _)| i / 2 != 2)
        .map(|(_, p)| *p)
        .collect();
    assert_eq!(rep.reduced_poles, expected);
    // The CSV has one row per sample and a header.
    assert_eq!(s.to_csv(true).lines().count(), s.len() + 1);
}

#[test]
fn locked_where_braked() {
    let r = robot();
    let opts = ScenarioOptions {
        lock_mode: LockMode::WhereBraked,
        priority: Priority::PositionFirst,
        ..ScenarioOptions::default()
    };
    let run = accommodation_scenario(&r, &opts).unwrap();
    let rep = &run.report;
    assert_eq!(rep.lock_angle_deg, rep.braking_angle_deg);
    // Held near 45°, joints 2 and 4 can restore the position exactly (θe's own geometry, a
    // fraction of a degree off): position met, a small pitch error left.
    assert!(rep.alternative.position_error_m < 1e-6);
    assert!(rep.alternative.orientation_error_rad < 0.05);
    // Law: the brake holds: from the stop on, joint 3 stays at the braking angle (to the creep
    // of the stick–slip band, far below an encoder count).
    let k_stop = run
        .series
        .t
        .iter()
        .position(|&t| t >= rep.stopped_s)
        .unwrap();
    for q in &run.series.q[k_stop..] {
        assert!(
            (q[2] - rep.braking_angle_deg.to_radians()).abs() < 1e-6,
            "{}",
            q[2].to_degrees()
        );
    }
    assert!(*run.series.position_error.last().unwrap() < 1e-3);
    assert!(rep.limits_respected);
}
