//! Hostile input and failing writes (issue 16): for every class of the issue, one `error:` line
//! and exit 2 (or a correct result), within seconds; a failed run leaves its output folder as
//! it was. Plus a seeded property test that feeds mutated robot, FMEA (JSON and CSV) and
//! campaign files to the loaders and asserts a typed error or a valid value, never a panic
//! (the scenario loader's twin lives in xtask/src/scenario_cmd/spec.rs, as the loader is the
//! binary's).

mod common;

use common::{assert_one_line_error, fixture, json_of, scratch, stderr, xtask};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Runs the xtask and fails when it takes longer than `limit` (a hang or an allocation spree).
fn within(limit: Duration, args: &[&str]) -> Output {
    let t = Instant::now();
    let o = xtask(args);
    assert!(
        t.elapsed() < limit,
        "{args:?} took {:?} (limit {limit:?}); stderr: {}",
        t.elapsed(),
        stderr(&o)
    );
    o
}

const QUICK: Duration = Duration::from_secs(20);

/// Every file under `dir` (relative path → bytes), to compare a folder before and after.
fn snapshot(dir: &Path) -> BTreeMap<String, Option<Vec<u8>>> {
    let mut m = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in rd.flatten() {
            let p = e.path();
            let rel = p.strip_prefix(dir).unwrap().display().to_string();
            if p.is_dir() {
                m.insert(rel + "/", None);
                stack.push(p);
            } else {
                m.insert(rel, Some(std::fs::read(&p).unwrap()));
            }
        }
    }
    m
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

/// A small campaign spec (two joints, four runs, two calibration runs) with `patch` applied.
fn campaign_spec(patch: serde_json::Value) -> String {
    let mut spec = serde_json::json!({
        "runs": 4, "seed": 1, "duration_s": 1.2, "dt_s": 1e-3, "deadline_s": 0.05,
        "families": [{"kind": "actuator_stuck", "joints": [1, 2], "magnitude": [2, 10],
                      "signed": true, "onset_s": [0.2, 0.4]}],
        "fault_free_per_cycle": 1, "start_offset_rad": 0.01,
        "calibration": {"runs": 2}
    });
    for (k, v) in patch.as_object().unwrap() {
        spec[k] = v.clone();
    }
    spec.to_string()
}

/// The free-fall scenario with `patch` applied (robot path made absolute).
fn free_fall_spec(patch: serde_json::Value) -> String {
    let text = std::fs::read_to_string(fixture("scenarios/free-fall.json")).unwrap();
    let mut s: serde_json::Value = serde_json::from_str(&text).unwrap();
    s["robot"] = fixture("sirts.json").into();
    for (k, v) in patch.as_object().unwrap() {
        s[k] = v.clone();
    }
    s.to_string()
}

/// A free-fall scenario with `patch`, run into `dir/out` within `limit`: it must be refused
/// with one line holding every needle, and leave no output folder.
fn free_fall_refused(dir: &Path, patch: serde_json::Value, limit: Duration, needles: &[&str]) {
    let f = write(dir, "ff.json", &free_fall_spec(patch));
    let out = dir.join("out");
    let o = within(
        limit,
        &[
            "scenario",
            "--file",
            &f,
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ],
    );
    assert_one_line_error(&o, needles);
    assert!(!out.exists());
}

// ---- 1. Panics -------------------------------------------------------------------------------

#[test]
fn class1_a_huge_start_offset_is_an_error_not_a_panic_per_run() {
    let dir = scratch("offset");
    let spec = write(
        &dir,
        "spec.json",
        &campaign_spec(serde_json::json!({"start_offset_rad": 1e308})),
    );
    let out = dir.join("out");
    let o = within(
        QUICK,
        &[
            "campaign",
            "--spec",
            &spec,
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ],
    );
    assert_one_line_error(&o, &["start_offset_rad", "half a turn"]);
    assert!(!out.exists(), "nothing written for a refused spec");
}

#[test]
fn class1_samples_at_usize_max_is_an_error_not_a_capacity_overflow() {
    let dir = scratch("samples_max");
    let o = within(
        QUICK,
        &[
            "workspace",
            "--robot",
            "fixtures/sirts.json",
            "--samples",
            "18446744073709551615",
            "--out",
            dir.join("w").to_str().unwrap(),
        ],
    );
    assert_one_line_error(&o, &["18446744073709551615", "2000000"]);
}

/// Runs with stdout a pipe whose reader is closed at once: a broken pipe.
fn with_closed_stdout(args: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    child.wait_with_output().unwrap()
}

