//! Locks on every joint of the reference robot, properties over random targets and lock angles,
//! and the typed errors.

use ftarm_accommodation::{
    AccommodationError, Arm5R, Lock, LockedIk, LockedIkOptions, LockedIkRequest, Met, Priority,
    Target,
};
use ftarm_kinematics::{Chain, Robot, RobotFile};
use nalgebra::{UnitQuaternion, Vector3};
use proptest::prelude::*;

fn robot() -> Robot {
    Robot::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/sirts.json"
    ))
    .unwrap()
}

fn rad(d: [f64; 5]) -> Vec<f64> {
    d.iter().map(|x| x.to_radians()).collect()
}

fn theta_e() -> Vec<f64> {
    rad([60.0, -4.0, 45.0, -31.0, 0.0])
}

#[test]
fn locking_any_joint_at_its_operating_value_keeps_the_exact_pose() {
    // Law: if the locked joint sits where a healthy solution has it, the pose of that solution
    // is reachable, so `pose` must succeed (FK ∘ IK = identity on the pose).
    let r = robot();
    let chain = r.chain();
    let qe = theta_e();
    let target = Target::from_pose(&chain.forward(&qe).unwrap());
    let ik = LockedIk::new(chain, LockedIkOptions::default()).unwrap();
    for j in 0..5 {
        let lock = Lock {
            joint: j,
            angle: qe[j],
        };
        let sol = ik
            .solve(&LockedIkRequest::new(target, lock, Priority::Pose))
            .unwrap();
        assert_eq!(sol.met, Met::Pose, "joint {}", j + 1);
        assert!(sol.position_error < 1e-6 && sol.orientation_error < 1e-6);
        assert_eq!(sol.q[j], qe[j]);
        chain.check_limits(&sol.q).unwrap();
    }
}

#[test]
fn joint_1_locked_off_the_target_azimuth_leaves_the_off_plane_distance() {
    // Law: with θ1 locked at c the tool stays in the vertical plane at azimuth c, so the
    // position error is at least the target's distance to that plane, |−Px sin c + Py cos c|;
    // the in-plane projection of the operating point is reachable, so position first attains it.
    let r = robot();
    let chain = r.chain();
    let p = chain.forward(&theta_e()).unwrap().translation.vector;
    let target = Target::pitch_yaw(p, 10f64.to_radians(), 0.0);
    let ik = LockedIk::new(chain, LockedIkOptions::default()).unwrap();
    for c_deg in [0.0f64, 30.0, 75.0, 120.0] {
        let c = c_deg.to_radians();
        let bound = (-p.x * c.sin() + p.y * c.cos()).abs();
        let lock = Lock { joint: 0, angle: c };
        let sol = ik
            .solve(&LockedIkRequest::new(target, lock, Priority::PositionFirst))
            .unwrap();
        assert!(
            (sol.position_error - bound).abs() < 1e-7,
            "c = {c_deg}: {} vs {bound}",
            sol.position_error
        );
        let of = ik
            .solve(&LockedIkRequest::new(
                target,
                lock,
                Priority::OrientationFirst,
            ))
            .unwrap();
        assert!(of.position_error >= bound - 1e-9);
        assert!(of.orientation_error <= sol.orientation_error + 1e-9);
    }
}

