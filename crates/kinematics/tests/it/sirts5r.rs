//! The paper's 5R arm in closed form: eq. 8 against the chain product, and the closed-form IK
//! of §4.1 against forward kinematics.

use crate::common;

use ftarm_kinematics::{Base, KinematicsError, Robot, RobotFile, Sirts5r};
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use std::f64::consts::{PI, TAU};

const SIRTS: &str = include_str!("../../../../fixtures/sirts.json");

fn robot() -> Robot {
    Robot::from_json_str(SIRTS).unwrap()
}

fn deg(v: [f64; 5]) -> [f64; 5] {
    v.map(f64::to_radians)
}

/// Smallest |a − b| over 2π shifts.
fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(TAU);
    d.min(TAU - d)
}

fn same_pose(x: &Isometry3<f64>, y: &Isometry3<f64>, tol: f64) -> bool {
    (x.translation.vector - y.translation.vector).norm() < tol
        && x.rotation.angle_to(&y.rotation) < tol
}

#[test]
fn lengths_are_extracted_from_the_reference_robot() {
    // robot.md: R1 = 0.705, D3 = 0.335, D4 = 0.330, R5 = 0.100 m.
    let arm = Sirts5r::from_robot(&robot()).unwrap();
    let l = arm.lengths();
    for (got, want) in [(l.r1, 0.705), (l.d3, 0.335), (l.d4, 0.330), (l.r5, 0.100)] {
        assert!((got - want).abs() < 1e-12, "{l:?}");
    }
    assert!((arm.limits()[3].max.to_degrees() - 195.0).abs() < 1e-12);
}

#[test]
fn standard_dh_description_is_the_same_arm() {
    // robot.md's standard-DH table describes the same arm: recognised, same lengths, same FK.
    let mut file: RobotFile = serde_json::from_str(SIRTS).unwrap();
    let rows = [
        (0.705, 0.0, 90.0),
        (0.0, 0.335, 0.0),
        (0.0, 0.330, 0.0),
        (0.0, 0.0, 90.0),
        (0.1, 0.0, 0.0),
    ];
    for (j, (d, a, alpha)) in file.joints.iter_mut().zip(rows) {
        j.placement =
            serde_json::from_value(serde_json::json!({"dh": {"d": d, "a": a, "alpha_deg": alpha}}))
                .unwrap();
    }
    let dh = Robot::new(file).unwrap();
    let arm = Sirts5r::from_robot(&dh).unwrap();
    assert!((arm.lengths().d4 - 0.330).abs() < 1e-12);
    let q = deg([60.0, -4.0, 45.0, -31.0, 0.0]);
    let x = dh.chain().forward(&q).unwrap();
    assert!(same_pose(&x, &arm.forward(&q).to_isometry(), 1e-12));
}

#[test]
fn a_different_structure_is_a_typed_error() {
    // Joint 2 made parallel to joint 1: no longer the Sirts arm.
    let mut v: serde_json::Value = serde_json::from_str(SIRTS).unwrap();
    v["joints"][1]["placement"]["mdh"]["alpha_deg"] = serde_json::json!(0);
    let r = Robot::from_json_str(&v.to_string()).unwrap();
    assert!(matches!(
        Sirts5r::from_robot(&r),
        Err(KinematicsError::StructureMismatch { .. })
    ));
    // A 4-joint chain neither.
    v["joints"].as_array_mut().unwrap().pop();
    let r = Robot::from_json_str(&v.to_string()).unwrap();
    assert!(matches!(
        Sirts5r::from_robot(&r),
        Err(KinematicsError::StructureMismatch { .. })
    ));
}

#[test]
fn operating_point_matches_robot_md() {
    // robot.md: FK(60°, −4°, 45°, −31°, 0°) → P = (0.30030, 0.52014, 0.79965) m (eq. 8).
    let arm = Sirts5r::from_robot(&robot()).unwrap();
    let p = arm.forward(&deg([60.0, -4.0, 45.0, -31.0, 0.0])).p;
    assert!(
        (p - Vector3::new(0.30030, 0.52014, 0.79965)).abs().max() < 5e-6,
        "{p}"
    );
}