#[test]
fn class1_a_closed_pipe_is_a_quiet_end() {
    for args in [
        &["fmea", "fixtures/fmea/sirts.json"][..],
        &["place", "--robot", "fixtures/sirts.json", "--json"][..],
        &["urdf", "--robot", "fixtures/sirts.json"][..],
        &["fk", "--robot", "fixtures/sirts.json", "--q", "0,0,0,0,0"][..],
    ] {
        let o = with_closed_stdout(args);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
        assert_eq!(stderr(&o), "", "{args:?}");
    }
}

// ---- 2. Unbounded allocations from user numbers ----------------------------------------------

#[test]
fn class2_workspace_samples_and_grid_over_the_budget_are_refused() {
    let dir = scratch("ws_budget");
    let out = dir.join("w");
    let out = out.to_str().unwrap();
    let o = within(
        QUICK,
        &[
            "workspace",
            "--robot",
            "fixtures/sirts.json",
            "--samples",
            "1000000000",
            "--out",
            out,
        ],
    );
    assert_one_line_error(&o, &["1000000000", "budget of 2000000"]);
    let o = within(
        QUICK,
        &[
            "workspace",
            "--robot",
            "fixtures/sirts.json",
            "--grid",
            "1000",
            "--out",
            out,
        ],
    );
    assert_one_line_error(&o, &["1000^5", "budget of 2000000"]);
    assert!(!dir.join("w").exists());
}

#[test]
fn class2_campaign_steps_and_runs_over_the_budget_are_refused() {
    let dir = scratch("campaign_budget");
    let spec = write(
        &dir,
        "spec.json",
        &campaign_spec(serde_json::json!({"dt_s": 1e-9})),
    );
    let out = dir.join("out");
    let out_s = out.to_str().unwrap();
    let o = within(
        QUICK,
        &["campaign", "--spec", &spec, "--out", out_s, "--quiet"],
    );
    assert_one_line_error(&o, &["dt_s", "samples", "limit of 1e6"]);
    let o = within(
        QUICK,
        &[
            "campaign",
            "--runs",
            "18446744073709551615",
            "--out",
            out_s,
            "--quiet",
        ],
    );
    assert_one_line_error(&o, &["18446744073709551615", "limit of 1000000 runs"]);
    assert!(!out.exists());
    let o = within(
        QUICK,
        &[
            "fmea-check",
            "fixtures/fmea/sirts.json",
            "--runs",
            "18446744073709551615",
            "--out",
            out_s,
            "--quiet",
        ],
    );
    assert_one_line_error(&o, &["--runs", "limit of 10000"]);
    assert!(!out.exists());
}

#[test]
fn class2_dynamics_of_a_2000_joint_robot_is_refused_before_allocating() {
    let dir = scratch("many_joints");
    let text = std::fs::read_to_string(fixture("sirts.json")).unwrap();
    let mut robot: serde_json::Value = serde_json::from_str(&text).unwrap();
    let joint = robot["joints"][1].clone();
    let joints: Vec<serde_json::Value> = (0..2000)
        .map(|k| {
            let mut j = joint.clone();
            j["name"] = format!("joint{}", k + 1).into();
            j
        })
        .collect();
    robot["joints"] = joints.into();
    let path = write(&dir, "big.json", &robot.to_string());
    let q = vec!["0"; 2000].join(",");
    let o = within(QUICK, &["dynamics", "--robot", &path, "--q", &q, "--json"]);
    assert_one_line_error(&o, &["2000 joints", "budget", "at most 322 joints"]);
}

// ---- 3. Hangs --------------------------------------------------------------------------------

#[test]
fn class3_a_denormal_step_is_refused_at_once() {
    free_fall_refused(
        &scratch("tiny_step"),
        serde_json::json!({"step_s": 5e-324}),
        QUICK,
        &["step_s", "steps", "limit of 1e6"],
    );
}

#[test]
fn class3_jobs_are_capped() {
    let dir = scratch("jobs");
    let o = within(
        QUICK,
        &[
            "campaign",
            "--jobs",
            "100000",
            "--out",
            dir.join("out").to_str().unwrap(),
            "--quiet",
        ],
    );
    assert_one_line_error(&o, &["--jobs", "100000", "limit of 256"]);
}

// ---- 4. clap errors on one line ---------------------------------------------------------------

