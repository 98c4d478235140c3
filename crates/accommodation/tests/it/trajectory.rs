//! Synchronised rest-to-rest trajectories: ends, continuity, limits, minimal time.

use ftarm_accommodation::{AccommodationError, JointTrajectory, Profile, TrajectoryLimits};
use proptest::prelude::*;

fn check(traj: &JointTrajectory, limits: &TrajectoryLimits) -> Result<(), TestCaseError> {
    let n = traj.dof();
    let tt = traj.duration;
    // Ends: exactly q0 and q1 at rest.
    let a = traj.sample(0.0);
    let b = traj.sample(tt);
    for j in 0..n {
        prop_assert_eq!(a.q[j], traj.q0[j]);
        prop_assert!((b.q[j] - traj.q1[j]).abs() < 1e-12);
        prop_assert_eq!(a.qd[j], 0.0);
        prop_assert_eq!(b.qd[j], 0.0);
    }
    // Limits everywhere (dense sampling) and the analytic peaks within them.
    let steps = 2000;
    let h = tt / steps as f64;
    let mut prev = traj.sample(0.0);
    for k in 1..=steps {
        let t = k as f64 * h;
        let p = traj.sample(t);
        for j in 0..n {
            prop_assert!(p.qd[j].abs() <= limits.velocity[j] * (1.0 + 1e-9));
            prop_assert!(p.qdd[j].abs() <= limits.acceleration[j] * (1.0 + 1e-9));
            // q̇ is the derivative of q: the trapezoid rule on q̇ reproduces Δq to O(h²·q⃛),
            // and on the trapezoidal profile exactly except across its switching instants.
            let dq = p.q[j] - prev.q[j];
            let mean_v = 0.5 * (p.qd[j] + prev.qd[j]);
            prop_assert!((dq - mean_v * h).abs() <= 0.5 * limits.acceleration[j] * h * h + 1e-12);
        }
        prev = p;
    }
    for (j, (v, a)) in traj
        .peak_velocity()
        .iter()
        .zip(traj.peak_acceleration())
        .enumerate()
    {
        prop_assert!(*v <= limits.velocity[j] * (1.0 + 1e-12));
        prop_assert!(a <= limits.acceleration[j] * (1.0 + 1e-12));
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed), ..ProptestConfig::default() })]

    #[test]
    fn trajectories_respect_limits_and_are_minimal(
        q0 in proptest::collection::vec(-2.0f64..2.0, 5),
        q1 in proptest::collection::vec(-2.0f64..2.0, 5),
        vmax in proptest::collection::vec(0.2f64..2.0, 5),
        amax in proptest::collection::vec(0.5f64..5.0, 5),
        trap in any::<bool>(),
    ) {
        let limits = TrajectoryLimits { velocity: vmax.clone(), acceleration: amax.clone() };
        let profile = if trap { Profile::Trapezoidal } else { Profile::Quintic };
        let traj = JointTrajectory::plan(&q0, &q1, &limits, profile).unwrap();
        check(&traj, &limits)?;
        // Minimal: the slowest joint reaches its speed or its acceleration limit.
        let pv = traj.peak_velocity();
        let pa = traj.peak_acceleration();
        let tight = (0..5).any(|j| {
            (q1[j] != q0[j]) && ((pv[j] - vmax[j]).abs() < 1e-9 * vmax[j] || (pa[j] - amax[j]).abs() < 1e-9 * amax[j])
        });
        prop_assert!(tight);
    }
}

#[test]
fn quintic_peaks_are_the_textbook_figures() {
    // Law: s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ has s'(½) = 15/8 and max s'' = 10/√3.
    let limits = TrajectoryLimits::uniform(1, 1.0, 100.0);
    let t = JointTrajectory::plan(&[0.0], &[1.0], &limits, Profile::Quintic).unwrap();
    // Speed-limited: T = 15/8 s.
    assert!((t.duration - 15.0 / 8.0).abs() < 1e-12);
    let mid = t.sample(t.duration / 2.0);
    assert!((mid.qd[0] - 1.0).abs() < 1e-12 && (mid.q[0] - 0.5).abs() < 1e-12);
}

#[test]
fn trapezoid_is_time_optimal_and_synchronised() {
    // Joint 1 (Δ = 1, v = 0.5, a = 1): cruising, T = Δ/v + v/a = 2.5 s. Joint 2 (Δ = 0.1) is
    // slowed to finish at the same time.
    let limits = TrajectoryLimits {
        velocity: vec![0.5, 0.5],
        acceleration: vec![1.0, 1.0],
    };
    let t =
        JointTrajectory::plan(&[0.0, 0.0], &[1.0, -0.1], &limits, Profile::Trapezoidal).unwrap();
    assert!((t.duration - 2.5).abs() < 1e-12);
    let end = t.sample(2.5);
    assert!((end.q[1] + 0.1).abs() < 1e-12);
    // A zero move needs no time.
    let z = JointTrajectory::plan(
        &[0.3],
        &[0.3],
        &TrajectoryLimits::uniform(1, 1.0, 1.0),
        Profile::Quintic,
    )
    .unwrap();
    assert_eq!(z.duration, 0.0);
    assert_eq!(z.sample(1.0).q[0], 0.3);
}

#[test]
fn bad_limits_are_typed_errors() {
    let e = JointTrajectory::plan(
        &[0.0],
        &[1.0],
        &TrajectoryLimits::uniform(1, 0.0, 1.0),
        Profile::Quintic,
    )
    .unwrap_err();
    assert!(matches!(
        e,
        AccommodationError::InvalidTrajectoryLimit { joint: 0, .. }
    ));
    let e = JointTrajectory::plan(
        &[f64::NAN],
        &[1.0],
        &TrajectoryLimits::uniform(1, 1.0, 1.0),
        Profile::Quintic,
    )
    .unwrap_err();
    assert!(matches!(e, AccommodationError::InvalidInput { .. }));
}
