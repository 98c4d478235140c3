//! Hostile input and failing writes (issues 16 and 27): for every class of the issues, one `error:` line
//! and exit 2 (or a correct result), within seconds; a failed run leaves its output folder as
//! it was. Plus a seeded property test that feeds mutated robot, FMEA (JSON and CSV) and
//! campaign files to the loaders and asserts a typed error or a valid value, never a panic
//! (the scenario loader's twin lives in crates/report/src/spec.rs, as the loader is the
//! binary's).

use crate::common;

use common::{assert_one_line_error, fixture, ftarm, json_of, scratch, stderr};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Runs ftarm and fails when it takes longer than `limit` (a hang or an allocation spree).
fn within(limit: Duration, args: &[&str]) -> Output {
    let t = Instant::now();
    let o = ftarm(args);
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
    let mut child = Command::new(env!("CARGO_BIN_EXE_ftarm"))
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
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
        let o = ftarm(args);
        assert_one_line_error(&o, &[needle, "--help"]);
        assert!(stderr(&o).starts_with("error: "), "{}", stderr(&o));
    }
    // The hint names the innermost subcommand given.
    let o = ftarm(&["campaign", "merge", "--bogus"]);
    assert_one_line_error(&o, &["--bogus", "`ftarm campaign merge --help`"]);
    // --help and --version are not errors.
    let o = ftarm(&["fk", "--help"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&o.stdout).contains("Usage:"));
    assert_eq!(ftarm(&["--version"]).status.code(), Some(0));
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
    let o = ftarm(&[
        "campaign", "--spec", &spec, "--out", out_s, "--quiet", "--json",
    ]);
    json_of(&o);
    let before = snapshot(&out);
    assert!(before.contains_key("calibration.json"));
    let o = ftarm(&[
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
    let o = ftarm(&[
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
    let o = ftarm(&["scenario", "--file", &f, "--out", out_s, "--quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    std::fs::remove_file(out.join("angles.svg")).unwrap();
    std::fs::create_dir(out.join("angles.svg")).unwrap();
    std::fs::write(out.join("summary.json"), "the user's own").unwrap();
    let before = snapshot(&out);
    let o = ftarm(&["scenario", "--file", &f, "--out", out_s, "--quiet"]);
    assert_one_line_error(&o, &["angles.svg", "is a folder"]);
    assert_eq!(snapshot(&out), before);

    // fmea-check: its report in the way.
    let fc = dir.join("fmea_check");
    std::fs::create_dir_all(fc.join("fmea_check.md")).unwrap();
    std::fs::write(fc.join("keep.txt"), "mine").unwrap();
    let before = snapshot(&fc);
    let o = ftarm(&[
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
    let o = ftarm(&[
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
    let o = ftarm(&[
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
    let o = ftarm(&[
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
        json_of(&ftarm(&[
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
    let o = ftarm(&[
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

// ---- Round 2 (issue 27): repeated URDF names, non-finite figures, long runs -----------------

/// `fixtures/sirts.urdf` with `from` replaced by `to` (once), written to `dir/name`.
fn urdf_with(dir: &Path, name: &str, from: &str, to: &str) -> String {
    let text = std::fs::read_to_string(fixture("sirts.urdf")).unwrap();
    assert!(text.contains(from), "{from} not in sirts.urdf");
    write(dir, name, &text.replacen(from, to, 1))
}

/// The URDF commands a user reaches a file through: import, FK, workspace.
fn urdf_commands<'a>(file: &'a str, out: &'a str) -> Vec<Vec<&'a str>> {
    vec![
        vec!["urdf", "--robot", file],
        vec!["fk", "--robot", file, "--q", "0,0,0,0,0", "--json"],
        vec![
            "workspace",
            "--robot",
            file,
            "--samples",
            "100",
            "--out",
            out,
            "--json",
        ],
    ]
}

#[test]
fn class7_a_urdf_with_a_repeated_joint_or_link_name_is_refused_naming_it() {
    let dir = scratch("urdf_dup");
    let out = dir.join("w");
    let out = out.to_str().unwrap();
    let joint = urdf_with(
        &dir,
        "joint.urdf",
        r#"<joint name="joint2""#,
        r#"<joint name="joint1""#,
    );
    let link = urdf_with(
        &dir,
        "link.urdf",
        r#"<link name="link3">"#,
        r#"<link name="link2">"#,
    );
    for (file, needles) in [
        (&joint, ["two joints", "'joint1'"]),
        (&link, ["two links", "'link2'"]),
    ] {
        for args in urdf_commands(file, out) {
            let o = within(QUICK, &args);
            assert_one_line_error(&o, &needles);
        }
    }
    assert!(!dir.join("w").exists());
}

#[test]
fn class7_a_voxel_larger_than_the_workspace_or_too_small_for_the_budget_is_refused() {
    let dir = scratch("ws_voxel");
    let out = dir.join("w");
    let out = out.to_str().unwrap();
    for (voxel, needles) in [
        (
            "--voxel=1e308",
            ["larger than the workspace's bounding box", "1e308"],
        ),
        (
            "--voxel=1e-300",
            ["too small for the sample budget", "1e-300"],
        ),
    ] {
        let o = within(
            QUICK,
            &[
                "workspace",
                "--robot",
                "fixtures/sirts.json",
                "--samples",
                "100",
                voxel,
                "--out",
                out,
                "--json",
            ],
        );
        assert_one_line_error(&o, &needles);
    }
    assert!(!dir.join("w").exists());
}

/// sirts.urdf with joint3's origin huge (finite, so the file loads: `1e308 0 0`), and with
/// one whose length overflows (`1.7e308` thrice), written to `dir`.
fn extreme_origins(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(fixture("sirts.urdf")).unwrap();
    let at = text.find(r#"<joint name="joint3""#).unwrap();
    let k = at + text[at..].find("xyz=\"").unwrap() + 5;
    let end = k + text[k..].find('"').unwrap();
    ["1e308 0 0", "1.7e308 1.7e308 1.7e308"]
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let mut t = text.clone();
            t.replace_range(k..end, v);
            write(dir, &format!("extreme{i}.urdf"), &t)
        })
        .collect()
}

#[test]
fn class7_an_extreme_joint_origin_gives_an_error_naming_the_joint() {
    let dir = scratch("ws_origin");
    let out = dir.join("w");
    let out = out.to_str().unwrap();
    for f in extreme_origins(&dir) {
        let o = within(
            QUICK,
            &[
                "workspace",
                "--robot",
                &f,
                "--samples",
                "100",
                "--out",
                out,
                "--json",
            ],
        );
        assert_one_line_error(&o, &["joint 3", "joint3"]);
    }
    assert!(!dir.join("w").exists());
}

/// An FMEA file of `rows` failure modes, each linked to a fault of the 5R arm (the linked rows
/// of fixtures/fmea/sirts.json, repeated with new ids).
fn big_fmea(dir: &Path, rows: usize) -> String {
    let text = std::fs::read_to_string(fixture("fmea/sirts.json")).unwrap();
    let mut a: serde_json::Value = serde_json::from_str(&text).unwrap();
    let linked: Vec<serde_json::Value> = a["rows"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| r.get("fault").is_some())
        .cloned()
        .collect();
    let many: Vec<serde_json::Value> = (0..rows)
        .map(|k| {
            let mut r = linked[k % linked.len()].clone();
            r["id"] = format!("row-{k}").into();
            r
        })
        .collect();
    a["rows"] = many.into();
    write(dir, "big.json", &a.to_string())
}

#[test]
fn class7_fmea_check_refuses_a_run_budget_over_the_limit_before_simulating() {
    let dir = scratch("fmea_budget");
    let f = big_fmea(&dir, 5000);
    let out = dir.join("o");
    let o = within(
        QUICK,
        &[
            "fmea-check",
            &f,
            "--runs",
            "1000",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert_one_line_error(&o, &["× --runs 1000", "over the limit of 1000000"]);
    assert!(!out.exists());
}

#[test]
fn class7_a_long_fmea_check_shows_progress_on_a_terminal() {
    let dir = scratch("fmea_progress");
    let f = big_fmea(&dir, 5000);
    let out = dir.join("o");
    let log = dir.join("tty.log");
    // `script` gives the program a terminal; its output is copied to `log` as it comes.
    let cmd = format!(
        "{} fmea-check {f} --runs 1 --out {}",
        env!("CARGO_BIN_EXE_ftarm"),
        out.display()
    );
    let mut child = Command::new("script")
        .args(["-qfec", &cmd, log.to_str().unwrap()])
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("script (util-linux) runs");
    let t = Instant::now();
    let mut seen = false;
    while t.elapsed() < Duration::from_secs(30) && !seen {
        std::thread::sleep(Duration::from_millis(200));
        let text = std::fs::read(&log).unwrap_or_default();
        seen = String::from_utf8_lossy(&text).contains("fmea-check runs");
    }
    let _ = child.kill();
    let _ = child.wait();
    // `script` runs the program in its own session (it gets SIGHUP when the terminal closes);
    // end it by its output path in case it did not.
    let _ = Command::new("pkill")
        .args(["-f", &out.display().to_string()])
        .status();
    assert!(
        seen,
        "no progress bar within 30 s: {:?}",
        std::fs::read_to_string(&log)
    );
}

/// The JSON keys that docs/architecture.md says may be `null` (its section "Absent values in
/// JSON outputs": the first `key` of each table row).
fn documented_nulls() -> Vec<String> {
    let doc = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../docs/architecture.md"
    ))
    .unwrap();
    let start = doc
        .find("## Absent values in JSON outputs")
        .expect("the section exists");
    let section = &doc[start + 3..];
    let section = &section[..section.find("\n## ").unwrap_or(section.len())];
    let keys: Vec<String> = section
        .lines()
        .filter_map(|l| l.strip_prefix("| `"))
        .filter_map(|l| l.split('`').next())
        .map(String::from)
        .collect();
    assert!(!keys.is_empty(), "no keys in the section");
    keys
}

/// Every number under `v` is finite (serde_json has no NaN: a non-finite f64 prints as null),
/// and every null stands at a documented key (its own, or its array's).
fn check_json(
    v: &serde_json::Value,
    key: &str,
    path: &str,
    allowed: &[String],
    bad: &mut Vec<String>,
) {
    match v {
        serde_json::Value::Null if !allowed.iter().any(|k| k == key) => {
            bad.push(format!("null at {path}"))
        }
        serde_json::Value::Number(n) if !n.as_f64().is_some_and(f64::is_finite) => {
            bad.push(format!("{n} at {path}"))
        }
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                check_json(x, key, &format!("{path}[{i}]"), allowed, bad);
            }
        }
        serde_json::Value::Object(o) => {
            for (k, x) in o {
                check_json(x, k, &format!("{path}.{k}"), allowed, bad);
            }
        }
        _ => {}
    }
}

#[test]
fn class7_every_json_command_prints_finite_numbers_and_only_documented_nulls() {
    let allowed = documented_nulls();
    let dir = scratch("json_finite");
    let d = |name: &str| dir.join(name).display().to_string();
    let spec = write(&dir, "spec.json", &campaign_spec(serde_json::json!({})));
    let extreme = extreme_origins(&dir);
    // The paper's arm (with its motors) with joint 3's length d huge, and overflowing.
    let arm: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fixture("sirts.json")).unwrap()).unwrap();
    let extreme_arm: Vec<String> = [1e300, 1.7e308]
        .iter()
        .enumerate()
        .map(|(i, d)| {
            let mut a = arm.clone();
            a["joints"][2]["placement"]["mdh"]["d"] = (*d).into();
            write(&dir, &format!("extreme{i}.json"), &a.to_string())
        })
        .collect();
    let q5 = "0.3,-0.2,0.9,0.1,-0.4";
    let mut cmds: Vec<Vec<String>> = Vec::new();
    let mut add = |args: &[&str]| cmds.push(args.iter().map(|a| a.to_string()).collect());
    let robots = [
        "fixtures/sirts.json",
        &extreme[0],
        &extreme[1],
        &extreme_arm[0],
        &extreme_arm[1],
    ];
    for robot in robots {
        add(&["fk", "--robot", robot, "--q", q5, "--frames", "--json"]);
        add(&[
            "workspace",
            "--robot",
            robot,
            "--samples",
            "500",
            "--out",
            &d("w"),
            "--json",
        ]);
        add(&[
            "dynamics",
            "--robot",
            robot,
            "--q",
            q5,
            "--qd",
            q5,
            "--v",
            "1,2,3,4,5",
            "--json",
        ]);
        add(&["linearise", "--robot", robot, "--q", q5, "--json"]);
        add(&["place", "--robot", robot, "--q", q5, "--json"]);
        add(&["bench", "--robot", robot, "--json"]);
    }
    add(&[
        "fk",
        "--robot",
        "fixtures/robots/ur5_robot.urdf",
        "--tip",
        "tool0",
        "--q",
        "0,1,2,3,4,5",
        "--json",
    ]);
    add(&[
        "dynamics",
        "--robot",
        "fixtures/robots/ur5_robot.urdf",
        "--tip",
        "tool0",
        "--q",
        "0.1,0.2,0.3,0.4,0.5,0.6",
        "--qdd",
        "1,1,1,1,1,1",
        "--json",
    ]);
    add(&[
        "workspace",
        "--robot",
        "fixtures/sirts.json",
        "--samples",
        "500",
        "--lock",
        "3=0",
        "--deg",
        "--out",
        &d("wl"),
        "--json",
    ]);
    add(&[
        "workspace",
        "--robot",
        "fixtures/sirts.json",
        "--samples",
        "100",
        "--voxel=1e308",
        "--out",
        &d("wv"),
        "--json",
    ]);
    add(&[
        "ik",
        "--robot",
        "fixtures/sirts.json",
        "--position",
        "0.3003,0.5201,0.7997",
        "--pitch",
        "10",
        "--deg",
        "--json",
    ]);
    add(&[
        "ik",
        "--robot",
        "fixtures/sirts.json",
        "--position",
        "0.3003,0.52014,0.79965",
        "--pitch",
        "10",
        "--deg",
        "--lock",
        "3=0",
        "--priority",
        "orientation",
        "--json",
    ]);
    add(&["linearise", "--robot", "fixtures/sirts.json", "--json"]);
    add(&["place", "--robot", "fixtures/sirts.json", "--json"]);
    add(&[
        "place",
        "--robot",
        "fixtures/robots/panda_assumed_motors.json",
        "--position",
        "0.45,0.2,0.35",
        "--rpy",
        "180,0,0",
        "--deg",
        "--json",
    ]);
    add(&["fmea", "fixtures/fmea/sirts.json", "--json"]);
    add(&[
        "campaign",
        "--spec",
        &spec,
        "--out",
        &d("c"),
        "--quiet",
        "--json",
    ]);
    add(&[
        "campaign",
        "--spec",
        &spec,
        "--shard",
        "1/2",
        "--out",
        &d("c1"),
        "--quiet",
    ]);
    add(&[
        "campaign",
        "--spec",
        &spec,
        "--shard",
        "2/2",
        "--out",
        &d("c2"),
        "--quiet",
    ]);
    add(&[
        "campaign",
        "merge",
        &d("c1"),
        &d("c2"),
        "--out",
        &d("cm"),
        "--json",
    ]);
    let mut names: Vec<String> = std::fs::read_dir(fixture("scenarios"))
        .unwrap()
        .map(|e| {
            e.unwrap()
                .path()
                .file_stem()
                .unwrap()
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    names.sort();
    for name in &names {
        add(&[
            "scenario",
            name,
            "--out",
            &d(&format!("s-{name}")),
            "--quiet",
            "--json",
        ]);
    }
    let mut bad = Vec::new();
    for args in &cmds {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = ftarm(&args);
        match o.status.code() {
            Some(0) if args.contains(&"--json") => {
                let v = json_of(&o);
                let mut found = Vec::new();
                check_json(&v, "", "", &allowed, &mut found);
                bad.extend(found.into_iter().map(|f| format!("{args:?}: {f}")));
            }
            Some(0) => {}
            _ => assert_one_line_error(&o, &[]),
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

// ---- The loaders under mutation --------------------------------------------------------------

mod mutated {
    use super::fixture;
    use crate::common::mutate::{config, edits, mutate, named_edits};
    use proptest::prelude::*;

    /// The first link or joint name that the URDF text gives twice, read independently of the
    /// loader (each `<link name=…` / `<joint name=…` element in document order).
    fn repeated_name(text: &str) -> Option<(&'static str, String)> {
        let mut seen: Vec<(&'static str, String)> = Vec::new();
        for element in ["link", "joint"] {
            let open = format!("<{element} name=\"");
            let mut from = 0;
            while let Some(k) = text[from..].find(&open) {
                let s = from + k + open.len();
                let Some(len) = text[s..].find('"') else {
                    break;
                };
                let item = (element, text[s..s + len].to_string());
                if seen.contains(&item) {
                    return Some(item);
                }
                seen.push(item);
                from = s + len;
            }
        }
        None
    }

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
        fn urdf_files(e in named_edits()) {
            let text = mutate(&read("sirts.urdf"), &e);
            match ftarm_kinematics::Robot::from_urdf_str(&text) {
                Ok(robot) => {
                    // A valid value, whose names are unique, and whose FK and workspace run.
                    prop_assert!(robot.dof() >= 1);
                    prop_assert!(repeated_name(&text).is_none(), "{:?}", repeated_name(&text));
                    let _ = robot.chain().forward(&vec![0.1; robot.dof()]);
                    let opts = ftarm_kinematics::workspace::WorkspaceOptions {
                        sampling: ftarm_kinematics::workspace::Sampling::Random { samples: 50, seed: 1 },
                        voxel_size: 0.05,
                    };
                    if let Ok(w) = ftarm_kinematics::workspace::sample(robot.chain(), &opts, None) {
                        prop_assert!(w.volume().is_finite() && w.bbox_volume().is_finite());
                    }
                }
                Err(ftarm_kinematics::KinematicsError::UrdfDuplicateName { element, name }) => {
                    prop_assert_eq!(repeated_name(&text), Some((element, name)));
                }
                Err(_) => {}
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
