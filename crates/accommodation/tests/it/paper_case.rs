//! §5.1 of the paper: joint 3 locked at 0°, target = the operating point (P of θe, pitch 10°,
//! yaw 0°), with the reference robot. Expected figures from paper-notes ("Locked-joint
//! accommodation"), checked against brute-force searches on the chain's own forward kinematics
//! (independent of the solver and of the closed form).

use ftarm_accommodation::{
    AccommodationError, Arm5R, LimitSide, Lock, LockedIk, LockedIkOptions, LockedIkRequest, Met,
    Priority, Target, pitch_yaw_of,
};
use ftarm_kinematics::{Chain, Robot};
use nalgebra::Vector3;

fn robot() -> Robot {
    Robot::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/sirts.json"
    ))
    .unwrap()
}

fn deg(v: &[f64]) -> Vec<f64> {
    v.iter().map(|a| a.to_degrees()).collect()
}

/// The operating point θe (§4.1) and its tool position.
fn paper_target(chain: &Chain) -> Target {
    let qe: Vec<f64> = [60.0f64, -4.0, 45.0, -31.0, 0.0]
        .iter()
        .map(|d| d.to_radians())
        .collect();
    let p = chain.forward(&qe).unwrap().translation.vector;
    assert!((p - Vector3::new(0.30030, 0.52014, 0.79965)).norm() < 1e-5);
    Target::pitch_yaw(p, 10f64.to_radians(), 0.0)
}

const LOCK3: Lock = Lock {
    joint: 2,
    angle: 0.0,
};

fn golden_min(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..200 {
        let c = b - g * (b - a);
        let d = a + g * (b - a);
        if f(c) < f(d) { b = d } else { a = c }
    }
    0.5 * (a + b)
}

#[test]
fn orientation_first_is_the_papers_configuration_to_its_rounding() {
    let r = robot();
    let chain = r.chain();
    let target = paper_target(chain);
    let ik = LockedIk::new(chain, LockedIkOptions::default()).unwrap();
    let sol = ik
        .solve(&LockedIkRequest::new(
            target,
            LOCK3,
            Priority::OrientationFirst,
        ))
        .unwrap();
    let d = deg(&sol.q);
    // Holding pitch 10° and yaw 0°: θ ≈ (60°, 18.3°, 0°, −8.3°, 0°), ≈ 5.1 cm of position error.
    assert!((d[0] - 60.0).abs() < 1e-6, "{d:?}");
    assert!((d[1] - 18.3216).abs() < 1e-3, "{d:?}");
    assert_eq!(d[2], 0.0);
    assert!((d[3] + 8.3216).abs() < 1e-3, "{d:?}");
    assert!(d[4].abs() < 1e-6, "{d:?}");
    assert!(sol.orientation_met && !sol.position_met && sol.met == Met::Orientation);
    assert!(
        (sol.position_error - 0.05062).abs() < 2e-4,
        "{}",
        sol.position_error
    );
    assert!(sol.active_limits.is_empty());

    // Independent check: with θ1 = 60°, θ3 = 0, θ5 = 0 and θ4 = 10° − θ2 the pitch is held;
    // the best θ2 by golden-section search on the chain's FK must agree.
    let err = |t2: f64| {
        let q = [60f64.to_radians(), t2, 0.0, 10f64.to_radians() - t2, 0.0];
        target.position_error(&chain.forward(&q).unwrap())
    };
    let t2 = golden_min(err, 0.0, 0.6);
    assert!((t2 - sol.q[1]).abs() < 1e-6);
    assert!((err(t2) - sol.position_error).abs() < 1e-9);

    // The paper's printed configuration (60°, 18°, 0°, −8°, 0°) is ours rounded to the degree,
    // and no better: it holds the same pitch but misses the position by at least as much.
    let paper: Vec<f64> = [60.0f64, 18.0, 0.0, -8.0, 0.0]
        .iter()
        .map(|x| x.to_radians())
        .collect();
    for (a, b) in d.iter().zip([60.0, 18.0, 0.0, -8.0, 0.0]) {
        assert!((a - b).abs() < 0.5, "{a} vs paper {b}");
    }
    let xp = chain.forward(&paper).unwrap();
    assert!(target.orientation_error(&xp) < 1e-9);
    assert!(target.position_error(&xp) >= sol.position_error);
    assert!((target.position_error(&xp) - sol.position_error).abs() < 3e-3);
}

