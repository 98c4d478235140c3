//! `cargo xtask campaign`: the built binary on a tiny campaign and on bad specs.

use serde_json::Value;

use crate::common;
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
    let o = ftarm(&[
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
    let o = ftarm(&[
        "campaign", "--spec", spec_s, "--out", out_s, "--quiet", "--resume", "--json",
    ]);
    assert!(o.status.success(), "stderr: {}", stderr(&o));
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["executed_runs"], 2);
    assert_eq!(summary["resumed_runs"], 4);
    assert_eq!(summary["runs"], 6);

    // Without --resume the directory is refused.
    let o = ftarm(&["campaign", "--spec", spec_s, "--out", out_s, "--quiet"]);
    assert_one_line_error(&o, &["--resume"]);

    // Resuming with another seed (another spec) or another robot file is refused before
    // anything is recomputed: the calibration and the runs on record stay as they were.
    let calibration = std::fs::read(out.join("calibration.json")).unwrap();
    let runs = std::fs::read(out.join("runs.jsonl")).unwrap();
    let o = ftarm(&[
        "campaign", "--spec", spec_s, "--out", out_s, "--quiet", "--resume", "--seed", "99",
    ]);
    assert_one_line_error(&o, &["--resume", "another campaign's spec"]);
    let other_robot = dir.join("robot.json");
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/sirts.json"
    ))
    .unwrap()
    .replacen("\"name\": \"sirts\"", "\"name\": \"sirts-copy\"", 1);
    std::fs::write(&other_robot, text).unwrap();
    let o = ftarm(&[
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
    let o = ftarm(&[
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
    let o = ftarm(&[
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
    let o = ftarm(&[
        "campaign",
        "--spec",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_one_line_error(&o, &["onset", "0.6"]);
    // Zero runs from the command line.
    let o = ftarm(&[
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

/// A bad `uncertainty` block is refused naming its field, one line, exit 2, before any run
/// or file: a mass that would go ≤ 0, a negative range, an inertia that would lose
/// positive-definiteness.
#[test]
fn bad_uncertainty_blocks_exit_2_naming_the_field() {
    let dir = scratch("bad_uncertainty");
    let out = dir.join("out");
    for (block, field) in [
        (r#"{"mass_rel": 1.0}"#, "uncertainty.mass_rel"),
        (r#"{"coulomb_rel": -0.1}"#, "uncertainty.coulomb_rel"),
        (r#"{"inertia_rel": 1.2}"#, "uncertainty.inertia_rel"),
        (
            r#"{"payload": {"mass_kg": [-1.0, 2.0]}}"#,
            "uncertainty.payload.mass_kg",
        ),
    ] {
        let spec = dir.join("spec.json");
        let text = tiny_spec("[2]").replacen(
            "\"fault_free_per_cycle\": 1,",
            &format!("\"fault_free_per_cycle\": 1, \"uncertainty\": {block},"),
            1,
        );
        std::fs::write(&spec, text).unwrap();
        let o = ftarm(&[
            "campaign",
            "--spec",
            spec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ]);
        assert_one_line_error(&o, &[field]);
        assert!(!out.exists(), "{field}: nothing written");
    }
}

/// The summary's fields that depend on how the campaign was run (threads, time, paths, shard),
/// not on what it found.
const RUN_FIELDS: [&str; 7] = [
    "jobs",
    "wall_time_s",
    "runs_file",
    "executed_runs",
    "resumed_runs",
    "shard",
    "merged_shards",
];

fn findings(path: &std::path::Path) -> Value {
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    for k in RUN_FIELDS {
        v.as_object_mut().unwrap().remove(k);
    }
    v
}

#[test]
fn three_shards_in_separate_processes_merge_to_the_unsharded_campaign() {
    let dir = scratch("shards");
    let spec = dir.join("spec_in.json");
    // 8 runs over 3 shards: slices of 3, 3 and 2 runs.
    std::fs::write(
        &spec,
        tiny_spec("[2, 3]").replace("\"runs\": 6", "\"runs\": 8"),
    )
    .unwrap();
    let spec_s = spec.to_str().unwrap();
    let whole = dir.join("whole");
    let o = ftarm(&[
        "campaign",
        "--spec",
        spec_s,
        "--out",
        whole.to_str().unwrap(),
        "--jobs",
        "1",
        "--quiet",
    ]);
    assert!(o.status.success(), "stderr: {}", stderr(&o));

    // The three shards at once, each its own process.
    let shard_dirs: Vec<std::path::PathBuf> =
        (1..=3).map(|k| dir.join(format!("shard{k}"))).collect();
    let children: Vec<std::process::Child> = shard_dirs
        .iter()
        .enumerate()
        .map(|(k, d)| {
            std::process::Command::new(env!("CARGO_BIN_EXE_ftarm"))
                .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
                .args(["campaign", "--spec", spec_s, "--out"])
                .arg(d)
                .args(["--shard", &format!("{}/3", k + 1), "--jobs", "1", "--quiet"])
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    for c in children {
        let o = c.wait_with_output().unwrap();
        assert!(o.status.success(), "stderr: {}", stderr(&o));
    }
    for (k, d) in shard_dirs.iter().enumerate() {
        let n = std::fs::read_to_string(d.join("runs.jsonl"))
            .unwrap()
            .lines()
            .count();
        assert_eq!(n, [3, 3, 2][k]);
    }
    let merged = dir.join("merged");
    let mut args = vec!["campaign", "merge", "--out", merged.to_str().unwrap()];
    // Any order.
    for d in shard_dirs.iter().rev() {
        args.push(d.to_str().unwrap());
    }
    let o = ftarm(&args);
    assert!(o.status.success(), "stderr: {}", stderr(&o));
    assert_eq!(
        findings(&merged.join("summary.json")),
        findings(&whole.join("summary.json"))
    );
    // The runs, one line each in id order, are the unsharded campaign's.
    let sorted = |p: &std::path::Path| {
        let mut l: Vec<Value> = std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        l.sort_by_key(|v| v["id"].as_u64());
        l
    };
    assert_eq!(
        sorted(&merged.join("runs.jsonl")),
        sorted(&whole.join("runs.jsonl"))
    );
    for f in [
        "calibration.json",
        "robot_file.json",
        "robot_chain.json",
        "spec.json",
    ] {
        assert_eq!(
            std::fs::read(merged.join(f)).unwrap(),
            std::fs::read(whole.join(f)).unwrap(),
            "{f}"
        );
    }

    // Merging again into the now full folder, or with a shard left out, is one line, exit 2,
    // and leaves the folder as it was.
    let before = std::fs::read(merged.join("summary.json")).unwrap();
    let o = ftarm(&args);
    assert_one_line_error(&o, &["not empty"]);
    let o = ftarm(&[
        "campaign",
        "merge",
        "--out",
        dir.join("m2").to_str().unwrap(),
        shard_dirs[0].to_str().unwrap(),
        shard_dirs[1].to_str().unwrap(),
    ]);
    assert_one_line_error(&o, &["3 shards"]);
    assert!(!dir.join("m2").exists());
    assert_eq!(std::fs::read(merged.join("summary.json")).unwrap(), before);
    let o = ftarm(&[
        "campaign",
        "--spec",
        spec_s,
        "--out",
        dir.join("bad").to_str().unwrap(),
        "--shard",
        "4/3",
    ]);
    assert_one_line_error(&o, &["4/3"]);
}

/// `sweep`: a small sweep of the paper's arm end to end (the files, the points, the wall time),
/// and bad sweep files refused in one line naming the field, with nothing written.
#[test]
fn a_small_sweep_end_to_end_and_bad_sweeps_refused() {
    let dir = scratch("sweep");
    let spec = |levels: &str, hours: &str| {
        format!(
            r#"{{"arms": [{{"name": "5R", "robot": "{}", "campaign": "{}"}}],
                "sweep": {{"levels": {levels}, "multipliers": [0.3, 1.0], "faulty_runs": 4,
                  "fault_free_hours": {hours}, "task_duration_s": 5.0,
                  "task": {{"amplitude_deg": 10.0, "move_s": [0.5, 1.0], "hold_s": [0.5, 1.0]}}}}}}"#,
            fixture("sirts.json"),
            fixture("campaigns/reference.json")
        )
    };
    let good = dir.join("good.json");
    std::fs::write(&good, spec("[0.05]", "[0.002]")).unwrap();
    let out = dir.join("out");
    let s = json_of(&ftarm(&[
        "sweep",
        "--spec",
        good.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--json",
    ]));
    let level = &s["arms"][0]["levels"][0];
    assert_eq!(level["faulty_runs"], 4);
    assert_eq!(level["fault_free_runs"], 2); // ⌈7.2 s / 5 s⌉
    assert_eq!(level["adaptive"].as_array().unwrap().len(), 2);
    for f in ["summary.json", "table.md", "roc-5r.svg"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    for (name, text, needle) in [
        ("level", spec("[1.5]", "[0.002]"), "levels"),
        ("hours", spec("[0.05]", "[0.002, 1.0]"), "fault_free_hours"),
        ("budget", spec("[0.05]", "[1e9]"), "fault_free_hours"),
    ] {
        let p = dir.join(format!("{name}.json"));
        std::fs::write(&p, text).unwrap();
        let out = dir.join(format!("out-{name}"));
        let o = ftarm(&[
            "sweep",
            "--spec",
            p.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_one_line_error(&o, &[needle]);
        assert!(!out.exists(), "{name}");
    }
}