#[test]
fn joint_5_locked_costs_exactly_the_yaw_gap() {
    // Law: θ5 does not move the tool point (R5 lies on its axis) and only turns s, n about a,
    // so with θ5 locked at c position first keeps the position exact, and its orientation error
    // is the yaw gap |c − yaw|: at fixed P the pitch is the only freedom, and with R_dᵀR =
    // Rz(−yaw)·B(Δpitch)·Rz(c), trace = cos δ + cos Δ·(1 + cos δ) is largest at Δ = 0.
    let r = robot();
    let chain = r.chain();
    let p = chain.forward(&theta_e()).unwrap().translation.vector;
    let target = Target::pitch_yaw(p, 10f64.to_radians(), 0.0);
    let ik = LockedIk::new(chain, LockedIkOptions::default()).unwrap();
    for c_deg in [-120.0f64, 30.0, 90.0] {
        let lock = Lock {
            joint: 4,
            angle: c_deg.to_radians(),
        };
        let gap = c_deg.abs().to_radians();
        let pf = ik
            .solve(&LockedIkRequest::new(target, lock, Priority::PositionFirst))
            .unwrap();
        assert!(pf.position_error < 1e-9, "{c_deg}");
        assert!(
            (pf.orientation_error - gap).abs() < 1e-6,
            "{c_deg}: {}",
            pf.orientation_error
        );
        // Orientation first may trade position for a smaller angle by tilting (θ1, θ234),
        // but it can never do worse than the yaw gap.
        let of = ik
            .solve(&LockedIkRequest::new(
                target,
                lock,
                Priority::OrientationFirst,
            ))
            .unwrap();
        assert!(
            of.orientation_error <= gap + 1e-9,
            "{c_deg}: {}",
            of.orientation_error
        );
    }
}

#[test]
fn joints_2_to_4_locked_numeric_matches_closed_form() {
    // Two independent computations of the same optimum: the closed form (stationary points
    // over the limit rectangle) and the numeric solver started without it.
    let r = robot();
    let chain = r.chain();
    let arm = Arm5R::from_chain(chain).unwrap();
    let opts = LockedIkOptions {
        closed_form_start: false,
        random_starts: 8,
        ..LockedIkOptions::default()
    };
    let ik = LockedIk::new(chain, opts).unwrap();
    let p = chain.forward(&theta_e()).unwrap().translation.vector;
    let target = Target::pitch_yaw(p, 10f64.to_radians(), 0.0);
    for j in 1..4 {
        let l = chain.joints()[j].limits;
        for f in [0.1, 0.35, 0.5, 0.8] {
            let lock = Lock {
                joint: j,
                angle: l.min + f * (l.max - l.min),
            };
            for prio in [Priority::PositionFirst, Priority::OrientationFirst] {
                let cf = arm.solve_locked(&target, lock, prio).unwrap();
                let sol = ik.solve(&LockedIkRequest::new(target, lock, prio)).unwrap();
                let (a, b) = match prio {
                    Priority::OrientationFirst => (
                        (sol.orientation_error, sol.position_error),
                        (cf.orientation_error, cf.position_error),
                    ),
                    _ => (
                        (sol.position_error, sol.orientation_error),
                        (cf.position_error, cf.orientation_error),
                    ),
                };
                assert!(
                    (a.0 - b.0).abs() < 1e-7,
                    "joint {} f {f} {prio:?}: {a:?} vs {b:?}",
                    j + 1
                );
                // The secondary agrees to what the primary's working slack (a thousandth of its
                // tolerance, 1e-9 m or rad) allows at a quadratic minimum: ≈ √(1e-9 / H) ~ 1e-4.
                assert!(
                    (a.1 - b.1).abs() < 1e-4,
                    "joint {} f {f} {prio:?}: {a:?} vs {b:?}",
                    j + 1
                );
            }
        }
    }
}

