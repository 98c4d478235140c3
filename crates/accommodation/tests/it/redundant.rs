//! Redundancy used: on the 7-joint Panda one locked joint leaves six, enough for the whole tool
//! pose; on the 6-joint UR5 it leaves five, not enough, and the solver says so and falls back.
//! The reduced arm (kinematics and dynamics) and the locked-joint solver for any n and any
//! joint axis (a Panda with its axes turned at random).

use ftarm_accommodation::reconfigure::{expand, free_joints, reduce};
use ftarm_accommodation::{
    AccommodationError, Lock, LockedIk, LockedIkOptions, LockedIkRequest, Met, Priority,
    ReducedWorkspaceOptions, Target, TaskSpace, fault_tolerance, reduced_robot, reduced_workspace,
};
use ftarm_dynamics::{Data, Model, rnea};
use ftarm_kinematics::robot::Placement;
use ftarm_kinematics::workspace::{Sampling, WorkspaceOptions};
use ftarm_kinematics::{Chain, Robot};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn fixture(name: &str) -> Robot {
    Robot::from_file(format!(
        "{}/../../fixtures/robots/{name}",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

/// A configuration at fraction `u` of each joint's range.
fn at(chain: &Chain, u: &[f64]) -> Vec<f64> {
    chain
        .joints()
        .iter()
        .zip(u)
        .map(|(j, f)| {
            let l = j.limits.span();
            l.min + f * l.width()
        })
        .collect()
}

/// The same robot with every joint axis turned to a seeded random direction (any axis).
fn with_random_axes(robot: &Robot, seed: u64) -> Robot {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut file = robot.description().clone();
    for j in &mut file.joints {
        if let Placement::General(g) = &mut j.placement {
            let a: [f64; 3] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
            let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
            // The robot normalises the axis; a near-zero draw keeps z.
            if n > 0.1 {
                g.axis = a;
            }
        } else {
            panic!("the URDF import gives general placements");
        }
    }
    Robot::new(file).unwrap()
}

fn ik() -> LockedIkOptions {
    LockedIkOptions {
        random_starts: 2,
        ..LockedIkOptions::default()
    }
}

/// Issue 13's "done when", kinematic part: the Panda, joint 3 locked where a brake would have
/// stopped it (a few degrees past the operating point), priority `pose`: the tool pose of the
/// operating point is met within 1 mm and 0.1° (the solver's 1e-6 tolerances), inside the
/// limits, and the solution says so.
#[test]
fn panda_keeps_the_whole_pose_with_joint_3_locked() {
    let r = fixture("panda.json");
    assert_eq!(r.dof(), 7);
    let chain = r.chain();
    let q_e = at(chain, &[0.55, 0.6, 0.45, 0.4, 0.57, 0.6, 0.52]);
    let target = Target::from_pose(&chain.forward(&q_e).unwrap());
    let lock = Lock {
        joint: 2,
        angle: q_e[2] + 3f64.to_radians(),
    };
    let solver = LockedIk::new(chain, ik()).unwrap();
    let req = LockedIkRequest {
        start: Some(q_e.clone()),
        ..LockedIkRequest::new(target, lock, Priority::Pose)
    };
    let sol = solver.solve(&req).unwrap();
    assert_eq!(sol.met, Met::Pose);
    assert_eq!(sol.q[2], lock.angle);
    let x = chain.forward(&sol.q).unwrap();
    assert!(target.position_error(&x) < 1e-3, "{}", sol.position_error);
    assert!(target.orientation_error(&x) < 0.1f64.to_radians());
    for (j, (q, joint)) in sol.q.iter().zip(chain.joints()).enumerate() {
        assert!(joint.limits.contains(*q), "joint {} at {q}", j + 1);
    }
    // The other joints moved to make up for the lock (not the operating point itself).
    assert!(sol.q.iter().zip(&q_e).any(|(a, b)| (a - b).abs() > 1e-3));
    // Through the fallback entry point: the pose is reached, no fallback used.
    let acc = solver
        .solve_or_fall_back(&req, Priority::PositionFirst)
        .unwrap();
    assert!(acc.pose_reached && acc.pose_refused.is_none());
    assert_eq!(acc.priority, Priority::Pose);
}

/// The UR5 (6R): five joints left cannot hold six pose components in general; `pose` is an
/// `Unreachable` error carrying the best errors, and the fallback keeps its priority exactly
/// while reporting the other task's residual truthfully.
#[test]
fn ur5_cannot_keep_the_pose_and_falls_back() {
    let r = fixture("ur5.json");
    assert_eq!(r.dof(), 6);
    let chain = r.chain();
    let q_e = at(chain, &[0.55, 0.4, 0.6, 0.45, 0.55, 0.5]);
    let target = Target::from_pose(&chain.forward(&q_e).unwrap());
    let lock = Lock {
        joint: 2,
        angle: q_e[2] + 3f64.to_radians(),
    };
    let solver = LockedIk::new(chain, ik()).unwrap();
    let req = LockedIkRequest {
        start: Some(q_e.clone()),
        ..LockedIkRequest::new(target, lock, Priority::Pose)
    };
    match solver.solve(&req) {
        Err(AccommodationError::Unreachable {
            position_error,
            orientation_error,
            ..
        }) => assert!(position_error > 1e-6 || orientation_error > 1e-6),
        other => panic!("expected unreachable, got {other:?}"),
    }
    let acc = solver
        .solve_or_fall_back(&req, Priority::PositionFirst)
        .unwrap();
    assert!(!acc.pose_reached);
    assert_eq!(acc.priority, Priority::PositionFirst);
    assert!(matches!(
        acc.pose_refused,
        Some(AccommodationError::Unreachable { .. })
    ));
    assert_eq!(acc.solution.met, Met::Position);
    assert!(acc.solution.orientation_error > 1e-4);
    // The fault-tolerance measure agrees: on the pose task no single lock keeps every
    // direction on the UR5 (6×5), every lock does on the Panda at a generic configuration.
    let task = TaskSpace::Pose { length: 0.5 };
    let ft = fault_tolerance(chain, &q_e, task).unwrap();
    assert_eq!(ft.keeps_task(1e-9), vec![false; 6]);
    let p = fixture("panda.json");
    let qp = at(p.chain(), &[0.55, 0.6, 0.45, 0.4, 0.57, 0.6, 0.52]);
    let ftp = fault_tolerance(p.chain(), &qp, task).unwrap();
    assert_eq!(ftp.keeps_task(1e-6), vec![true; 7], "{:?}", ftp.per_joint);
    // Not everywhere: with θ5 = 0 joints 4 and 6 of the Panda are parallel, and a lock on
    // either leaves the other five unable to turn the tool about one axis (σ₆ = 0; checked
    // against Pinocchio in `panda_sigma6_per_lock_matches_pinocchio`).
    let mut q5 = qp.clone();
    q5[4] = 0.0;
    let ft5 = fault_tolerance(p.chain(), &q5, task).unwrap();
    let kept = ft5.keeps_task(1e-9);
    assert!(!kept[3] && !kept[5], "{:?}", ft5.per_joint);
    assert!(kept[0] && kept[2] && kept[6], "{:?}", ft5.per_joint);
}

/// The reduced workspace reports, per lock, whether the whole pose stays controllable: rank 6
/// on the Panda for every joint, at most 5 on the UR5.
#[test]
fn reduced_workspace_reports_the_pose_rank_per_joint() {
    let opts = ReducedWorkspaceOptions {
        workspace: WorkspaceOptions {
            sampling: Sampling::Random {
                samples: 2000,
                seed: 3,
            },
            voxel_size: 0.05,
        },
        rank_samples: 8,
        ..ReducedWorkspaceOptions::default()
    };
    for (name, n, pose_rank) in [("panda.json", 7, 6), ("ur5.json", 6, 5)] {
        let r = fixture(name);
        // Lock angles off the middle: at 0 the Panda's joint 2 lines joints 1 and 3 up (below).
        let locks: Vec<Lock> = (0..n)
            .map(|joint| {
                let l = r.chain().joints()[joint].limits.span();
                Lock {
                    joint,
                    angle: l.min + 0.3 * l.width(),
                }
            })
            .collect();
        let t = reduced_workspace(r.chain(), &opts, &locks).unwrap();
        for row in &t.rows {
            assert_eq!(row.pose_rank, pose_rank, "{name}: {row:?}");
            assert_eq!(row.keeps_pose(), pose_rank == 6);
            assert_eq!(row.position_rank, 3, "{name}: {row:?}");
            assert!(row.kept_fraction > 0.0 && row.kept_fraction < 1.0);
        }
    }
    // Law: the Panda's joint 2 locked at 0 puts joints 1 and 3 on one axis for good: the six
    // joints left span five pose directions at most, wherever the others are.
    let r = fixture("panda.json");
    let t = reduced_workspace(
        r.chain(),
        &opts,
        &[Lock {
            joint: 1,
            angle: 0.0,
        }],
    )
    .unwrap();
    assert_eq!(t.rows[0].pose_rank, 5);
    assert!(!t.rows[0].keeps_pose());
}

/// Law, any n and any axis: the reduced robot of a 7R chain with its axes turned at random is
/// the full arm held (tool pose and inverse dynamics on the free joints), for every joint.
#[test]
fn reduced_seven_joint_arm_with_random_axes_is_the_full_arm_held() {
    let r = with_random_axes(&fixture("panda.json"), 11);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mf = Model::new(&r).unwrap();
    let mut df = Data::new(&mf);
    for joint in 0..7 {
        let u: Vec<f64> = (0..7).map(|_| rng.random_range(0.05..0.95)).collect();
        let q = at(r.chain(), &u);
        let qd: Vec<f64> = (0..6).map(|_| rng.random_range(-1.5..1.5)).collect();
        let qdd: Vec<f64> = (0..6).map(|_| rng.random_range(-3.0..3.0)).collect();
        let lock = Lock {
            joint,
            angle: q[joint],
        };
        let red = reduced_robot(&r, lock).unwrap();
        assert_eq!(red.dof(), 6);
        let qf = reduce(&q, lock);
        let (x, xr) = (
            r.chain().forward(&q).unwrap(),
            red.chain().forward(&qf).unwrap(),
        );
        assert!((x.translation.vector - xr.translation.vector).norm() < 1e-12);
        assert!(x.rotation.angle_to(&xr.rotation) < 1e-12);
        let mr = Model::new(&red).unwrap();
        let mut dr = Data::new(&mr);
        let z = Lock { joint, angle: 0.0 };
        let tf = rnea(&mf, &mut df, &q, &expand(&qd, z), &expand(&qdd, z)).clone();
        let tr = rnea(&mr, &mut dr, &qf, &qd, &qdd).clone();
        for (i, &j) in free_joints(7, lock).iter().enumerate() {
            assert!(
                (tf[j] - tr[i]).abs() < 1e-9 * (1.0 + tf[j].abs()),
                "lock {}: joint {}: {} vs {}",
                joint + 1,
                j + 1,
                tf[j],
                tr[i]
            );
        }
    }
}

/// Law, any axis: on the randomly turned 7R chain the locked solver keeps a reachable pose
/// (the pose of a configuration with the lock already in place, started elsewhere), inside
/// the limits.
#[test]
fn locked_solver_on_a_seven_joint_arm_with_random_axes() {
    let r = with_random_axes(&fixture("panda.json"), 23);
    let chain = r.chain();
    let solver = LockedIk::new(chain, ik()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for joint in [0usize, 3, 6] {
        let u: Vec<f64> = (0..7).map(|_| rng.random_range(0.2..0.8)).collect();
        let q_true = at(chain, &u);
        let target = Target::from_pose(&chain.forward(&q_true).unwrap());
        let lock = Lock {
            joint,
            angle: q_true[joint],
        };
        let start: Vec<f64> = q_true
            .iter()
            .map(|q| q + rng.random_range(-0.15..0.15))
            .collect();
        let start = chain
            .joints()
            .iter()
            .zip(start)
            .map(|(j, q)| j.limits.clamp(q))
            .collect();
        let sol = solver
            .solve(&LockedIkRequest {
                start: Some(start),
                ..LockedIkRequest::new(target, lock, Priority::Pose)
            })
            .unwrap();
        assert_eq!(sol.met, Met::Pose, "lock {}", joint + 1);
        assert!(
            sol.q
                .iter()
                .zip(chain.joints())
                .all(|(q, j)| j.limits.contains(*q))
        );
    }
}

/// The pose-task fault-tolerance measure σ₆ per locked joint on the Panda against Pinocchio
/// (tests/reference/panda_sigma6.json, minted by tests/reference/mint_panda_sigma6.py): a
/// generic configuration, two seeded random ones, and each with θ5 = 0, where joints 4 and 6
/// are parallel and a lock on either loses one tool direction (σ₆ = 0).
#[test]
fn panda_sigma6_per_lock_matches_pinocchio() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/reference/panda_sigma6.json"
    ))
    .unwrap();
    let doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    let floats = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let length = doc["length_m"].as_f64().unwrap();
    let task = TaskSpace::Pose { length };
    let p = fixture("panda.json");
    let cases = doc["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 6);
    for c in cases {
        let name = c["name"].as_str().unwrap();
        let q = floats(&c["q"]);
        let want = floats(&c["sigma6_per_joint"]);
        let ft = fault_tolerance(p.chain(), &q, task).unwrap();
        for (k, (got, w)) in ft.per_joint.iter().zip(&want).enumerate() {
            assert!(
                (got - w).abs() < 1e-9,
                "{name}, joint {} locked: σ₆ {got} vs Pinocchio {w}",
                k + 1
            );
        }
        let h = c["sigma6_healthy"].as_f64().unwrap();
        assert!((ft.sigma_min_healthy - h).abs() < 1e-9, "{name}: {h}");
        let kept = ft.keeps_task(1e-9);
        if name.ends_with("theta5=0") {
            assert!(!kept[3] && !kept[5], "{name}: {:?}", ft.per_joint);
            assert_eq!(kept.iter().filter(|k| !**k).count(), 2, "{name}");
        } else {
            assert_eq!(kept, vec![true; 7], "{name}: {:?}", ft.per_joint);
        }
    }
}