#[test]
fn ik_of_the_operating_point_returns_theta_e() {
    // §4.1: P from θe, pitch 10°, yaw 0° → θe among the solutions, and the paper's choice
    // (base front, θ3 > 0) is θe itself.
    let r = robot();
    let arm = Sirts5r::from_robot(&r).unwrap();
    let qe = deg([60.0, -4.0, 45.0, -31.0, 0.0]);
    let p = r.chain().forward(&qe).unwrap().translation.vector;
    let sols = arm.ik(&p, 10f64.to_radians(), 0.0).unwrap();
    assert_eq!(sols.solutions.len(), 4, "{sols:#?}");
    let close = |q: &[f64; 5]| q.iter().zip(&qe).all(|(a, b)| (a - b).abs() < 1e-9);
    assert!(sols.solutions.iter().any(|s| close(&s.q)));
    let paper = sols.paper_choice().unwrap();
    assert!(close(&paper.q), "{paper:?}");
    assert!(paper.within_limits);
    assert_eq!(paper.base, Base::Front);
    assert_eq!(sols.solutions.iter().filter(|s| s.paper_choice).count(), 1);
    // θ1 = 240° (or −120°) is outside joint 1's [0°, 180°]: the back branch is flagged.
    for s in sols.solutions.iter().filter(|s| s.base == Base::Back) {
        assert!(!s.within_limits && s.violations.contains(&0), "{s:?}");
    }
}

#[test]
fn unreachable_position_reports_the_distance_outside_the_annulus() {
    // P 2 m up the base axis + 0.705: the wrist centre is (2 − 0.1·cos 0 …) far outside D3 + D4.
    let arm = Sirts5r::from_robot(&robot()).unwrap();
    let p = Vector3::new(1.5, 0.0, 0.705);
    // With pitch 90° the approach is horizontal: wrist centre at (1.4, 0, 0.705), 1.4 m from the
    // shoulder, so it lies 1.4 − (0.335 + 0.330) = 0.735 m outside.
    match arm.ik(&p, PI / 2.0, 0.0) {
        Err(KinematicsError::Unreachable { position_error, .. }) => {
            assert!((position_error - 0.735).abs() < 1e-12, "{position_error}")
        }
        other => panic!("expected Unreachable, got {other:?}"),
    }
    // Inside the inner radius |D3 − D4| = 5 mm: wrist centre on the shoulder.
    let p = Vector3::new(0.1, 0.0, 0.705);
    match arm.ik(&p, PI / 2.0, 0.0) {
        Err(KinematicsError::Unreachable { position_error, .. }) => {
            assert!((position_error - 0.005).abs() < 1e-12, "{position_error}")
        }
        other => panic!("expected Unreachable, got {other:?}"),
    }
    assert!(matches!(
        arm.ik(&Vector3::new(f64::NAN, 0.0, 0.0), 0.0, 0.0),
        Err(KinematicsError::InvalidTarget { .. })
    ));
}

#[test]
fn orientation_out_of_the_arm_plane_is_unreachable() {
    // A pose reached at θe, then turned 0.01 rad about the vertical through P: the approach
    // vector leaves the plane through P and the base axis, which no 5R configuration allows.
    let r = robot();
    let arm = Sirts5r::from_robot(&r).unwrap();
    let x = r
        .chain()
        .forward(&deg([60.0, -4.0, 45.0, -31.0, 0.0]))
        .unwrap();
    let turned = Isometry3::from_parts(
        x.translation,
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.01) * x.rotation,
    );
    match arm.ik_pose(&turned) {
        Err(KinematicsError::Unreachable {
            orientation_error, ..
        }) => {
            assert!(
                orientation_error > 1e-3 && orientation_error < 0.011,
                "{orientation_error}"
            )
        }
        other => panic!("expected Unreachable, got {other:?}"),
    }
}

fn any_q() -> impl Strategy<Value = [f64; 5]> {
    proptest::array::uniform5(-PI..PI)
}

fn q_in_limits() -> impl Strategy<Value = [f64; 5]> {
    (
        0.0..180.0,
        -15.0..80.0,
        -105.0..105.0,
        -35.0..195.0,
        -360.0..360.0,
    )
        .prop_map(|(a, b, c, d, e): (f64, f64, f64, f64, f64)| deg([a, b, c, d, e]))
}