#[test]
fn typed_errors() {
    let r = robot();
    let chain = r.chain();
    let ik = LockedIk::new(chain, LockedIkOptions::default()).unwrap();
    let target = Target::pitch_yaw(Vector3::new(0.3, 0.52, 0.8), 0.17, 0.0);
    let req = |lock: Lock| LockedIkRequest::new(target, lock, Priority::PositionFirst);
    assert!(matches!(
        ik.solve(&req(Lock {
            joint: 5,
            angle: 0.0
        })),
        Err(AccommodationError::NoSuchJoint { joint: 5, dof: 5 })
    ));
    // Joint 4 cannot be held at −40°: its range is [−35°, 195°].
    assert!(matches!(
        ik.solve(&req(Lock {
            joint: 3,
            angle: (-40f64).to_radians()
        })),
        Err(AccommodationError::LockOutsideLimits { joint: 3, .. })
    ));
    assert!(matches!(
        ik.solve(&req(Lock {
            joint: 3,
            angle: f64::NAN
        })),
        Err(AccommodationError::LockOutsideLimits { .. })
    ));
    let mut bad = req(Lock {
        joint: 2,
        angle: 0.0,
    });
    bad.target.position.x = f64::NAN;
    assert!(matches!(
        ik.solve(&bad),
        Err(AccommodationError::InvalidInput { .. })
    ));
    let mut bad = req(Lock {
        joint: 2,
        angle: 0.0,
    });
    bad.tolerance = Some(-1.0);
    assert!(matches!(
        ik.solve(&bad),
        Err(AccommodationError::InvalidInput { .. })
    ));
    let mut bad = req(Lock {
        joint: 2,
        angle: 0.0,
    });
    bad.start = Some(vec![0.0; 4]);
    assert!(matches!(
        ik.solve(&bad),
        Err(AccommodationError::Kinematics { .. })
    ));
    let o = LockedIkOptions {
        max_step: 0.0,
        ..LockedIkOptions::default()
    };
    assert!(matches!(
        LockedIk::new(chain, o),
        Err(AccommodationError::InvalidInput { .. })
    ));
    // A far target out of reach, demanded exactly: Unreachable with the best errors.
    let far = Target::pitch_yaw(Vector3::new(2.0, 0.0, 0.8), 0.0, 0.0);
    let e = ik
        .solve(&LockedIkRequest::new(
            far,
            Lock {
                joint: 2,
                angle: 0.0,
            },
            Priority::Pose,
        ))
        .unwrap_err();
    match e {
        AccommodationError::Unreachable { position_error, .. } => assert!(position_error > 1.0),
        e => panic!("{e:?}"),
    }
}

