//! Numeric IK (projected Levenberg–Marquardt): reachable targets are met inside the limits
//! (checked by FK, not by the solver's own errors); unreachable ones are typed errors, never
//! successes; the Jacobian agrees with central finite differences.

use crate::common;

use ftarm_kinematics::numeric_ik::{self, IkData, IkOptions, TaskAxes};
use ftarm_kinematics::{Chain, Joint, KinematicsError, Limits, Robot, Sirts5r};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use std::f64::consts::PI;

const SIRTS: &str = include_str!("../../../../fixtures/sirts.json");

fn robot() -> Robot {
    Robot::from_json_str(SIRTS).unwrap()
}

fn mid(chain: &Chain) -> Vec<f64> {
    chain.joints().iter().map(|j| j.limits.mid()).collect()
}

fn q_in_limits() -> impl Strategy<Value = Vec<f64>> {
    (
        0.0..180.0,
        -15.0..80.0,
        -105.0..105.0,
        -35.0..195.0,
        -360.0..360.0,
    )
        .prop_map(|(a, b, c, d, e): (f64, f64, f64, f64, f64)| {
            [a, b, c, d, e].iter().map(|v| v.to_radians()).collect()
        })
}

/// A 7R chain with arbitrary placements and axes, limits ±170°, built from 21 numbers.
fn random_7r(p: &[f64]) -> Chain {
    let joints = (0..7)
        .map(|i| {
            let v = &p[3 * i..3 * i + 3];
            Joint {
                name: format!("j{i}"),
                placement: Isometry3::from_parts(
                    Translation3::new(0.2 * v[0], 0.1 * v[1], 0.15 + 0.1 * v[2]),
                    UnitQuaternion::from_euler_angles(v[1] * 2.0, v[2], v[0] * 3.0),
                ),
                axis: Vector3::z_axis(),
                limits: Limits {
                    min: -170f64.to_radians(),
                    max: 170f64.to_radians(),
                },
            }
        })
        .collect();
    Chain::new(joints, Isometry3::translation(0.0, 0.0, 0.05))
}

#[test]
fn operating_point_pose_is_found_from_mid_limits() {
    // The pose at θe (§4.1) from the middle of the limits: FK of the answer is the pose.
    let r = robot();
    let qe: Vec<f64> = [60.0_f64, -4.0, 45.0, -31.0, 0.0]
        .iter()
        .map(|d| d.to_radians())
        .collect();
    let x = r.chain().forward(&qe).unwrap();
    let rep = numeric_ik::solve(r.chain(), &x, &mid(r.chain()), &IkOptions::default()).unwrap();
    assert!(rep.converged && rep.iterations > 0);
    let y = r.chain().forward(&rep.q).unwrap();
    assert!((y.translation.vector - x.translation.vector).norm() < 1e-6);
    assert!(y.rotation.angle_to(&x.rotation) < 1e-6);
    assert!(r.chain().within_limits(&rep.q));
}

#[test]
fn far_target_is_not_converged_with_the_best_error() {
    // A point 1.5 m from the shoulder (0, 0, R1): the tool is never farther than
    // D3 + D4 + R5 = 0.765 m from it, so the position error is at least 0.735 m.
    let r = robot();
    let target = Isometry3::translation(1.5, 0.0, 0.705);
    let opts = IkOptions {
        task: TaskAxes::Position,
        ..IkOptions::default()
    };
    match numeric_ik::solve(r.chain(), &target, &mid(r.chain()), &opts) {
        Err(KinematicsError::NotConverged {
            position_error,
            best_q,
            iterations,
            ..
        }) => {
            assert!(position_error >= 0.735 - 1e-9, "{position_error}");
            // The best configuration stretches out: the error is close to the bound.
            assert!(position_error < 0.735 + 1e-3, "{position_error}");
            assert!(r.chain().within_limits(&best_q));
            assert!(iterations > 0);
        }
        other => panic!("expected NotConverged, got {other:?}"),
    }
}

#[test]
fn bad_inputs_are_typed_errors() {
    let r = robot();
    let x = Isometry3::translation(f64::NAN, 0.0, 0.0);
    let opts = IkOptions::default();
    assert!(matches!(
        numeric_ik::solve(r.chain(), &x, &mid(r.chain()), &opts),
        Err(KinematicsError::InvalidTarget { .. })
    ));
    assert!(matches!(
        numeric_ik::solve(r.chain(), &Isometry3::identity(), &[0.0; 4], &opts),
        Err(KinematicsError::DofMismatch {
            expected: 5,
            got: 4
        })
    ));
}

