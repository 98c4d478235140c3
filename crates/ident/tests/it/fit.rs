//! The log-to-samples pipeline on an irregularly sampled analytic motion, and its refusals.

use ftarm_ident::IdentError;
use ftarm_ident::fit::{Log, MAX_GRID, Prepare, Signals, prepare};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// q_j = a_j·sin(ω_j t + φ_j), sampled at steps of 0.7 to 2 ms (seeded), as a real log is.
fn motion(with_qd: bool) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(22);
    let (mut time, mut q, mut qd, mut tau) = (vec![], vec![], vec![], vec![]);
    let mut t = 0.0;
    while t < 6.0 {
        time.push(t);
        for j in 0..3 {
            let (a, w, p) = (0.5 + 0.2 * j as f64, 1.0 + j as f64, 0.3 * j as f64);
            q.push(a * (w * t + p).sin());
            qd.push(a * w * (w * t + p).cos());
            tau.push(2.0 * (w * t).cos());
        }
        t += rng.random_range(0.0007..0.002);
    }
    if !with_qd {
        qd.clear();
    }
    (time, q, qd, tau)
}

fn check(with_qd: bool) {
    let (time, q, qd, tau) = motion(with_qd);
    let log = Log {
        n: 3,
        time: &time,
        q: &q,
        qd: with_qd.then_some(&qd[..]),
        qdd: None,
        tau: &tau,
    };
    let s = prepare(&log, &Prepare::default()).unwrap();
    // 1 kHz over the log's span, 0.5 s off each end, every 10th: about 500 samples.
    assert!((495..=505).contains(&s.len()), "{} samples", s.len());
    assert!((s.time[0] - 0.5).abs() < 1e-9);
    let mut worst = [0.0f64; 3];
    for k in 0..s.len() {
        let t = s.time[k];
        let (q, qd, qdd) = s.state(k);
        for j in 0..3 {
            let (a, w, p) = (0.5 + 0.2 * j as f64, 1.0 + j as f64, 0.3 * j as f64);
            worst[0] = worst[0].max((q[j] - a * (w * t + p).sin()).abs());
            worst[1] = worst[1].max((qd[j] - a * w * (w * t + p).cos()).abs());
            worst[2] = worst[2].max((qdd[j] + a * w * w * (w * t + p).sin()).abs());
        }
    }
    // Linear interpolation between ≤ 2 ms samples errs by a·ω²·h²/8 ≤ 4e-6 rad; the 10 Hz
    // filter passes these 0.16–0.5 Hz motions whole.
    assert!(
        worst[0] < 1e-5 && worst[1] < 1e-4 && worst[2] < 2e-3,
        "{worst:?}"
    );
}

#[test]
fn an_irregular_log_gives_the_analytic_states_from_q_alone() {
    check(false);
}

#[test]
fn an_irregular_log_gives_the_analytic_states_from_the_logged_velocity() {
    check(true);
}

#[test]
fn bad_logs_are_refused_by_name() {
    let (time, q, _, mut tau) = motion(false);
    let short = Log {
        n: 3,
        time: &time,
        q: &q,
        qd: None,
        qdd: None,
        tau: &tau[..tau.len() - 1],
    };
    assert!(matches!(
        prepare(&short, &Prepare::default()),
        Err(IdentError::Length { .. })
    ));
    tau[3 * 100 + 2] = f64::NAN;
    let nan = Log {
        n: 3,
        time: &time,
        q: &q,
        qd: None,
        qdd: None,
        tau: &tau,
    };
    let e = prepare(&nan, &Prepare::default()).unwrap_err();
    assert!(
        matches!(
            e,
            IdentError::NonFinite {
                sample: 100,
                joint: Some(3),
                ..
            }
        ),
        "{e}"
    );
    let (time, q, _, tau) = motion(false);
    let mut back = time.clone();
    back[50] = back[49];
    let log = Log {
        n: 3,
        time: &back,
        q: &q,
        qd: None,
        qdd: None,
        tau: &tau,
    };
    let e = prepare(&log, &Prepare::default()).unwrap_err();
    assert!(e.to_string().contains("sample 50"), "{e}");
    let log = Log {
        n: 3,
        time: &time,
        q: &q,
        qd: None,
        qdd: None,
        tau: &tau,
    };
    let fast = Prepare {
        rate_hz: 1e9,
        ..Prepare::default()
    };
    let e = prepare(&log, &fast).unwrap_err();
    assert!(
        matches!(
            e,
            IdentError::Budget {
                limit: MAX_GRID,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn logged_signals_pass_through_unfiltered_and_are_refused_without_accelerations() {
    let (time, q, qd, tau) = motion(true);
    let qdd: Vec<f64> = q.iter().map(|v| -v).collect();
    let opts = Prepare {
        signals: Signals::Logged,
        trim_s: 0.5,
        decimate: 3,
        ..Prepare::default()
    };
    let log = Log {
        n: 3,
        time: &time,
        q: &q,
        qd: Some(&qd),
        qdd: Some(&qdd),
        tau: &tau,
    };
    let s = prepare(&log, &opts).unwrap();
    // Every third logged sample from 0.5 s to the end less 0.5 s, bit for bit.
    let first = time.iter().position(|t| *t >= 0.5).unwrap();
    assert_eq!(s.time[0], time[first]);
    assert!(*s.time.last().unwrap() <= time[time.len() - 1] - 0.5);
    for k in 0..s.len() {
        let i = first + 3 * k;
        assert_eq!(s.time[k], time[i]);
        let (sq, sqd, sqdd) = s.state(k);
        assert_eq!(sq, &q[3 * i..3 * i + 3]);
        assert_eq!(sqd, &qd[3 * i..3 * i + 3]);
        assert_eq!(sqdd, &qdd[3 * i..3 * i + 3]);
        assert_eq!(s.torque(k), &tau[3 * i..3 * i + 3]);
    }
    let without = Log { qdd: None, ..log };
    let e = prepare(&without, &opts).unwrap_err();
    assert!(e.to_string().contains("q̈"), "{e}");
    let long_trim = Prepare {
        trim_s: 3.0,
        ..opts
    };
    let e = prepare(&log, &long_trim).unwrap_err();
    assert!(e.to_string().contains("too short"), "{e}");
    let mut bad = qdd.clone();
    bad[7] = f64::INFINITY;
    let e = prepare(
        &Log {
            qdd: Some(&bad),
            ..log
        },
        &opts,
    )
    .unwrap_err();
    assert!(matches!(e, IdentError::NonFinite { .. }), "{e}");
}
