//! UR RTDE readers on the project's minted fixtures (fixtures/logs/make_log_fixtures.py):
//! values are checked against the closed-form signals the script wrote, not against the
//! reader's own output.

use std::path::{Path, PathBuf};

use ftarm_log::rtde::{RtdeInput, UR_JOINTS, read_rtde, read_rtde_from};
use ftarm_log::{Budget, InputKind, LogError};

const W: f64 = 2.0 * std::f64::consts::PI * 0.5;

fn fixture(name: &str) -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/logs")).join(name)
}

fn q(k: usize, t: f64) -> f64 {
    0.1 * (k as f64 + 1.0) * (W * t + 0.3 * k as f64).sin()
}

fn qd(k: usize, t: f64) -> f64 {
    0.1 * (k as f64 + 1.0) * W * (W * t + 0.3 * k as f64).cos()
}

#[test]
fn record_py_space_separated() {
    let t = read_rtde(
        &fixture("ur_record_py.txt"),
        RtdeInput::TargetCurrent,
        Budget::default(),
    )
    .unwrap();
    assert_eq!(t.len(), 40);
    assert_eq!(t.joints(), UR_JOINTS);
    assert_eq!(t.input_kind(), Some(InputKind::Current));
    for i in 0..40 {
        let time = 1000.0 + i as f64 * 0.008;
        assert!((t.time()[i] - time).abs() < 1e-9);
        for k in 0..6 {
            // actual_q, not target_q (which is offset by 1e-4 in the file).
            assert!(
                (t.q(i)[k] - q(k, time)).abs() < 1e-12,
                "q row {i} joint {k}"
            );
            assert!((t.qd(i).unwrap()[k] - qd(k, time)).abs() < 1e-12);
            let i_target = 0.5 * (k as f64 + 1.0) + 0.01 * time;
            assert!((t.input(i).unwrap()[k] - i_target).abs() < 1e-12);
        }
    }
}

#[test]
fn ur_rtde_repeats_dropped_and_gap_kept() {
    let t = read_rtde(
        &fixture("ur_rtde_recording.csv"),
        RtdeInput::ActualCurrentAsTorque,
        Budget::default(),
    )
    .unwrap();
    // 40 cycles, cycle 20 missed, cycle 10 written twice.
    assert_eq!(t.len(), 39);
    assert_eq!(t.repeats_dropped(), 1);
    let dt: Vec<f64> = t.time().windows(2).map(|w| w[1] - w[0]).collect();
    assert_eq!(dt.iter().filter(|d| (**d - 0.004).abs() < 1e-9).count(), 1);
    assert!(
        dt.iter()
            .all(|d| (*d - 0.002).abs() < 1e-9 || (*d - 0.004).abs() < 1e-9)
    );
    for (i, &time) in t.time().iter().enumerate() {
        for k in 0..6 {
            // 9 significant digits in the file.
            assert!((t.q(i)[k] - q(k, time)).abs() < 1e-8);
            let tau = 2.0 * (k as f64 + 1.0) - 0.1 * time + 0.01;
            assert!((t.input(i).unwrap()[k] - tau).abs() < 1e-8);
        }
    }
    // q̇ logged agrees with the three-point derivative of logged q on the uneven grid
    // (exact to O(h₁h₂), the gap included).
    for i in 1..t.len() - 1 {
        let (h1, h2) = (t.time()[i] - t.time()[i - 1], t.time()[i + 1] - t.time()[i]);
        for k in 0..6 {
            let (f0, f1, f2) = (t.q(i - 1)[k], t.q(i)[k], t.q(i + 1)[k]);
            let fd = -h2 / (h1 * (h1 + h2)) * f0
                + (h2 - h1) / (h1 * h2) * f1
                + h1 / (h2 * (h1 + h2)) * f2;
            assert!((fd - t.qd(i).unwrap()[k]).abs() < 1e-4, "row {i} joint {k}");
        }
    }
}

fn header() -> String {
    let mut h = String::from("timestamp");
    for k in 0..6 {
        h += &format!(",actual_q_{k}");
    }
    h + "\n"
}

fn read(text: &str, input: RtdeInput) -> Result<ftarm_log::Table, LogError> {
    read_rtde_from(
        Path::new("bad.csv"),
        text.as_bytes(),
        input,
        Budget::default(),
    )
}

#[test]
fn bad_logs_name_file_line_and_field() {
    let h = header();
    let cases: [(String, RtdeInput, &str); 8] = [
        (
            format!("{h}0,1,2,3,4,5,6\n0.1,1,2,3\n"),
            RtdeInput::None,
            "bad.csv: line 3: truncated",
        ),
        (
            format!("{h}0,1,2,3,NaN,5,6\n"),
            RtdeInput::None,
            "line 2: field `actual_q_3`: not finite",
        ),
        (
            format!("{h}0,1,2,3,x,5,6\n"),
            RtdeInput::None,
            "field `actual_q_3`: not a number",
        ),
        (
            format!("{h}0.2,1,2,3,4,5,6\n0.1,1,2,3,4,5,6\n"),
            RtdeInput::None,
            "line 3: field `timestamp`: time goes back",
        ),
        (
            format!("{h}0.1,1,2,3,4,5,6\n0.1,1,2,3,4,5,7\n"),
            RtdeInput::None,
            "line 3: field `timestamp`: duplicate time stamp",
        ),
        (
            "timestamp,actual_q_1\n0,0\n".into(),
            RtdeInput::None,
            "missing column `actual_q_0`",
        ),
        (
            format!("{h}0,1,2,3,4,5,6\n"),
            RtdeInput::TargetMoment,
            "missing column `target_moment_0`",
        ),
        (
            "timestamp,actual_q_0,actual_q_0\n0,0,0\n".into(),
            RtdeInput::None,
            "repeated column `actual_q_0`",
        ),
    ];
    for (text, input, want) in cases {
        let e = read(&text, input).unwrap_err().to_string();
        assert!(e.contains(want), "{e:?} lacks {want:?}");
        assert!(e.starts_with("bad.csv: "), "{e}");
    }
    assert!(matches!(
        read(&h, RtdeInput::None),
        Err(LogError::Empty { .. })
    ));
}

#[test]
fn budget_is_checked_before_storing() {
    let mut text = header();
    for i in 0..5 {
        text += &format!("{i},0,0,0,0,0,0\n");
    }
    let small = Budget { max_samples: 4 };
    let e = read_rtde_from(Path::new("b.csv"), text.as_bytes(), RtdeInput::None, small);
    assert!(matches!(e, Err(LogError::Budget { limit: 4, .. })), "{e:?}");
}