#[test]
fn class4_command_line_errors_are_one_line_naming_help() {
    let cases: [(&[&str], &str); 5] = [
        (
            &[
                "workspace",
                "--robot",
                "fixtures/sirts.json",
                "--samples",
                "-1",
                "--out",
                "x",
            ],
            "'-1'",
        ),
        (
            &[
                "fk",
                "--robot",
                "fixtures/sirts.json",
                "--q",
                "0,0,0,0,0",
                "--bogus",
            ],
            "--bogus",
        ),
        (
            &[
                "ik",
                "--robot",
                "fixtures/sirts.json",
                "--position",
                "0.3,0.5,0.8",
                "--pitch",
                "ten",
                "--yaw",
                "0",
            ],
            "invalid value 'ten' for '--pitch",
        ),
        (&["workspace"], "--robot <ROBOT>"),
        (&[], "no command given"),
    ];
    for (args, needle) in cases {
        let o = xtask(args);
        assert_one_line_error(&o, &[needle, "--help"]);
        assert!(stderr(&o).starts_with("error: "), "{}", stderr(&o));
    }
    // The hint names the innermost subcommand given.
    let o = xtask(&["campaign", "merge", "--bogus"]);
    assert_one_line_error(&o, &["--bogus", "`cargo xtask campaign merge --help`"]);
    // --help and --version are not errors.
    let o = xtask(&["fk", "--help"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&o.stdout).contains("Usage:"));
    assert_eq!(xtask(&["--version"]).status.code(), Some(0));
}

// ---- 5. Half-written or damaged outputs ------------------------------------------------------

#[test]
fn class5_a_refused_calibration_creates_no_folder() {
    let dir = scratch("cal_refused");
    let spec = write(
        &dir,
        "spec.json",
        &campaign_spec(serde_json::json!({"calibration": {"runs": 2, "options": {
            "false_alarms_per_hour": 1.0, "block_s": 0.1, "persistence": 2,
            "min_blocks": 100000, "margin": 0.1, "floor": 0.5}}})),
    );
    let out = dir.join("out");
    let o = within(
        Duration::from_secs(60),
        &[
            "campaign",
            "--spec",
            &spec,
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ],
    );
    assert_one_line_error(&o, &["calibration"]);
    assert!(!out.exists(), "folder created: {:?}", snapshot(&out).keys());
}

#[test]
fn class5_a_refused_rerun_leaves_a_finished_campaign_untouched() {
    let dir = scratch("rerun");
    let spec = write(&dir, "spec.json", &campaign_spec(serde_json::json!({})));
    let out = dir.join("out");
    let out_s = out.to_str().unwrap();
    let o = xtask(&[
        "campaign", "--spec", &spec, "--out", out_s, "--quiet", "--json",
    ]);
    json_of(&o);
    let before = snapshot(&out);
    assert!(before.contains_key("calibration.json"));
    let o = xtask(&[
        "campaign", "--spec", &spec, "--runs", "20", "--seed", "2", "--out", out_s, "--quiet",
    ]);
    assert_one_line_error(&o, &["already holds 4 runs", "--resume"]);
    assert_eq!(snapshot(&out), before);
}

