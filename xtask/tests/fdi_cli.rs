//! `cargo xtask campaign`: the built binary on a tiny campaign and on bad specs.

use serde_json::Value;

mod common;
use common::*;

/// A small campaign: 0.5 s runs, onsets 0.2–0.3 s, the three kinds on joints 2 and 3, one
/// fault-free run per cycle, thresholds calibrated on 2 fault-free runs (blocks of 50 ms).
fn tiny_spec(families_joints: &str) -> String {
    format!(
        r#"{{
  "runs": 6, "seed": 3, "duration_s": 0.5, "dt_s": 0.001, "deadline_s": 0.05,
  "families": [
    {{"kind": "actuator_stuck", "joints": {families_joints}, "magnitude": [4.0, 8.0], "signed": true, "onset_s": [0.2, 0.3]}},
    {{"kind": "encoder_offset", "joints": [3], "magnitude": [0.01, 0.05], "signed": true, "onset_s": [0.2, 0.3]}}
  ],
  "fault_free_per_cycle": 1,
  "start_offset_rad": 0.005,
  "calibration": {{"runs": 2, "options": {{"block_s": 0.05, "floor": 0.5, "persistence": 2}}}}
}}"#
    )
}

#[test]
fn tiny_campaign_end_to_end_and_resume() {
    let dir = scratch("tiny");
    let spec = dir.join("spec_in.json");
    std::fs::write(&spec, tiny_spec("[2, 3]")).unwrap();
    let out = dir.join("out");
    let (spec_s, out_s) = (spec.to_str().unwrap(), out.to_str().unwrap());
    let o = xtask(&[
        "campaign", "--spec", spec_s, "--out", out_s, "--jobs", "2", "--quiet", "--json",
    ]);
    assert!(o.status.success(), "stderr: {}", stderr(&o));
    // One JSON line per run, ids 0..6, and a summary whose counts add up.
    let lines: Vec<Value> = std::fs::read_to_string(out.join("runs.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 6);
    let mut ids: Vec<u64> = lines.iter().map(|l| l["id"].as_u64().unwrap()).collect();
    ids.sort();
    assert_eq!(ids, (0..6).collect::<Vec<_>>());
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    // 3 slots per cycle (stuck on 2, stuck on 3, offset on 3) + 1 fault-free: 6 runs → 5 faulty.
    assert_eq!(summary["runs"], 6);
    assert_eq!(summary["faulty_runs"], 5);
    assert_eq!(summary["fault_free_runs"], 1);
    assert_eq!(summary["executed_runs"], 6);
    let d = summary["detected"].as_u64().unwrap();
    let late = summary["late"].as_u64().unwrap();
    let missed = summary["missed"].as_u64().unwrap();
    assert_eq!(d + late + missed, 5);
    // Stuck amplifiers of 4–8 V and encoder offsets of 0.6°–3° are all large: every one is
    // detected within the deadline and isolated.
    assert_eq!(d, 5, "{summary}");
    assert_eq!(summary["isolated"], 5, "{summary}");
    assert!(out.join("calibration.json").exists());
    let stdout: Value = serde_json::from_slice(&o.stdout).expect("one JSON object on stdout");
    assert_eq!(stdout["detected"], summary["detected"]);

    // Drop the last two runs and resume: only they are simulated again.
    let text = std::fs::read_to_string(out.join("runs.jsonl")).unwrap();
    let kept: String = text.lines().take(4).map(|l| format!("{l}\n")).collect();
    std::fs::write(out.join("runs.jsonl"), kept).unwrap();
    let o = xtask(&[
        "campaign", "--spec", spec_s, "--out", out_s, "--quiet", "--resume", "--json",
    ]);
    assert!(o.status.success(), "stderr: {}", stderr(&o));
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["executed_runs"], 2);
    assert_eq!(summary["resumed_runs"], 4);
    assert_eq!(summary["runs"], 6);

    // Without --resume the directory is refused.
    let o = xtask(&["campaign", "--spec", spec_s, "--out", out_s, "--quiet"]);
    assert_one_line_error(&o, &["--resume"]);

    // Resuming with another seed (another spec) or another robot file is refused before
    // anything is recomputed: the calibration and the runs on record stay as they were.
    let calibration = std::fs::read(out.join("calibration.json")).unwrap();
    let runs = std::fs::read(out.join("runs.jsonl")).unwrap();
    let o = xtask(&[
        "campaign", "--spec", spec_s, "--out", out_s, "--quiet", "--resume", "--seed", "99",
    ]);
    assert_one_line_error(&o, &["--resume", "another campaign's spec"]);
    let other_robot = dir.join("robot.json");
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../fixtures/sirts.json"
    ))
    .unwrap()
    .replacen("\"name\": \"sirts\"", "\"name\": \"sirts-copy\"", 1);
    std::fs::write(&other_robot, text).unwrap();
    let o = xtask(&[
        "campaign",
        "--spec",
        spec_s,
        "--out",
        out_s,
        "--quiet",
        "--resume",
        "--robot",
        other_robot.to_str().unwrap(),
    ]);
    assert_one_line_error(&o, &["--resume", "another robot file"]);
    assert_eq!(
        std::fs::read(out.join("calibration.json")).unwrap(),
        calibration
    );
    assert_eq!(std::fs::read(out.join("runs.jsonl")).unwrap(), runs);
}

#[test]
fn bad_specs_exit_2_and_write_nothing() {
    let dir = scratch("bad");
    // Joint 6 on a 5-joint arm.
    let spec = dir.join("joint6.json");
    std::fs::write(&spec, tiny_spec("[2, 6]")).unwrap();
    let out = dir.join("out6");
    let o = xtask(&[
        "campaign",
        "--spec",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_one_line_error(&o, &["joint 6"]);
    assert!(!out.exists());
    // A negative magnitude.
    let spec = dir.join("negative.json");
    std::fs::write(&spec, tiny_spec("[2]").replace("[4.0, 8.0]", "[-1.0, 8.0]")).unwrap();
    let o = xtask(&[
        "campaign",
        "--spec",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_one_line_error(&o, &["negative"]);
    // An onset past the end of the run.
    let spec = dir.join("late.json");
    let text = tiny_spec("[2]").replacen("\"onset_s\": [0.2, 0.3]", "\"onset_s\": [0.2, 0.6]", 1);
    std::fs::write(&spec, text).unwrap();
    let o = xtask(&[
        "campaign",
        "--spec",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_one_line_error(&o, &["onset", "0.6"]);
    // Zero runs from the command line.
    let o = xtask(&[
        "campaign",
        "--runs",
        "0",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_one_line_error(&o, &["runs"]);
    assert!(!out.exists());
}