#[test]
fn position_first_sits_on_joint_4_lower_limit() {
    let r = robot();
    let chain = r.chain();
    let target = paper_target(chain);
    let ik = LockedIk::new(chain, LockedIkOptions::default()).unwrap();
    let sol = ik
        .solve(&LockedIkRequest::new(
            target,
            LOCK3,
            Priority::PositionFirst,
        ))
        .unwrap();
    let d = deg(&sol.q);
    // θ4 on its −35° limit, θ2 ≈ 16.6°, ≈ 5 mm left, pitch ≈ −18°.
    assert!((d[3] + 35.0).abs() < 1e-9, "{d:?}");
    assert_eq!(sol.active_limits.len(), 1);
    assert_eq!(sol.active_limits[0].joint, 3);
    assert_eq!(sol.active_limits[0].side, LimitSide::Min);
    assert!(
        (d[0] - 60.0).abs() < 1e-6 && (d[1] - 16.6334).abs() < 1e-3,
        "{d:?}"
    );
    assert!(
        (sol.position_error - 0.005124).abs() < 2e-5,
        "{}",
        sol.position_error
    );
    assert!(!sol.position_met && !sol.orientation_met && sol.met == Met::None);
    let x = chain.forward(&sol.q).unwrap();
    let (pitch, yaw) = pitch_yaw_of(&x.rotation, sol.q[0]);
    assert!((pitch.to_degrees() + 18.3666).abs() < 1e-3 && yaw.abs() < 1e-6);
    // The secondary is met as far as it can be: the yaw is right, the pitch gap is the error.
    assert!((sol.orientation_error - (10.0 + 18.3666f64).to_radians()).abs() < 1e-4);

    // Independent: with θ4 = −35° the best (θ1 = 60°, θ2) by golden search.
    let err = |t2: f64| {
        let q = [60f64.to_radians(), t2, 0.0, (-35f64).to_radians(), 0.0];
        target.position_error(&chain.forward(&q).unwrap())
    };
    let t2 = golden_min(err, 0.0, 0.6);
    assert!((t2 - sol.q[1]).abs() < 1e-6 && (err(t2) - sol.position_error).abs() < 1e-9);
    // And nothing inside the limits does better: a coarse grid over (θ2, θ4), θ1 = 60°.
    let (l2, l4) = (chain.joints()[1].limits, chain.joints()[3].limits);
    for a in 0..=190 {
        for b in 0..=460 {
            let t2 = l2.min + (l2.max - l2.min) * f64::from(a) / 190.0;
            let t4 = l4.min + (l4.max - l4.min) * f64::from(b) / 460.0;
            let q = [60f64.to_radians(), t2, 0.0, t4, 0.0];
            assert!(
                target.position_error(&chain.forward(&q).unwrap()) >= sol.position_error - 1e-12
            );
        }
    }
}

