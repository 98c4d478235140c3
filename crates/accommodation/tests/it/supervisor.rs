//! The fault-tolerant supervisor driven as a user would: their own loop (the control crate's
//! closed loop) and their own detector (a scripted one here, the fdi monitor in the xtask's
//! paper scenario). What must hold: the event log's order and times, the power cut and the
//! brake seen in the arm's state, the lock, the re-plan's truth about the pose, the arrival.

use ftarm_accommodation::supervisor::{
    Brake, Channel, ControlLoop, Detection, DetectorSample, Event, Mode, NominalLoop, Plant,
    Supervisor, SupervisorOptions,
};
use ftarm_accommodation::{
    AccommodationError, FaultDetector, LockMode, Met, Priority, Result, Target,
};
use ftarm_control::{
    Arm, ClosedLoop, DesignOptions, Implementation, LoopOptions, design, operating_point,
};
use ftarm_dynamics::{FaultSet, SimOptions};
use ftarm_kinematics::Robot;

fn robot() -> Robot {
    Robot::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/sirts.json"
    ))
    .unwrap()
}

/// A user's detector: names `joint` at time `at` (a false alarm: the arm is healthy — the
/// supervisor acts on the first alarm, true or false).
#[derive(Debug)]
struct Scripted {
    at: f64,
    joint: usize,
    samples: usize,
}

impl FaultDetector for Scripted {
    fn detect(&mut self, t: f64, y: &[f64], v: &[f64], _s: f64) -> Result<DetectorSample> {
        assert_eq!((y.len(), v.len()), (5, 5));
        self.samples += 1;
        let raised = (t >= self.at).then_some(Detection {
            channel: Channel::Innovation,
            joint: self.joint,
        });
        Ok(DetectorSample {
            alarm: raised.is_some(),
            raised,
            isolated: None,
        })
    }
}

/// The user's loop: the §4.2 design regulating at θe, healthy arm, starting there.
fn user_loop(r: &Robot) -> (ControlLoop, Vec<f64>, f64) {
    let arm = Arm::new(r.clone()).unwrap();
    let q_e = ftarm_paper::q_e().to_vec();
    let op = operating_point::from_joints(&arm, &q_e).unwrap();
    let d = design(&arm, &op, &DesignOptions::default()).unwrap();
    let opts = LoopOptions {
        implementation: Implementation::Discrete,
        sim: SimOptions::default(),
        faults: FaultSet::new(),
    };
    let cl = ClosedLoop::new(d, arm.model().clone(), &q_e, &opts).unwrap();
    let dt = cl.dt();
    (ControlLoop::new(cl, &q_e), q_e, dt)
}

