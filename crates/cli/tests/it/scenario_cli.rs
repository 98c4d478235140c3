//! The `scenario` command line, end to end: bad scenario files give one clear line on stderr
//! and exit code 2; good ones write their summary, CSV and SVG files.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn ftarm() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ftarm"))
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .nth(2)
        .unwrap()
        .to_path_buf()
}

/// A fresh empty folder under the target dir (no temp-dir crate needed).
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("scenario_cli-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn run(args: &[&str]) -> Output {
    ftarm().args(args).current_dir(repo()).output().unwrap()
}

/// A valid detection scenario as JSON, to be broken one way per test.
fn good() -> serde_json::Value {
    serde_json::json!({
        "kind": "detection",
        "name": "bad-case",
        "robot": "fixtures/sirts.json",
        "target": {"q_deg": [60, -4, 45, -31, 0]},
        "faults": [{"onset_s": 3.0, "model": {"kind": "amplifier_stuck", "joint": 3, "voltage": 5}}],
        "duration_s": 4.0,
        "step_s": 0.001
    })
}

/// Runs `scenario --file` on `value` and checks: exit code 2, exactly one stderr line, which
/// contains `needle`; and no output folder created.
fn refused(case: &str, value: serde_json::Value, needle: &str) {
    let dir = scratch(case);
    let file = dir.join("scenario.json");
    std::fs::write(&file, serde_json::to_string_pretty(&value).unwrap()).unwrap();
    let out_dir = dir.join("out");
    let out = run(&[
        "scenario",
        "--file",
        file.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
        "--quiet",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{case}: stderr {stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{case}: {stderr}");
    assert!(
        stderr.contains(needle),
        "{case}: expected '{needle}' in {stderr}"
    );
    assert!(!out_dir.exists(), "{case}: nothing may be written");
}

#[test]
fn unknown_field_is_refused() {
    let mut v = good();
    v["durration_s"] = 4.0.into();
    refused("unknown-field", v, "unknown field `durration_s`");
}

#[test]
fn missing_robot_is_refused() {
    let mut v = good();
    v.as_object_mut().unwrap().remove("robot");
    refused("missing-robot", v, "missing field `robot`");
}

#[test]
fn robot_file_that_does_not_exist_is_refused() {
    let mut v = good();
    v["robot"] = "fixtures/no-such-robot.json".into();
    refused(
        "absent-robot",
        v,
        "robot file 'fixtures/no-such-robot.json' not found",
    );
}

#[test]
fn negative_duration_is_refused() {
    let mut v = good();
    v["duration_s"] = (-1.0).into();
    refused(
        "negative-duration",
        v,
        "duration_s = -1 s: must be a positive number",
    );
}

#[test]
fn fault_on_joint_7_is_refused() {
    let mut v = good();
    v["faults"][0]["model"]["joint"] = 7.into();
    refused(
        "joint-7",
        v,
        "joint 7 does not exist (the robot has joints 1…5)",
    );
}

#[test]
fn fault_after_the_end_is_refused() {
    let mut v = good();
    v["faults"][0]["onset_s"] = 5.0.into();
    refused("late-fault", v, "is not before the end");
}

#[test]
fn unknown_scenario_name_is_refused() {
    let out = run(&["scenario", "no-such-scenario", "--quiet"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("no scenario 'no-such-scenario'"),
        "{stderr}"
    );
}

/// Runs the named scenario into a fresh folder `case/out` and checks it succeeded.
fn run_named(name: &str, case: &str) -> PathBuf {
    let dir = scratch(case).join("out");
    let out = run(&["scenario", name, "--out", dir.to_str().unwrap(), "--quiet"]);
    assert!(
        out.status.success(),
        "{name}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    dir
}

fn summary(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

#[test]
fn fmea_scenario_end_to_end() {
    let dir = run_named("fmea", "fmea");
    let s = summary(&dir);
    assert_eq!(s["kind"], "fmea");
    // Table 1 as printed: RPN = O·S·D, the brake's deterioration (2·3·2 = 12) first.
    let table1 = &s["analyses"][0];
    assert_eq!(table1["file"], "actuators");
    assert_eq!(table1["rpn"]["brake-deterioration"], 12);
    assert_eq!(table1["ranking"][0], "brake-deterioration");
    assert_eq!(table1["rows"], 6);
    assert_eq!(s["analyses"][1]["file"], "sirts");
    for f in [
        "actuators.md",
        "actuators.csv",
        "actuators.json",
        "actuators_rpn.svg",
        "sirts_rpn.svg",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let svg = std::fs::read_to_string(dir.join("actuators_rpn.svg")).unwrap();
    assert!(
        svg.contains("Risk Priority Number"),
        "axis label in the SVG"
    );
    assert!(svg.contains("brake-deterioration"), "bar labels in the SVG");
}

#[test]
fn workspace_scenario_end_to_end() {
    let dir = run_named("workspace", "workspace");
    let s = summary(&dir);
    assert_eq!(s["kind"], "workspace");
    assert_eq!(s["units"]["full_volume"], "m^3");
    // Locking a joint can only shrink the workspace: 0 < kept ≤ 1 and a smaller volume.
    let full = s["full_volume"].as_f64().unwrap();
    let lock = &s["locks"][0];
    assert_eq!(lock["joint"], 3);
    let kept = lock["kept_fraction"].as_f64().unwrap();
    assert!(kept > 0.0 && kept <= 1.0, "{kept}");
    assert!(lock["volume_m3"].as_f64().unwrap() < full);
    for f in ["workspace.svg", "points_full.csv", "points_lock3.csv"] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let svg = std::fs::read_to_string(dir.join("workspace.svg")).unwrap();
    assert!(svg.contains("height z [m]") && svg.contains("joint 3 locked at 0°"));
}

#[test]
fn fmea_check_rejects_zero_runs() {
    let dir = scratch("fmea-check-zero").join("out");
    let out = run(&[
        "fmea-check",
        "fixtures/fmea/actuators.json",
        "--out",
        dir.to_str().unwrap(),
        "--runs",
        "0",
        "--quiet",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(stderr.contains("--runs must be at least 1"), "{stderr}");
    assert!(!dir.exists());
}

/// `scenario accommodation` end to end (§5, Fig. 9): the fault is detected within 20 ms, the
/// joint is braked and locked at 0° (the file's `lock_at: initial`), the arm ends at the §5.1
/// alternative (60, 18, 0, −8, 0)° within half a degree, and the tool error the summary reports
/// is the one FK of the final angles gives (checked by the `fk` command, an independent path).
#[test]
fn accommodation_scenario_end_to_end() {
    let dir = run_named("accommodation", "accommodation");
    let s = summary(&dir);
    let f = |k: &str| s[k].as_f64().unwrap_or_else(|| panic!("{k}: {}", s[k]));
    let t_alarm = f("detection_time");
    assert!(t_alarm > 3.0 && t_alarm <= 3.02, "{t_alarm}");
    assert!(f("task_resumed_time") > t_alarm);
    assert_eq!(s["limits_respected"], true);
    assert_eq!(s["end_to_end"]["lock_angle_deg"], 0.0);
    let q: Vec<f64> = s["final_q_deg"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    for (a, b) in q.iter().zip([60.0, 18.4, 0.0, -8.4, 0.0]) {
        assert!((a - b).abs() < 0.5, "{q:?}");
    }
    let qs: Vec<String> = q.iter().map(|x| x.to_string()).collect();
    let fk = run(&[
        "fk",
        "--robot",
        "fixtures/sirts.json",
        "--q",
        &qs.join(","),
        "--deg",
        "--json",
    ]);
    let fk: serde_json::Value = serde_json::from_slice(&fk.stdout).unwrap();
    let p: Vec<f64> = fk["position"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let target = [0.30, 0.519_615_242_270_663_2, 0.80];
    let e = (0..3)
        .map(|i| (p[i] - target[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    // final_q is rounded to 0.001°: about 1e-5 m of tool position at this reach.
    assert!(
        (e - f("final_position_error_m")).abs() < 2e-4,
        "{e} vs {}",
        f("final_position_error_m")
    );
    // The CSV: a header and one row per recorded tick, with the phase column.
    let csv = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.starts_with("t [s],theta1 [deg]") && header.ends_with(",alarm [flag],phase"));
    assert!(csv.lines().count() > 5000 && csv.contains(",reconfiguring\n"));
    for svg in [
        "end_to_end_angles.svg",
        "end_to_end_voltages.svg",
        "tool_error.svg",
        "configurations.svg",
    ] {
        let text = std::fs::read_to_string(dir.join(svg)).unwrap();
        assert!(
            text.contains("time t [s]") || svg == "configurations.svg",
            "{svg}"
        );
    }
}

/// An accommodation run too short for its own reconfigured move is refused, not cut short.
#[test]
fn accommodation_shorter_than_its_move_is_refused() {
    let mut v: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(repo().join("fixtures/scenarios/accommodation.json")).unwrap(),
    )
    .unwrap();
    v["duration_s"] = serde_json::json!(4.0);
    refused(
        "accommodation-short",
        v,
        "ends before the reconfigured move",
    );
}

#[test]
fn bad_lqr_and_kalman_weights_are_refused() {
    let with = |controller: serde_json::Value| {
        let mut v = good();
        v["kind"] = "operating-point".into();
        v["faults"] = serde_json::json!([]);
        v["controller"] = controller;
        v
    };
    let q = serde_json::json!([1, 1, 1, 1, 1, 0, 0, 0, 0, 0]);
    refused(
        "lqr-short-q",
        with(serde_json::json!({"method": "lqr", "q_diag": [1, 1], "r_diag": [1, 1, 1, 1, 1]})),
        "controller.q_diag has 2 entries: expected 10",
    );
    refused(
        "lqr-zero-r",
        with(serde_json::json!({"method": "lqr", "q_diag": q, "r_diag": [1, 1, 0, 1, 1]})),
        "controller.r_diag[3] = 0",
    );
    refused(
        "lqr-no-weights",
        with(serde_json::json!({"method": "lqr"})),
        "needs either q_diag and r_diag, or bryson",
    );
    refused(
        "weights-without-lqr",
        with(serde_json::json!({"q_diag": q, "r_diag": [1, 1, 1, 1, 1]})),
        "only used with \"method\": \"lqr\"",
    );
    refused(
        "kalman-negative-w",
        with(
            serde_json::json!({"observer": "kalman", "w_diag": [0, 0, 0, 0, 0, 1, 1, 1, 1, -1], "v_diag": [1, 1, 1, 1, 1]}),
        ),
        "controller.w_diag[10] = -1",
    );
    // Position weights that leave joint 1 (a free double integrator about the vertical)
    // unweighted: the control crate's typed error, on one line.
    refused(
        "lqr-undetectable",
        with(
            serde_json::json!({"method": "lqr", "q_diag": [0, 1, 1, 1, 1, 0, 0, 0, 0, 0], "r_diag": [1, 1, 1, 1, 1]}),
        ),
        "not detectable",
    );
}

/// Issue 13, redundancy used: the Panda's accommodation file (priority pose, joint 3 locked
/// where braked) keeps the whole tool pose — checked here with the `fk` command on the
/// reported angles, an independent path — and says so; the UR5's says the pose is out of reach
/// of five joints and falls back to position first, which it meets.
#[test]
fn real_arm_accommodation_files_keep_or_refuse_the_pose() {
    let file = |name: &str| format!("fixtures/scenarios/accommodation-{name}.json");
    let go = |name: &str| {
        let dir = scratch(&format!("real-arm-{name}")).join("out");
        let out = run(&[
            "scenario",
            "--file",
            &file(name),
            "--out",
            dir.to_str().unwrap(),
            "--quiet",
        ]);
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        summary(&dir)
    };
    let pose = |robot: &str, q: &[f64]| {
        let qs: Vec<String> = q.iter().map(|x| x.to_string()).collect();
        let fk = run(&[
            "fk",
            "--robot",
            robot,
            "--q",
            &qs.join(","),
            "--deg",
            "--json",
        ]);
        assert!(
            fk.status.success(),
            "{}",
            String::from_utf8_lossy(&fk.stderr)
        );
        serde_json::from_slice::<serde_json::Value>(&fk.stdout).unwrap()
    };
    let nums = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };

    let s = go("panda");
    let acc = &s["accommodated"];
    assert_eq!(acc["pose_reached"], true, "{acc}");
    assert_eq!(acc["priority"], "pose");
    let q = nums(&acc["solution"]["q_deg"]);
    assert_eq!(q[2], 18.0);
    let (a, b) = (
        pose("fixtures/robots/panda_assumed_motors.json", &q),
        pose(
            "fixtures/robots/panda_assumed_motors.json",
            &[20.0, -30.0, 15.0, -120.0, 10.0, 100.0, 40.0],
        ),
    );
    let (pa, pb) = (nums(&a["position"]), nums(&b["position"]));
    let e = (0..3).map(|i| (pa[i] - pb[i]).powi(2)).sum::<f64>().sqrt();
    // q_deg is rounded to 0.001°: a few µm at the Panda's reach.
    assert!(e < 1e-3, "{e} m");
    assert!(acc["solution"]["orientation_error_deg"].as_f64().unwrap() < 0.1);
    assert_eq!(
        s["pose_fault_tolerance"]["keeps_pose_per_joint"],
        serde_json::json!(vec![true; 7])
    );
    // End to end on the robot file with assumed motors: the stuck amplifier detected within
    // 20 ms on joint 3, no false alarm; joint 3 locked where the brake stopped it; the tool
    // ends within 1 mm and 0.1° of its pose, limits respected.
    let e = &s["end_to_end"];
    let f = |v: &serde_json::Value| v.as_f64().unwrap();
    assert_eq!(e["detection"]["joint"], 3);
    assert_eq!(e["detection"]["false_alarms"], 0);
    assert!(f(&e["detection"]["delay_s"]) > 0.0 && f(&e["detection"]["delay_s"]) < 0.02);
    assert_eq!(f(&e["lock_angle_deg"]), f(&e["braking_angle_deg"]));
    assert_eq!(e["alternative"]["met"], "pose");
    assert!(f(&e["final_position_error_m"]) < 1e-3, "{e}");
    assert!(
        f(&e["final_orientation_error_rad"]).to_degrees() < 0.1,
        "{e}"
    );
    assert_eq!(e["limits_respected"], true);
    assert_eq!(e["reduced_states"], 12);

    // The xArm7 (7R, its URDF with assumed motors): the same, joint 3 locked where its brake
    // (21 N·m, the file's) stopped it, priority pose kept by the six joints left.
    let s = go("xarm7");
    let acc = &s["accommodated"];
    assert_eq!(acc["pose_reached"], true, "{acc}");
    assert_eq!(acc["priority"], "pose");
    assert_eq!(
        s["pose_fault_tolerance"]["keeps_pose_per_joint"],
        serde_json::json!(vec![true; 7])
    );
    let e = &s["end_to_end"];
    let f = |v: &serde_json::Value| v.as_f64().unwrap();
    assert_eq!(e["detection"]["joint"], 3, "{e}");
    assert_eq!(e["detection"]["false_alarms"], 0);
    assert!(f(&e["detection"]["delay_s"]) > 0.0 && f(&e["detection"]["delay_s"]) < 0.02);
    assert_eq!(f(&e["lock_angle_deg"]), f(&e["braking_angle_deg"]));
    assert_eq!(e["alternative"]["met"], "pose");
    assert!(f(&e["final_position_error_m"]) < 1e-3, "{e}");
    assert!(
        f(&e["final_orientation_error_rad"]).to_degrees() < 0.1,
        "{e}"
    );
    assert_eq!(e["limits_respected"], true);
    assert_eq!(e["reduced_states"], 12);

    let s = go("ur5");
    let acc = &s["accommodated"];
    assert_eq!(acc["pose_reached"], false, "{acc}");
    assert_eq!(acc["priority"], "position");
    assert!(
        acc["pose_refused"]
            .as_str()
            .unwrap()
            .contains("unreachable")
    );
    assert_eq!(acc["solution"]["met"], "position");
    assert_eq!(s["pose"]["reachable"], false);
    assert_eq!(
        s["pose_fault_tolerance"]["keeps_pose_per_joint"],
        serde_json::json!(vec![false; 6])
    );
    // End to end with the assumed motors and the fdi monitor on the UR5's y axes: detected and
    // isolated to joint 3 within 20 ms, no false alarm, locked where braked; the position is
    // met within 1 mm with the limits respected (the orientation cannot be, and is not claimed).
    let e = &s["end_to_end"];
    let f = |v: &serde_json::Value| v.as_f64().unwrap();
    assert_eq!(e["detection"]["joint"], 3, "{e}");
    assert_eq!(e["detection"]["false_alarms"], 0);
    assert!(f(&e["detection"]["delay_s"]) > 0.0 && f(&e["detection"]["delay_s"]) < 0.02);
    assert_eq!(f(&e["lock_angle_deg"]), f(&e["braking_angle_deg"]));
    assert!(f(&e["final_position_error_m"]) < 1e-3, "{e}");
    assert_eq!(e["limits_respected"], true);
}

/// Issue 13: a detection scenario file with no controller and no detector block on a 6R and
/// two 7R arms (their URDFs with assumed motor data): the stuck amplifier of joint 3 at t = 3 s
/// is detected within 20 ms and isolated to joint 3's actuator, with no false alarm.
#[test]
fn detection_scenario_files_for_the_ur5_the_panda_and_the_xarm7() {
    for name in ["ur5", "panda", "xarm7"] {
        let file = repo().join(format!("fixtures/scenarios/detection-{name}.json"));
        let doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
        assert!(doc.get("controller").is_none() && doc.get("detector").is_none());
        let dir = scratch(&format!("detection-{name}")).join("out");
        let out = run(&[
            "scenario",
            "--file",
            file.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
            "--quiet",
        ]);
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let s = summary(&dir);
        assert_eq!(s["false_alarms"], 0, "{name}");
        assert_eq!(s["quantised"], true, "{name}");
        let delay = s["detection_delay"].as_f64().expect("detected");
        assert!((0.0..=0.020).contains(&delay), "{name}: delay {delay}");
        assert_eq!(s["isolated_joint"], 3, "{name}");
        assert_eq!(s["isolated_component"], "actuator", "{name}");
    }
}
