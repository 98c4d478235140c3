//! `ftarm identify` and `ftarm identify excite`: the built binary on Gaz et al.'s Panda log
//! (../shared/data, read in place) and on bad logs, each refused on one line with exit 2 and
//! nothing written.

use crate::common;

use common::{assert_one_line_error, fixture, ftarm, stderr};
use std::path::{Path, PathBuf};

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("ident_cli")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const GAZ: &str = "../shared/data/franka-panda-gaz2019/exciting_traj";

#[test]
fn the_panda_is_identified_and_its_robot_file_loads_in_the_other_commands() {
    let dir = scratch("gaz");
    let out = dir.join("out");
    let o = ftarm(&[
        "identify",
        "--robot",
        &fixture("robots/panda_gaz2019.json"),
        "--log",
        GAZ,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "stderr: {}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    eprintln!("{text}");
    assert!(text.contains("base parameters"), "{text}");
    for f in [
        "robot.json",
        "report.json",
        "report.md",
        "torque_identification_1.svg",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let rms = common::floats(&report["logs"][0]["rms_Nm"]);
    assert_eq!(rms.len(), 7);
    // Gaz et al.'s own parameters give 0.06–0.7 N·m on this log (crates/ident/tests/gaz_panda.rs).
    assert!(rms.iter().all(|r| *r > 0.0 && *r < 0.7), "{rms:?}");
    let margins = common::floats(&report["consistent_link_margins"]);
    assert!(margins.iter().all(|m| *m > 0.0), "{margins:?}");
    // Every link consistent: the dynamics command takes the file, and its gravity torques
    // are near those of Gaz et al.'s published parameters (they differ from their own code
    // by 0.14 N·m; the identification fits the log to 0.05–0.3 N·m RMS).
    let g_of = |robot: &str| {
        let d = ftarm(&[
            "dynamics",
            "--robot",
            robot,
            "--q",
            "0,0.1,0,-1.5,0,1.6,0.7",
            "--json",
        ]);
        common::floats(&common::json_of(&d)["g"])
    };
    let ours = g_of(out.join("robot.json").to_str().unwrap());
    let theirs = g_of(&fixture("robots/panda_gaz2019.json"));
    eprintln!("gravity torques: identified {ours:?}, published {theirs:?}");
    for (a, b) in ours.iter().zip(&theirs) {
        assert!((a - b).abs() < 1.5, "{ours:?} against {theirs:?}");
    }
}

/// Writes a Franka-layout log (time, positions, velocity, torques) of `count` samples at 1 kHz.
fn franka_log(dir: &Path, count: usize, q: impl Fn(usize, f64) -> f64) -> PathBuf {
    let mut files = [String::new(), String::new(), String::new(), String::new()];
    for k in 0..count {
        let t = k as f64 * 1e-3;
        files[0] += &format!("{t}\n");
        for j in 0..7 {
            let x = q(j, t);
            let v = (q(j, t + 1e-6) - q(j, t - 1e-6)) / 2e-6;
            files[1] += &format!("{x}\n");
            files[2] += &format!("{v}\n");
            files[3] += &format!("{}\n", (j as f64 + 1.0) * x.cos());
        }
    }
    for (name, text) in ["time", "positions", "velocity", "torques"]
        .iter()
        .zip(&files)
    {
        std::fs::write(dir.join(format!("log_{name}.txt")), text).unwrap();
    }
    dir.join("log")
}

fn identify(log: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let robot = fixture("robots/panda_gaz2019.json");
    let mut args = vec![
        "identify",
        "--robot",
        &robot,
        "--log",
        log.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(extra);
    ftarm(&args)
}

#[test]
fn bad_logs_are_refused_on_one_line_and_nothing_is_written() {
    let dir = scratch("bad");
    let out = dir.join("out");
    let rich = |j: usize, t: f64| {
        0.3 * ((1.0 + j as f64 * 0.37) * t).sin() + 0.2 * ((2.3 + j as f64 * 0.71) * t).cos()
    };
    // Too short: 0.9 s, nothing left once the filter's edges are trimmed.
    let short = franka_log(&scratch("short"), 900, rich);
    assert_one_line_error(&identify(&short, &out, &[]), &["too short", "0.899 s"]);
    // A joint that never moves.
    let still = franka_log(&scratch("still"), 4000, |j, t| {
        if j == 2 { 0.4 } else { rich(j, t) }
    });
    assert_one_line_error(&identify(&still, &out, &[]), &["joint 3 never moves"]);
    // Every joint on the same ramp at constant speed: the Coulomb and offset columns coincide.
    let ramp = franka_log(&scratch("ramp"), 4000, |j, t| 0.1 * j as f64 + 0.2 * t);
    assert_one_line_error(&identify(&ramp, &out, &[]), &["rank", "condition number"]);
    // Drive gains without a payload.
    assert_one_line_error(
        &identify(&still, &out, &["--drive-gains"]),
        &["known payload"],
    );
    assert!(!out.exists(), "an output was written");
}

#[test]
fn a_nan_in_a_log_is_refused_naming_it() {
    let dir = scratch("nan");
    let log = franka_log(&dir, 3000, |j, t| 0.3 * ((1.0 + j as f64) * t).sin());
    let p = dir.join("log_positions.txt");
    let text = std::fs::read_to_string(&p).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines[100] = "NaN";
    std::fs::write(&p, lines.join("\n") + "\n").unwrap();
    let out = dir.join("out");
    assert_one_line_error(&identify(&log, &out, &[]), &["NaN"]);
    assert!(!out.exists());
}

#[test]
fn an_excitation_is_designed_within_its_bounds_and_says_what_it_does_not_check() {
    let dir = scratch("excite");
    let traj = dir.join("traj.csv");
    let o = ftarm(&[
        "identify",
        "excite",
        "--robot",
        &fixture("sirts.json"),
        "--harmonics",
        "3",
        "--period",
        "5",
        "--iterations",
        "20",
        "--out",
        traj.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "stderr: {}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.contains("self-collision"), "{text}");
    let csv = std::fs::read_to_string(&traj).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 500);
    // 5 joints: q, q̇, q̈ within the defaults (1 rad/s, 3 rad/s²).
    for r in &rows {
        assert!(r[6..11].iter().all(|v| v.abs() <= 1.0), "{r:?}");
        assert!(r[11..16].iter().all(|v| v.abs() <= 3.0), "{r:?}");
    }
}