#[test]
fn exact_position_would_need_joint_4_below_its_limit() {
    // Without limits, joint 3 locked at 0 makes a two-link arm (D3 + D4, R5) in the plane θ1 =
    // 60°; the law of cosines gives the two configurations reaching P exactly, θ4 ≈ −38.4° and
    // ≈ 218.4°: both outside joint 4's [−35°, 195°].
    let r = robot();
    let arm = Arm5R::from_chain(r.chain()).unwrap();
    let target = paper_target(r.chain());
    let p = target.position;
    let (l1, l2) = (arm.d3 + arm.d4, arm.r5);
    let (rr, h) = (p.x.hypot(p.y), p.z - arm.r1);
    let c = (rr * rr + h * h - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
    let mut t4s = Vec::new();
    for s in [1.0, -1.0] {
        let b = s * c.acos();
        let a = h.atan2(rr) - (l2 * b.sin()).atan2(l1 + l2 * b.cos());
        let t234 = a + b + std::f64::consts::FRAC_PI_2;
        let q = [p.y.atan2(p.x), a, 0.0, t234 - a, 0.0];
        assert!(target.position_error(&arm.pose(&q)) < 1e-12);
        t4s.push((t234 - a).to_degrees().rem_euclid(360.0));
    }
    t4s.sort_by(f64::total_cmp);
    assert!((t4s[0] - 218.3614).abs() < 1e-3, "{t4s:?}");
    assert!((t4s[1] - (360.0 - 38.3614)).abs() < 1e-3, "{t4s:?}");
}

#[test]
fn numeric_agrees_with_closed_form_on_the_paper_case() {
    let r = robot();
    let chain = r.chain();
    let target = paper_target(chain);
    let arm = Arm5R::from_chain(chain).unwrap();
    let ik = LockedIk::new(chain, LockedIkOptions::default()).unwrap();
    for p in [Priority::OrientationFirst, Priority::PositionFirst] {
        let cf = arm.solve_locked(&target, LOCK3, p).unwrap();
        assert!(cf.optimal);
        // A solver without the closed-form start: only mid-range and random starts.
        let mut req = LockedIkRequest::new(target, LOCK3, p);
        req.start = Some(vec![1.0, 0.5, 0.0, 0.5, 1.0]);
        let sol = ik.solve(&req).unwrap();
        for (a, b) in sol.q.iter().zip(cf.q) {
            assert!(
                (a - b).abs() < 1e-6,
                "{p:?}: {:?} vs {:?}",
                deg(&sol.q),
                deg(&cf.q)
            );
        }
        assert!((sol.position_error - cf.position_error).abs() < 1e-9);
        assert!((sol.orientation_error - cf.orientation_error).abs() < 1e-9);
    }
}

#[test]
fn exact_pose_is_unreachable_and_says_how_close_it_got() {
    let r = robot();
    let target = paper_target(r.chain());
    let ik = LockedIk::new(r.chain(), LockedIkOptions::default()).unwrap();
    let err = ik
        .solve(&LockedIkRequest::new(target, LOCK3, Priority::Pose))
        .unwrap_err();
    match err {
        AccommodationError::Unreachable {
            priority,
            position_error,
            orientation_error,
            q,
            ..
        } => {
            assert_eq!(priority, Priority::Pose);
            // The best of position first: ≈ 5.1 mm, with the pitch 28° off.
            assert!((position_error - 0.005124).abs() < 2e-5);
            assert!(orientation_error > 0.4);
            r.chain().check_limits(&q).unwrap();
        }
        e => panic!("expected Unreachable, got {e:?}"),
    }
}

#[test]
fn demanded_tolerance_is_a_typed_error_when_it_cannot_be_met() {
    let r = robot();
    let target = paper_target(r.chain());
    let ik = LockedIk::new(r.chain(), LockedIkOptions::default()).unwrap();
    // Position first to 1 mm: the limits leave 5.1 mm.
    let mut req = LockedIkRequest::new(target, LOCK3, Priority::PositionFirst);
    req.tolerance = Some(1e-3);
    match ik.solve(&req).unwrap_err() {
        AccommodationError::Unreachable {
            position_error,
            bound,
            ..
        } => {
            assert!((position_error - 0.005124).abs() < 2e-5);
            assert_eq!(bound, 1e-3);
        }
        e => panic!("{e:?}"),
    }
    // 1 cm is within reach.
    req.tolerance = Some(1e-2);
    assert!(ik.solve(&req).is_ok());
    // Orientation first to 1e-3 rad: met exactly, so fine.
    let mut req = LockedIkRequest::new(target, LOCK3, Priority::OrientationFirst);
    req.tolerance = Some(1e-3);
    assert!(ik.solve(&req).unwrap().orientation_met);
}

/// `pitch_yaw_of_pose` inverts `Target::pitch_yaw`, and agrees with the pitch θ2 + θ3 + θ4 and
/// yaw θ5 of the 5R arm's FK (eq. 8), over seeded postures inside the pitch range where the
/// decomposition is unique (|pitch| < 90°), including the tool on the base axis.
#[test]
fn pitch_and_yaw_of_a_pose_round_trip() {
    use ftarm_accommodation::{arm_plane_azimuth, pitch_yaw_of_pose};
    use rand::{RngExt, SeedableRng};
    let chain = robot().chain().clone();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    for _ in 0..200 {
        let p = Vector3::new(
            rng.random_range(-0.6..0.6),
            rng.random_range(-0.6..0.6),
            rng.random_range(0.2..1.0),
        );
        let (pitch, yaw) = (rng.random_range(-1.4..1.4), rng.random_range(-3.0..3.0));
        let t = Target::pitch_yaw(p, pitch, yaw);
        let pose = nalgebra::Isometry3::from_parts(p.into(), t.orientation);
        let (a, b) = pitch_yaw_of_pose(&pose);
        assert!(
            (a - pitch).abs() < 1e-12 && (b - yaw).abs() < 1e-12,
            "{a} {b} vs {pitch} {yaw}"
        );
    }
    let on_axis = Vector3::new(0.0, 0.0, 0.9);
    assert_eq!(arm_plane_azimuth(&on_axis), 0.0);
    let q = [0.7, -0.2, 0.5, 0.3, -1.1];
    let x = chain.forward(&q).unwrap();
    let (pitch, yaw) = pitch_yaw_of_pose(&x);
    assert!((pitch - (q[1] + q[2] + q[3])).abs() < 1e-12, "{pitch}");
    assert!((yaw - q[4]).abs() < 1e-12, "{yaw}");
}