proptest! {
    #![proptest_config(common::seeded(64))]

    /// Any pose the arm takes inside its limits is found again: FK(answer) = target, inside the
    /// limits, for each task (position; position + approach vector; full pose).
    #[test]
    fn reachable_targets_are_met(q in q_in_limits(), task in 0usize..3) {
        let r = robot();
        let x = r.chain().forward(&q).unwrap();
        let task = [TaskAxes::Position, TaskAxes::PositionAndAxis(Vector3::z_axis()), TaskAxes::Pose][task];
        let opts = IkOptions { task, ..IkOptions::default() };
        let rep = numeric_ik::solve(r.chain(), &x, &mid(r.chain()), &opts).unwrap();
        let y = r.chain().forward(&rep.q).unwrap();
        prop_assert!(r.chain().within_limits(&rep.q));
        prop_assert!((y.translation.vector - x.translation.vector).norm() <= 1e-6);
        match task {
            TaskAxes::Pose => prop_assert!(y.rotation.angle_to(&x.rotation) <= 1e-6),
            TaskAxes::PositionAndAxis(_) => prop_assert!(
                (y.rotation * Vector3::z()).angle(&(x.rotation * Vector3::z())) <= 1e-6
            ),
            TaskAxes::Position => {}
        }
    }

    /// Never a success outside the limits: a full pose whose every closed-form solution (§4.1,
    /// an independent computation) violates a limit makes the numeric solver fail; one with a
    /// solution inside the limits is found.
    #[test]
    fn pose_success_agrees_with_the_closed_form(q in proptest::collection::vec(-PI..PI, 5)) {
        let r = robot();
        let arm = Sirts5r::from_robot(&r).unwrap();
        let x = r.chain().forward(&q).unwrap();
        prop_assume!(x.translation.vector.xy().norm() > 1e-3);
        let inside = arm.ik_pose(&x).unwrap().within_limits().count() > 0;
        let res = numeric_ik::solve(r.chain(), &x, &mid(r.chain()), &IkOptions::default());
        match res {
            Ok(rep) => {
                prop_assert!(inside, "numeric IK succeeded where no solution is within limits: {rep:?}");
                let y = r.chain().forward(&rep.q).unwrap();
                prop_assert!((y.translation.vector - x.translation.vector).norm() <= 1e-6);
            }
            Err(KinematicsError::NotConverged { position_error, orientation_error, best_q, .. }) => {
                prop_assert!(!inside, "a solution within limits exists but was not found");
                prop_assert!(position_error > 1e-6 || orientation_error > 1e-6);
                prop_assert!(r.chain().within_limits(&best_q));
            }
            Err(e) => prop_assert!(false, "{e}"),
        }
    }

    /// Any chain: a 7R arm with arbitrary placements reaches the poses it takes.
    #[test]
    fn any_chain_reaches_its_own_poses(p in proptest::collection::vec(-1.0..1.0f64, 21), q in proptest::collection::vec(-2.5..2.5f64, 7)) {
        let chain = random_7r(&p);
        let x = chain.forward(&q).unwrap();
        let mut data = IkData::new(7);
        let rep = numeric_ik::solve_best_effort(&chain, &mut data, &x, &[0.0; 7], &IkOptions::default()).unwrap();
        prop_assert!(rep.converged, "{rep:?}");
        let y = chain.forward(&rep.q).unwrap();
        prop_assert!((y.translation.vector - x.translation.vector).norm() <= 1e-6);
        prop_assert!(y.rotation.angle_to(&x.rotation) <= 1e-6);
    }

    /// The geometric Jacobian's columns are the tool twist per unit joint rate: linear rows
    /// against central differences of the position, angular rows against central differences
    /// of the rotation (vee of Ṙ Rᵀ), step 1e-6, for the reference arm and a random 7R arm.
    #[test]
    fn jacobian_matches_central_differences(q in proptest::collection::vec(-PI..PI, 7), p in proptest::collection::vec(-1.0..1.0f64, 21)) {
        let r = robot();
        for (chain, q) in [(r.chain().clone(), &q[..5]), (random_7r(&p), &q[..])] {
            let jac = chain.jacobian(q).unwrap();
            let h = 1e-6;
            for c in 0..chain.dof() {
                let mut qp = q.to_vec();
                let mut qm = q.to_vec();
                qp[c] += h;
                qm[c] -= h;
                let xp = chain.forward(&qp).unwrap();
                let xm = chain.forward(&qm).unwrap();
                let v = (xp.translation.vector - xm.translation.vector) / (2.0 * h);
                let w = (xp.rotation * xm.rotation.inverse()).scaled_axis() / (2.0 * h);
                prop_assert!((jac.fixed_view::<3, 1>(0, c) - v).norm() < 1e-7, "column {c} linear");
                prop_assert!((jac.fixed_view::<3, 1>(3, c) - w).norm() < 1e-7, "column {c} angular");
            }
        }
    }
}