#[test]
fn class5_two_locks_on_one_joint_are_refused_before_anything_is_written() {
    let dir = scratch("two_locks");
    let text = std::fs::read_to_string(fixture("scenarios/workspace.json")).unwrap();
    let mut s: serde_json::Value = serde_json::from_str(&text).unwrap();
    s["robot"] = fixture("sirts.json").into();
    s["workspace"] = serde_json::json!({"samples": 500, "locks": [
        {"joint": 3, "angle_deg": 0}, {"joint": 3, "angle_deg": 20}]});
    let f = write(&dir, "ws.json", &s.to_string());
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    let o = xtask(&[
        "scenario",
        "--file",
        &f,
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_one_line_error(&o, &["locks[1]", "locks[2]", "joint 3"]);
    assert!(snapshot(&out).is_empty());
}

#[test]
fn class5_a_folder_in_the_way_leaves_scenario_and_fmea_check_outputs_as_they_were() {
    let dir = scratch("in_the_way");
    // A scenario run once, then a later file of its set replaced by a folder.
    let f = write(
        &dir,
        "ff.json",
        &free_fall_spec(serde_json::json!({"duration_s": 0.5})),
    );
    let out = dir.join("scenario");
    let out_s = out.to_str().unwrap();
    let o = xtask(&["scenario", "--file", &f, "--out", out_s, "--quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    std::fs::remove_file(out.join("angles.svg")).unwrap();
    std::fs::create_dir(out.join("angles.svg")).unwrap();
    std::fs::write(out.join("summary.json"), "the user's own").unwrap();
    let before = snapshot(&out);
    let o = xtask(&["scenario", "--file", &f, "--out", out_s, "--quiet"]);
    assert_one_line_error(&o, &["angles.svg", "is a folder"]);
    assert_eq!(snapshot(&out), before);

    // fmea-check: its report in the way.
    let fc = dir.join("fmea_check");
    std::fs::create_dir_all(fc.join("fmea_check.md")).unwrap();
    std::fs::write(fc.join("keep.txt"), "mine").unwrap();
    let before = snapshot(&fc);
    let o = xtask(&[
        "fmea-check",
        "fixtures/fmea/sirts.json",
        "--out",
        fc.to_str().unwrap(),
        "--runs",
        "1",
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
    assert_eq!(snapshot(&fc), before);
}

#[test]
fn class5_workspace_leaves_no_stray_temporary_file() {
    let dir = scratch("stray");
    let out = dir.join("w");
    std::fs::create_dir_all(out.join("summary.json")).unwrap();
    let before = snapshot(&out);
    let o = xtask(&[
        "workspace",
        "--robot",
        "fixtures/sirts.json",
        "--samples",
        "200",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_one_line_error(&o, &["summary.json", "is a folder"]);
    assert_eq!(snapshot(&out), before);
}

#[test]
fn class5_out_naming_a_fifo_a_socket_or_a_folder_is_refused() {
    let dir = scratch("special");
    let fifo = dir.join("fifo");
    let made = Command::new("mkfifo").arg(&fifo).status();
    let sock = dir.join("sock");
    let _listener = std::os::unix::net::UnixListener::bind(&sock).unwrap();
    let mut targets = vec![(sock.clone(), "a socket"), (dir.clone(), "a folder")];
    if made.is_ok_and(|s| s.success()) {
        targets.push((fifo.clone(), "a FIFO"));
    }
    for (t, what) in targets {
        let o = within(
            QUICK,
            &[
                "urdf",
                "--robot",
                "fixtures/sirts.json",
                "--out",
                t.to_str().unwrap(),
            ],
        );
        assert_one_line_error(&o, &[what]);
    }
    assert!(std::fs::metadata(&sock).is_ok_and(|m| !m.is_file()));
    // A file given as an output folder.
    let file = dir.join("plain");
    std::fs::write(&file, "x").unwrap();
    let o = xtask(&[
        "workspace",
        "--robot",
        "fixtures/sirts.json",
        "--samples",
        "10",
        "--out",
        file.to_str().unwrap(),
    ]);
    assert_one_line_error(&o, &["is a regular file"]);
    assert_eq!(std::fs::read(&file).unwrap(), b"x");
}

// ---- 6. Numbers that should be errors --------------------------------------------------------

#[test]
fn class6_non_finite_dynamics_results_name_the_quantity() {
    let big = "1e154,1e154,1e154,1e154,1e154";
    let o = xtask(&[
        "dynamics",
        "--robot",
        "fixtures/sirts.json",
        "--q",
        "0,0,0,0,0",
        "--qd",
        big,
        "--json",
    ]);
    assert_one_line_error(&o, &["C·qd", "not finite"]);
    assert!(o.stdout.is_empty());
}

#[test]
fn class6_voltage_beyond_the_amplifier_limit_is_saturated_and_reported() {
    let run = |v: &str| {
        json_of(&xtask(&[
            "dynamics",
            "--robot",
            "fixtures/sirts.json",
            "--q",
            "0.1,0.2,0.3,0.4,0.5",
            "--v",
            v,
            "--json",
        ]))
    };
    let huge = run("1e9,-1e9,3,0,0");
    let rail = run("10,-10,3,0,0");
    assert_eq!(huge["v"][0], 1e9);
    assert_eq!(huge["v_applied"][0], 10.0);
    assert_eq!(huge["v_applied"][1], -10.0);
    assert_eq!(huge["v_applied"][2], 3.0);
    assert_eq!(huge["qdd"], rail["qdd"]);
}

#[test]
fn class6_a_smooth_friction_too_stiff_for_the_step_is_refused() {
    free_fall_refused(
        &scratch("stiff"),
        serde_json::json!({"faults": [{"onset_s": 0.0, "model":
            {"kind": "friction_scale", "joint": 2, "factor": 1e5}}]}),
        Duration::from_secs(60),
        &["joint 2", "too stiff", "stick–slip"],
    );
}

#[test]
fn class6_free_fall_headline_and_caption_use_the_real_duration() {
    let dir = scratch("duration");
    let f = write(
        &dir,
        "ff.json",
        &free_fall_spec(serde_json::json!({"duration_s": 0.4})),
    );
    let out = dir.join("out");
    let o = xtask(&[
        "scenario",
        "--file",
        &f,
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(text.contains("θ(0.4 s)"), "{text}");
    assert!(!text.contains("5 s"), "{text}");
    let svg = std::fs::read_to_string(out.join("postures.svg")).unwrap();
    assert!(svg.contains("t = 0.4 s"), "postures.svg title");
}

// ---- The loaders under mutation --------------------------------------------------------------

mod mutated {
    use super::fixture;
    use crate::common::mutate::{config, edits, mutate};
    use proptest::prelude::*;

    fn read(name: &str) -> String {
        std::fs::read_to_string(fixture(name)).unwrap()
    }

    /// A loaded analysis is a valid value: it validates, its ranking is a permutation of its
    /// rows, by RPN = S·O·D.
    fn valid_analysis(a: &ftarm_fmea::Analysis) -> Result<(), TestCaseError> {
        prop_assert!(a.validate().is_ok());
        let order = ftarm_fmea::rank(&a.rows);
        let mut sorted = order.clone();
        sorted.sort_unstable();
        prop_assert_eq!(sorted, (0..a.rows.len()).collect::<Vec<_>>());
        for w in order.windows(2) {
            prop_assert!(a.rows[w[0]].rpn() >= a.rows[w[1]].rpn());
        }
        Ok(())
    }

    proptest! {
        #![proptest_config(config())]

        #[test]
        fn robot_files(e in edits()) {
            let text = mutate(&read("sirts.json"), &e);
            if let Ok(robot) = ftarm_kinematics::Robot::from_json_str(&text) {
                // A valid value: it round-trips, and the models accept it or say why.
                prop_assert!(robot.dof() >= 1);
                let again = ftarm_kinematics::Robot::from_json_str(&robot.to_json_string());
                prop_assert!(again.is_ok(), "{:?}", again.err());
                if let Ok(model) = ftarm_dynamics::Model::new(&robot) {
                    let mut data = ftarm_dynamics::Data::new(&model);
                    let n = model.dof();
                    let _ = ftarm_dynamics::actuated_forward_dynamics(
                        &model, &mut data, &vec![0.1; n], &vec![0.0; n], &vec![1.0; n], true);
                }
                let _ = robot.chain().forward(&vec![0.2; robot.dof()]);
            }
        }

        #[test]
        fn urdf_files(e in edits()) {
            let text = mutate(&read("sirts.urdf"), &e);
            if let Ok(robot) = ftarm_kinematics::Robot::from_urdf_str(&text) {
                prop_assert!(robot.dof() >= 1);
            }
        }

        #[test]
        fn fmea_json_files(e in edits()) {
            let text = mutate(&read("fmea/sirts.json"), &e);
            if let Ok(a) = ftarm_fmea::Analysis::from_json_str(&text) {
                valid_analysis(&a)?;
            }
        }

        #[test]
        fn fmea_csv_files(e in edits()) {
            let text = mutate(&read("fmea/actuators.csv"), &e);
            if let Ok(a) = ftarm_fmea::Analysis::from_csv_str(&text) {
                valid_analysis(&a)?;
            }
        }

        #[test]
        fn campaign_specs(e in edits()) {
            let text = mutate(&read("campaigns/reference.json"), &e);
            // Validated against the paper's arm, the reference campaign's.
            let paper_arm = ftarm_fdi::ArmLimits { dof: 5, v_max: 10.0 };
            if let Ok(spec) = ftarm_fdi::CampaignSpec::from_json_str(&text)
                && spec.validate(&paper_arm).is_ok()
            {
                // A valid spec: every run's parameters are finite and inside the ranges.
                prop_assert!(spec.runs <= ftarm_fdi::MAX_RUNS);
                for id in [0, spec.runs / 2, spec.runs - 1] {
                    let r = spec.run(id);
                    prop_assert!(r.start_offset_rad.iter().all(|x| x.is_finite()
                        && x.abs() <= spec.start_offset_rad));
                    if let Some(f) = r.fault {
                        prop_assert!(f.onset_s.is_finite() && f.onset_s < spec.duration_s);
                        prop_assert!(f.magnitude.is_finite());
                    }
                }
            }
        }
    }
}