#[test]
fn alarm_to_resumed_task_with_every_event_timed() {
    let r = robot();
    let (mut sys, q_e, dt) = user_loop(&r);
    let target = Target::from_pose(&r.chain().forward(&q_e).unwrap());
    let det = Scripted {
        at: 0.2,
        joint: 1,
        samples: 0,
    };
    let opts = SupervisorOptions {
        hold_time: 0.1,
        brake: Brake {
            delay: 0.02,
            capacity: Some(f64::INFINITY),
        },
        ..SupervisorOptions::default()
    };
    let mut sup = Supervisor::new(&r, target, dt, det, opts).unwrap();
    let mut modes = Vec::new();
    let mut cut_at = None;
    while !sup.events().iter().any(|e| e.name() == "arrived") {
        let tk = sup.step(&mut sys).unwrap().clone();
        if modes.last() != Some(&tk.mode) {
            modes.push(tk.mode);
        }
        if tk.mode != Mode::Monitoring {
            // Law: the cut joint gets no command, and its reference is its lock angle.
            assert_eq!(tk.v_command[1], 0.0);
            cut_at.get_or_insert(tk.t);
        }
        assert!(tk.t < 20.0, "never resumed: {:?}", sup.events());
    }
    // One period more: the supervisor keeps the arm at the alternative.
    modes.push(sup.step(&mut sys).unwrap().mode);
    modes.dedup();
    assert_eq!(
        modes,
        [
            Mode::Monitoring,
            Mode::Braking,
            Mode::Holding,
            Mode::Reconfiguring,
            Mode::Settling
        ]
    );
    let names: Vec<&str> = sup.events().iter().map(Event::name).collect();
    assert_eq!(
        names,
        [
            "fault_detected",
            "power_cut",
            "brake_engaged",
            "joint_stopped",
            "locked",
            "replanned",
            "move_ended",
            "arrived"
        ]
    );
    // Times: non-decreasing; the alarm at the end of the first period at or after 0.2 s; the
    // brake engaged its delay after the cut; the hold lasted hold_time.
    let t: Vec<f64> = sup.events().iter().map(Event::time).collect();
    assert!(t.windows(2).all(|w| w[0] <= w[1]), "{t:?}");
    assert!(t[0] >= 0.2 && t[0] <= 0.2 + 2.0 * dt, "{}", t[0]);
    assert!((t[2] - t[1] - 0.02).abs() < 1e-12);
    assert!((t[5] - t[4] - 0.1).abs() < 1.5 * dt, "{t:?}");
    assert_eq!(sup.detector().samples, ((t[0] / dt).round()) as usize);
    // Law: once stopped, the braked joint does not move (rigid brake).
    let lock = sup.locked().unwrap();
    assert_eq!(lock.joint, 1);
    let q = sys.plant().angles();
    assert!(
        (q[1] - lock.angle).abs() < 1e-9,
        "{} vs {}",
        q[1],
        lock.angle
    );
    // The 5R arm with joint 2 locked cannot keep the whole pose: the re-plan says so and
    // falls back to position first, which it meets.
    let plan = sup.plan().unwrap();
    assert!(!plan.accommodated.pose_reached);
    assert_eq!(plan.accommodated.priority, Priority::PositionFirst);
    assert!(matches!(
        plan.accommodated.pose_refused,
        Some(AccommodationError::Unreachable { .. })
    ));
    assert_eq!(plan.accommodated.solution.met, Met::Position);
    assert_eq!(plan.reduced_states, 8);
    match &sup.events()[5] {
        Event::Replanned {
            pose_reached,
            priority,
            q,
            ..
        } => {
            assert!(!pose_reached);
            assert_eq!(*priority, Priority::PositionFirst);
            assert_eq!(q, &plan.accommodated.solution.q);
        }
        e => panic!("{e:?}"),
    }
    // Arrived: every joint within the band of the alternative configuration.
    let band = sup.options().arrival_band;
    for (a, b) in q.iter().zip(&plan.accommodated.solution.q) {
        assert!((a - b).abs() <= band);
    }
}

#[test]
fn maintenance_repositioning_and_refusals() {
    let r = robot();
    // A joint without a brake (joint 1 of the paper's arm, Table 1) cannot be locked: an error
    // naming it, at the alarm.
    let (mut sys, q_e, dt) = user_loop(&r);
    let target = Target::from_pose(&r.chain().forward(&q_e).unwrap());
    let det = Scripted {
        at: 0.05,
        joint: 0,
        samples: 0,
    };
    let mut sup = Supervisor::new(&r, target, dt, det, SupervisorOptions::default()).unwrap();
    let err = loop {
        match sup.step(&mut sys) {
            Ok(_) => continue,
            Err(e) => break e,
        }
    };
    assert_eq!(err, AccommodationError::NoBrake { joint: 0 });
    assert_eq!(sup.events().len(), 1);
    // Bad options are refused up front.
    let det = Scripted {
        at: 0.0,
        joint: 2,
        samples: 0,
    };
    let bad = SupervisorOptions {
        stop_speed: -1.0,
        ..SupervisorOptions::default()
    };
    assert!(matches!(
        Supervisor::new(&r, target, dt, det, bad),
        Err(AccommodationError::InvalidInput { .. })
    ));
    // The maintenance mode: joint 3 brought back to 10° during the stop, and kept there.
    let (mut sys, _, _) = user_loop(&r);
    let det = Scripted {
        at: 0.05,
        joint: 2,
        samples: 0,
    };
    let opts = SupervisorOptions {
        lock_mode: LockMode::Original {
            angle: 10f64.to_radians(),
        },
        priority: Priority::OrientationFirst,
        hold_time: 0.05,
        ..SupervisorOptions::default()
    };
    let mut sup = Supervisor::new(&r, target, dt, det, opts).unwrap();
    while sup.plan().is_none() {
        sup.step(&mut sys).unwrap();
    }
    assert_eq!(sup.locked().unwrap().angle, 10f64.to_radians());
    assert_eq!(sys.plant().angles()[2], 10f64.to_radians());
    let plan = sup.plan().unwrap();
    assert_eq!(plan.accommodated.priority, Priority::OrientationFirst);
    assert!(plan.accommodated.solution.orientation_met);
    for _ in 0..50 {
        sup.step(&mut sys).unwrap();
    }
    assert!((sys.plant().angles()[2] - 10f64.to_radians()).abs() < 1e-9);
}

