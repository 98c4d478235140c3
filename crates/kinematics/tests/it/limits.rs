//! Joint limits (eq. 7, closed intervals): checks name the joint, every violation is listed,
//! 2π-equivalents inside the limits are found, projection clamps.

use ftarm_kinematics::{KinematicsError, Limits, Robot};
use std::f64::consts::{PI, TAU};

const SIRTS: &str = include_str!("../../../../fixtures/sirts.json");

fn deg(v: &[f64]) -> Vec<f64> {
    v.iter().map(|d| d.to_radians()).collect()
}

#[test]
fn bounds_are_inside_and_the_first_violation_is_named() {
    let r = Robot::from_json_str(SIRTS).unwrap();
    let c = r.chain();
    // Closed intervals (paper-notes #9): θ1 = 0 and θ4 = 195° are allowed.
    c.check_limits(&deg(&[0.0, -15.0, 105.0, 195.0, -360.0]))
        .unwrap();
    // θ2 = 81° and θ4 = −36°: the error names joint 2, the list has joints 2 and 4 (0-based 1, 3).
    let q = deg(&[10.0, 81.0, 0.0, -36.0, 0.0]);
    match c.check_limits(&q) {
        Err(KinematicsError::OutOfLimits {
            joint,
            value_rad,
            min_rad,
            max_rad,
        }) => {
            assert_eq!(joint, 2);
            assert_eq!(value_rad, q[1]);
            assert!(
                (min_rad + 15f64.to_radians()).abs() < 1e-15
                    && (max_rad - 80f64.to_radians()).abs() < 1e-15
            );
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(c.limit_violations(&q).unwrap(), vec![1, 3]);
    assert!(!c.within_limits(&q));
    let mut p = q.clone();
    c.clamp_to_limits(&mut p);
    assert!(c.within_limits(&p));
    assert_eq!(p[1], 80f64.to_radians());
    assert_eq!(p[3], (-35f64).to_radians());
    assert_eq!((p[0], p[2], p[4]), (q[0], q[2], q[4]));
    assert!(matches!(
        c.limit_violations(&[0.0; 4]),
        Err(KinematicsError::DofMismatch { .. })
    ));
}

#[test]
fn wrap_into_finds_the_nearest_equivalent_inside() {
    // Joint 4's [−35°, 195°]: −170° ≡ 190° is inside, −100° ≡ 260° is not.
    let j4 = Limits {
        min: (-35f64).to_radians(),
        max: 195f64.to_radians(),
    };
    let w = j4.wrap_into((-170f64).to_radians()).unwrap();
    assert!((w - 190f64.to_radians()).abs() < 1e-12);
    assert_eq!(j4.wrap_into((-100f64).to_radians()), None);
    assert_eq!(j4.wrap_into(0.5), Some(0.5));
    // Joint 5's [−360°, 360°]: 500° has two equivalents inside (140°, −220°); the nearest is 140°.
    let j5 = Limits {
        min: -TAU,
        max: TAU,
    };
    let w = j5.wrap_into(500f64.to_radians()).unwrap();
    assert!((w - 140f64.to_radians()).abs() < 1e-12);
    // Every returned value is inside and differs from the input by a multiple of 2π.
    for k in -20..=20 {
        let v = 0.37 * k as f64;
        for l in [j4, j5, Limits { min: 0.0, max: PI }] {
            if let Some(w) = l.wrap_into(v) {
                assert!(l.contains(w));
                let turns = (w - v) / TAU;
                assert!((turns - turns.round()).abs() < 1e-12);
            }
        }
    }
    assert!((j4.excess((-40f64).to_radians()) - 5f64.to_radians()).abs() < 1e-12);
    assert_eq!(j4.excess(0.0), 0.0);
}

proptest::proptest! {
    #![proptest_config(crate::common::seeded(256))]
    /// `wrap_pi` lands in (−π, π] and moves its angle by whole turns only.
    #[test]
    fn wrap_pi_lands_in_the_half_open_turn(v in -1.0e4..1.0e4f64) {
        let w = ftarm_kinematics::wrap_pi(v);
        proptest::prop_assert!(w > -PI && w <= PI, "{v} → {w}");
        let turns = (v - w) / TAU;
        proptest::prop_assert!((turns - turns.round()).abs() < 1e-9, "{v} → {w}");
    }
}

#[test]
fn wrap_pi_sends_both_ends_of_the_turn_to_pi() {
    use ftarm_kinematics::wrap_pi;
    assert_eq!(wrap_pi(PI), PI);
    assert_eq!(wrap_pi(-PI), PI);
    assert_eq!(wrap_pi(0.0), 0.0);
    assert!((wrap_pi(3.0 * PI) - PI).abs() < 1e-12);
}
