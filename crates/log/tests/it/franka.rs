//! The Franka reader on Gaz et al.'s Panda log (../shared/data/franka-panda-gaz2019, GPL-3.0,
//! read in place), against samples read independently by
//! fixtures/logs/reference/franka_gaz2019.py; and its errors on minted files.

use std::path::{Path, PathBuf};

use ftarm_log::franka::{FrankaFiles, PANDA_JOINTS, read_franka};
use ftarm_log::{Budget, InputKind, LogError};

fn data() -> PathBuf {
    Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/data/franka-panda-gaz2019"
    ))
    .to_path_buf()
}

fn reference() -> serde_json::Value {
    let p = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/logs/reference/franka_gaz2019.json"
    );
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

#[test]
fn gaz2019_log_matches_the_independent_read() {
    let t = read_franka(
        &FrankaFiles::gaz(&data(), "exciting_traj"),
        Budget::default(),
    )
    .unwrap();
    let r = reference();
    assert_eq!(t.len() as u64, r["samples_count"].as_u64().unwrap());
    assert_eq!(t.joints(), PANDA_JOINTS);
    assert_eq!(t.input_kind(), Some(InputKind::Torque));
    assert_eq!(t.repeats_dropped(), 0);
    for (k, s) in r["samples"].as_object().unwrap() {
        let k: usize = k.parse().unwrap();
        assert_eq!(t.time()[k], s["t"].as_f64().unwrap());
        let v = |f: &str| -> Vec<f64> {
            s[f].as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        };
        assert_eq!(t.q(k), v("q"), "sample {k}");
        assert_eq!(t.qd(k).unwrap(), v("dq"), "sample {k}");
        assert_eq!(t.input(k).unwrap(), v("tau_J"), "sample {k}");
    }
    let dt: Vec<f64> = t.time().windows(2).map(|w| w[1] - w[0]).collect();
    let min = dt.iter().cloned().fold(f64::INFINITY, f64::min);
    let max = dt.iter().cloned().fold(0.0, f64::max);
    assert_eq!(min, r["dt_min"].as_f64().unwrap());
    assert_eq!(max, r["dt_max"].as_f64().unwrap());
}

/// Writes a minted log of `n` samples into a fresh folder; `edit` changes one file's text.
fn minted(tag: &str, n: usize, edit: impl Fn(&str, String) -> String) -> FrankaFiles {
    let dir = std::env::temp_dir().join(format!("ftarm-log-franka-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (name, scale) in [
        ("time", 0.0),
        ("positions", 0.1),
        ("velocity", 0.2),
        ("torques", 3.0),
    ] {
        let mut s = String::new();
        for k in 0..n {
            if name == "time" {
                s += &format!("{}\n", k as f64 * 0.001);
            } else {
                for j in 0..7 {
                    s += &format!("{}\n", scale * (j as f64 + k as f64 * 0.01));
                }
            }
        }
        std::fs::write(dir.join(format!("log_{name}.txt")), edit(name, s)).unwrap();
    }
    FrankaFiles::gaz(&dir, "log")
}

#[test]
fn files_of_different_lengths_name_the_one_that_ends() {
    let f = minted("short", 5, |n, s| {
        if n == "time" {
            s.lines().take(4).map(|l| format!("{l}\n")).collect()
        } else {
            s
        }
    });
    let e = read_franka(&f, Budget::default()).unwrap_err().to_string();
    assert!(e.contains("log_time.txt ends at sample 5"), "{e}");
    let f = minted("cut", 5, |n, s| {
        if n == "torques" {
            format!("{}\n", s.trim_end().rsplit_once('\n').unwrap().0)
        } else {
            s
        }
    });
    let e = read_franka(&f, Budget::default()).unwrap_err().to_string();
    assert!(
        e.contains("log_torques.txt: sample 5: truncated: 6 of 7 values of `tau_J`"),
        "{e}"
    );
    let f = minted("nan", 5, |n, s| {
        if n == "velocity" {
            s.replacen("0.2\n", "nan\n", 1)
        } else {
            s
        }
    });
    let e = read_franka(&f, Budget::default()).unwrap_err().to_string();
    assert!(
        e.contains("log_velocity.txt: line 2: field `dq[1]`: not finite"),
        "{e}"
    );
    let f = minted("back", 5, |n, s| {
        if n == "time" {
            s.replacen("0.003\n", "0.0005\n", 1)
        } else {
            s
        }
    });
    let e = read_franka(&f, Budget::default()).unwrap_err();
    assert!(matches!(e, LogError::TimeBack { .. }), "{e}");
    let f = minted("ok", 5, |_, s| s);
    let t = read_franka(&f, Budget::default()).unwrap();
    assert_eq!((t.len(), t.q(4)[6]), (5, 0.1 * 6.04));
}

use crate::common;

proptest::proptest! {
    #![proptest_config(proptest::test_runner::Config { cases: 64, ..common::mutate::config() })]

    /// Mutated time and torque files: a typed error or a table whose time increases.
    #[test]
    fn mutated_files_give_an_error_or_a_valid_table(e in common::mutate::edits(), which in 0..2usize) {
        let target = ["time", "torques"][which];
        let f = minted("mut", 6, |n, s| if n == target { common::mutate::mutate(&s, &e) } else { s });
        if let Ok(t) = read_franka(&f, Budget::default()) {
            assert!(t.time().windows(2).all(|w| w[0] < w[1]));
            assert!((0..t.len()).all(|k| t.input(k).unwrap().iter().all(|v| v.is_finite())));
        }
    }
}