/// Any n, any axis, with the dynamics: the UR5 (6R, joint axes along y and z of their frames,
/// motors assumed) under its derived-pole controller, amplifier 3 stuck at +5 V, a detector
/// (scripted: the fdi monitor is for z axes only today) naming joint 3 10 ms later. The
/// supervisor cuts, brakes, locks where braked, redesigns the 5-joint reduced controller
/// (10 states), refuses the exact pose truthfully and falls back to position first, and the
/// arm ends within 1 mm of the position, inside its limits.
#[test]
fn ur5_end_to_end_with_a_stuck_amplifier() {
    use ftarm_dynamics::{Fault, FaultKind};
    let r = Robot::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/robots/ur5_assumed_motors.json"
    ))
    .unwrap();
    let arm = Arm::new(r.clone()).unwrap();
    let q_e: Vec<f64> = [30.0f64, -70.0, 80.0, -100.0, -90.0, 20.0]
        .iter()
        .map(|d| d.to_radians())
        .collect();
    let op = operating_point::from_joints(&arm, &q_e).unwrap();
    let d = design(&arm, &op, &DesignOptions::default()).unwrap();
    let opts = LoopOptions {
        implementation: Implementation::Discrete,
        sim: SimOptions::default(),
        faults: FaultSet::new().with(Fault::new(
            FaultKind::AmplifierStuck {
                joint: 2,
                voltage: 5.0,
            },
            0.2,
        )),
    };
    let cl = ClosedLoop::new(d, arm.model().clone(), &q_e, &opts).unwrap();
    let dt = cl.dt();
    let mut sys = ControlLoop::new(cl, &q_e);
    let target = Target::from_pose(&r.chain().forward(&q_e).unwrap());
    #[derive(Debug)]
    struct At(f64);
    impl FaultDetector for At {
        fn detect(&mut self, t: f64, _: &[f64], _: &[f64], _: f64) -> Result<DetectorSample> {
            let raised = (t >= self.0).then_some(Detection {
                channel: Channel::Torque,
                joint: 2,
            });
            Ok(DetectorSample {
                alarm: raised.is_some(),
                raised,
                isolated: None,
            })
        }
    }
    let mut sup = Supervisor::new(&r, target, dt, At(0.21), SupervisorOptions::default()).unwrap();
    let mut limits_ok = true;
    while !sup.events().iter().any(|e| e.name() == "arrived") {
        let tk = sup.step(&mut sys).unwrap().clone();
        assert!(tk.t < 15.0, "never resumed: {:?}", sup.events());
        limits_ok &= r.chain().check_limits(&sys.plant().angles()).is_ok();
    }
    assert!(limits_ok);
    let plan = sup.plan().unwrap();
    assert_eq!(plan.reduced_states, 10);
    assert!(!plan.accommodated.pose_reached);
    assert_eq!(plan.accommodated.priority, Priority::PositionFirst);
    assert_eq!(plan.accommodated.solution.met, Met::Position);
    // Let it settle, then the tool position against the target (FK of the true angles).
    for _ in 0..1000 {
        sup.step(&mut sys).unwrap();
    }
    let q = sys.plant().angles();
    let lock = sup.locked().unwrap();
    assert!((q[2] - lock.angle).abs() < 1e-6);
    let x = r.chain().forward(&q).unwrap();
    assert!(
        target.position_error(&x) < 1e-3,
        "{}",
        target.position_error(&x)
    );
}

/// A brake's holding torque: the one given, else the robot file's published
/// `brake_holding_torque`, else 70 % of the joint's stall torque N·Kc·K·V_max.
#[test]
fn the_brake_capacity_comes_from_the_options_the_file_or_the_stall_torque() {
    use ftarm_accommodation::supervisor::DEFAULT_BRAKE_STALL_FRACTION;
    use ftarm_dynamics::Model;
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/sirts.json"
    ))
    .unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["joints"][2]["actuator"]["brake_holding_torque"] = 45.0.into();
    let published = Model::new(&Robot::from_json_str(&v.to_string()).unwrap()).unwrap();
    let plain = Model::new(&robot()).unwrap();
    let unset = Brake {
        delay: 0.02,
        capacity: None,
    };
    assert_eq!(unset.capacity_for(&published, 2), 45.0);
    let stall = plain.input_gain()[2] * plain.voltage_limit()[2];
    assert_eq!(
        unset.capacity_for(&plain, 2),
        DEFAULT_BRAKE_STALL_FRACTION * stall
    );
    // The paper arm's joint 3: N·Kc·K·10 V = 84 N·m, so the rule gives 58.8 N·m.
    assert!((stall - 84.0).abs() < 1e-9, "{stall}");
    let given = Brake {
        capacity: Some(60.0),
        ..unset
    };
    assert_eq!(given.capacity_for(&published, 2), 60.0);
}