#[test]
fn a_solver_that_runs_out_of_iterations_says_so() {
    // One iteration from a far start on a chain that is not eq. 8's (a tool offset), so there is
    // no closed-form start: no start can be stationary, the result is NotConverged.
    let mut file: RobotFile = robot().description().clone();
    file.tool =
        Some(serde_json::from_str(r#"{"xyz": [0.05, 0.0, 0.02], "rpy_deg": [0, 0, 0]}"#).unwrap());
    let r = Robot::new(file).unwrap();
    let opts = LockedIkOptions {
        max_iterations: 1,
        random_starts: 1,
        ..LockedIkOptions::default()
    };
    let ik = LockedIk::new(r.chain(), opts).unwrap();
    assert!(ik.arm_5r().is_none());
    let target = Target::pitch_yaw(Vector3::new(0.3, 0.52, 0.8), 0.17, 0.0);
    let e = ik
        .solve(&LockedIkRequest::new(
            target,
            Lock {
                joint: 2,
                angle: 0.0,
            },
            Priority::PositionFirst,
        ))
        .unwrap_err();
    assert!(
        matches!(e, AccommodationError::NotConverged { iterations: 1, .. }),
        "{e:?}"
    );
}

fn chain_q(chain: &Chain, u: &[f64]) -> Vec<f64> {
    chain
        .joints()
        .iter()
        .zip(u)
        .map(|(j, f)| j.limits.min + f * (j.limits.max - j.limits.min))
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed), ..ProptestConfig::default() })]

    /// Limits are never violated, the locked joint stays put, and the reported errors and
    /// active limits are those of the returned configuration (recomputed by FK).
    #[test]
    fn solutions_respect_limits_and_report_truthfully(
        u in proptest::collection::vec(0.0f64..1.0, 5),
        dp in proptest::collection::vec(-0.25f64..0.25, 3),
        pitch in -3.0f64..3.0, yaw in -3.0f64..3.0,
        joint in 0usize..5, f in 0.0f64..1.0, prio in 0usize..2,
    ) {
        let r = robot();
        let chain = r.chain();
        let q = chain_q(chain, &u);
        let p = chain.forward(&q).unwrap().translation.vector + Vector3::new(dp[0], dp[1], dp[2]);
        let target = Target::pitch_yaw(p, pitch, yaw);
        let l = chain.joints()[joint].limits;
        let lock = Lock { joint, angle: l.min + f * (l.max - l.min) };
        let prio = [Priority::PositionFirst, Priority::OrientationFirst][prio];
        let ik = LockedIk::new(chain, LockedIkOptions::default()).unwrap();
        // Every case converges (a seeded sweep of 3000 such cases gave no NotConverged); the
        // seed is fixed so that a regression reproduces.
        let sol = ik.solve(&LockedIkRequest::new(target, lock, prio)).unwrap();
        prop_assert!(chain.check_limits(&sol.q).is_ok());
        prop_assert_eq!(sol.q[joint], lock.angle);
        let x = chain.forward(&sol.q).unwrap();
        prop_assert!((target.position_error(&x) - sol.position_error).abs() < 1e-12);
        prop_assert!((target.orientation_error(&x) - sol.orientation_error).abs() < 1e-12);
        for a in &sol.active_limits {
            let lj = chain.joints()[a.joint].limits;
            prop_assert!((sol.q[a.joint] - lj.min).abs() < 1e-8 || (sol.q[a.joint] - lj.max).abs() < 1e-8);
            prop_assert!(a.joint != joint);
        }
        // Never worse than the closed form on the primary (when the arm is eq. 8's).
        let cf = ik.arm_5r().unwrap().solve_locked(&target, lock, prio).unwrap();
        let (mine, theirs) = match prio {
            Priority::OrientationFirst => (sol.orientation_error, cf.orientation_error),
            _ => (sol.position_error, cf.position_error),
        };
        // Ties within the tolerance are resolved by the secondary (the solver's rule).
        let tie = match prio {
            Priority::OrientationFirst => LockedIkOptions::default().orientation_tolerance,
            _ => LockedIkOptions::default().position_tolerance,
        };
        prop_assert!(mine <= theirs + tie, "{} > {}", mine, theirs);
    }

    /// FK ∘ IK = identity: a pose reached by some configuration with the lock in place is
    /// found exactly, for a lock on any joint at any angle.
    #[test]
    fn reachable_poses_are_met_exactly(
        u in proptest::collection::vec(0.02f64..0.98, 5), joint in 0usize..5,
    ) {
        let r = robot();
        let chain = r.chain();
        let q = chain_q(chain, &u);
        let x = chain.forward(&q).unwrap();
        let target = Target::from_pose(&x);
        let lock = Lock { joint, angle: q[joint] };
        let ik = LockedIk::new(chain, LockedIkOptions::default()).unwrap();
        let sol = ik.solve(&LockedIkRequest::new(target, lock, Priority::Pose)).unwrap();
        prop_assert_eq!(sol.met, Met::Pose);
        prop_assert!(chain.check_limits(&sol.q).is_ok());
    }

    /// Approach-only orientation on a general target: the reported orientation error is the
    /// angle between the tool z axis and the asked direction, and position first is never
    /// worse in position than orientation first (and vice versa).
    #[test]
    fn priorities_order_the_errors(
        u in proptest::collection::vec(0.0f64..1.0, 5),
        axis in proptest::collection::vec(-1.0f64..1.0, 3),
        joint in 1usize..4, f in 0.0f64..1.0,
    ) {
        let r = robot();
        let chain = r.chain();
        let q = chain_q(chain, &u);
        let p = chain.forward(&q).unwrap().translation.vector;
        let a = Vector3::new(axis[0], axis[1], axis[2] - 1.5);
        let target = Target::approach(p, nalgebra::Unit::new_normalize(a));
        let l = chain.joints()[joint].limits;
        let lock = Lock { joint, angle: l.min + f * (l.max - l.min) };
        let ik = LockedIk::new(chain, LockedIkOptions::default()).unwrap();
        let pf = ik.solve(&LockedIkRequest::new(target, lock, Priority::PositionFirst)).unwrap();
        let of = ik.solve(&LockedIkRequest::new(target, lock, Priority::OrientationFirst)).unwrap();
        prop_assert!(pf.position_error <= of.position_error + 1e-7);
        prop_assert!(of.orientation_error <= pf.orientation_error + 1e-7);
        let x = chain.forward(&pf.q).unwrap();
        let z = x.rotation * Vector3::z();
        prop_assert!((z.angle(&a) - pf.orientation_error).abs() < 1e-9);
        let _ = UnitQuaternion::<f64>::identity();
    }
}