proptest! {
    #![proptest_config(common::seeded(128))]

    /// Eq. 8 (s, n, a, P) equals the product of the five MDH transforms, for any angles.
    #[test]
    fn eq8_equals_the_chain_product(q in any_q()) {
        let r = robot();
        let arm = Sirts5r::from_robot(&r).unwrap();
        let x = r.chain().forward(&q).unwrap();
        let e = arm.forward(&q);
        let rot = x.rotation.to_rotation_matrix().into_inner();
        prop_assert!((rot.column(0) - e.s).norm() < 1e-12);
        prop_assert!((rot.column(1) - e.n).norm() < 1e-12);
        prop_assert!((rot.column(2) - e.a).norm() < 1e-12);
        prop_assert!((x.translation.vector - e.p).norm() < 1e-12);
    }

    /// FK ∘ IK = identity: every closed-form solution of FK(q) reaches FK(q) (checked with the
    /// chain product, not eq. 8), and q itself is among them (up to 2π).
    #[test]
    fn fk_of_every_ik_solution_is_the_target(q in q_in_limits()) {
        let r = robot();
        let arm = Sirts5r::from_robot(&r).unwrap();
        let x = r.chain().forward(&q).unwrap();
        // Keep away from the wrist-on-axis singularity where θ1 is undetermined.
        let w = x.translation.vector - 0.1 * (x.rotation * Vector3::z());
        prop_assume!(x.translation.vector.xy().norm() > 1e-6 && w.xy().norm() > 1e-6);
        let sols = arm.ik_pose(&x).unwrap();
        prop_assert!(!sols.solutions.is_empty());
        for s in &sols.solutions {
            let y = r.chain().forward(&s.q).unwrap();
            prop_assert!(same_pose(&x, &y, 1e-9), "{s:?}");
            prop_assert_eq!(s.within_limits, r.chain().within_limits(&s.q));
        }
        let found = sols.solutions.iter().any(|s| s.q.iter().zip(&q).all(|(a, b)| angle_diff(*a, *b) < 1e-7));
        prop_assert!(found, "q = {:?} not among {:#?}", q, sols.solutions);
    }

    /// Position + pitch + yaw in: every solution puts the tool at P with the approach vector of
    /// eq. 8 for θ1 = atan2(Py, Px) and the requested pitch; the front branch has θ234 = pitch
    /// and θ5 = yaw, the back branch θ234 = −pitch and θ5 = yaw + 180°.
    #[test]
    fn position_pitch_yaw_are_met(q in q_in_limits(), pitch in -PI..PI, yaw in -PI..PI) {
        let r = robot();
        let arm = Sirts5r::from_robot(&r).unwrap();
        let p = r.chain().forward(&q).unwrap().translation.vector;
        prop_assume!(p.xy().norm() > 1e-6);
        let t1 = p.y.atan2(p.x);
        let a = Vector3::new(pitch.sin() * t1.cos(), pitch.sin() * t1.sin(), -pitch.cos());
        match arm.ik(&p, pitch, yaw) {
            Ok(sols) => {
                for s in &sols.solutions {
                    let y = r.chain().forward(&s.q).unwrap();
                    prop_assert!((y.translation.vector - p).norm() < 1e-9);
                    prop_assert!((y.rotation * Vector3::z() - a).norm() < 1e-9);
                    let t234 = s.q[1] + s.q[2] + s.q[3];
                    let (want_pitch, want_yaw) = match s.base { Base::Front => (pitch, yaw), Base::Back => (-pitch, yaw + PI) };
                    prop_assert!(angle_diff(t234, want_pitch) < 1e-9 && angle_diff(s.q[4], want_yaw) < 1e-9);
                }
            }
            Err(KinematicsError::Unreachable { position_error, .. }) => {
                // The wrist centre W = P − R5·a is then more than D3 + D4 from the shoulder or
                // nearer than |D3 − D4| (independent of the IK's own arithmetic).
                let w = p - 0.1 * a - Vector3::new(0.0, 0.0, 0.705);
                let d = w.norm();
                prop_assert!(!(0.005..=0.665).contains(&d), "d = {}", d);
                prop_assert!(((d - 0.665).max(0.005 - d) - position_error).abs() < 1e-9);
            }
            Err(e) => prop_assert!(false, "{e}"),
        }
    }
}
