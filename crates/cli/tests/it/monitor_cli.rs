//! `monitor` and `monitor calibrate` on real logs: the UR10 and Panda ROS 2 bags of Petrone et
//! al. and the Panda log of Gaz et al. (../shared/data/, read in place, never copied), the
//! project's MCAP fixture and a UR RTDE recording. The command's outputs are checked against
//! independent reads of the same logs (fixtures/logs/reference/*.json, decoded with plain
//! Python; the RTDE CSV split by hand here), and every bad log gives one line naming the file,
//! the row or message and the field, exits 2 and writes nothing.

use crate::common;
use common::*;
use std::path::{Path, PathBuf};

fn shared(rel: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data")
        .join(rel)
        .display()
        .to_string()
}

fn reference(name: &str) -> serde_json::Value {
    let text = std::fs::read_to_string(fixture(&format!("logs/reference/{name}"))).unwrap();
    serde_json::from_str(&text).unwrap()
}

const PANDA_MAP: &str = "fer_joint1=panda_joint1,fer_joint2=panda_joint2,fer_joint3=panda_joint3,\
fer_joint4=panda_joint4,fer_joint5=panda_joint5,fer_joint6=panda_joint6,fer_joint7=panda_joint7";

/// Runs `monitor` with `args` into a fresh `out` under scratch `name`; the summary.
fn monitor(name: &str, args: &[&str]) -> (serde_json::Value, PathBuf) {
    let out = scratch(name).join("out");
    let mut all = vec!["monitor"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--out", out.to_str().unwrap(), "--json"]);
    let o = ftarm(&all);
    let s = json_of(&o);
    (s, out)
}

/// The residuals CSV: header and rows of numbers.
fn residuals(out: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(out.join("residuals.csv")).unwrap();
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

/// A bag message of the reference, its values put in the model's joint order by name.
fn by_name(
    msg: &serde_json::Value,
    field: &str,
    joints: &[String],
    map: &dyn Fn(&str) -> String,
) -> Vec<f64> {
    let names: Vec<String> = msg["name"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| map(n.as_str().unwrap()))
        .collect();
    let v = floats(&msg[field]);
    joints
        .iter()
        .map(|j| v[names.iter().position(|n| n == j).unwrap()])
        .collect()
}

fn stamp(msg: &serde_json::Value) -> f64 {
    msg["stamp_sec"].as_f64().unwrap() + 1e-9 * msg["stamp_nanosec"].as_f64().unwrap()
}

/// Within 2 ulp-ish (serde_json's float parsing of the reference).
fn close(what: &str, a: &[f64], b: &[f64]) {
    assert_eq!(a.len(), b.len(), "{what}");
    for (x, y) in a.iter().zip(b) {
        assert!(
            (x - y).abs() <= 4.0 * f64::EPSILON * y.abs().max(1e-300),
            "{what}: {a:?} vs {b:?}"
        );
    }
}

/// The command's first and last sample, its times and its joint order, against the
/// independent decode of a bag.
fn check_bag_against_reference(
    s: &serde_json::Value,
    out: &Path,
    bag: &str,
    map: &dyn Fn(&str) -> String,
) {
    let r = &reference("ros2_bags.json")[bag];
    let count = r["messages"].as_u64().unwrap() as usize;
    let joints: Vec<String> = s["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| j.as_str().unwrap().into())
        .collect();
    assert_eq!(s["samples"].as_u64().unwrap() as usize, count);
    let last = (count - 1).to_string();
    for (k, key) in [(0, "0"), (1, last.as_str())] {
        let msg = &r["samples"][key];
        let got = &s["first_last"][k];
        assert_eq!(got["t"].as_f64().unwrap(), stamp(msg), "{bag} sample {key}");
        close(
            "q",
            &floats(&got["q"]),
            &by_name(msg, "position", &joints, map),
        );
        close(
            "qd",
            &floats(&got["qd"]),
            &by_name(msg, "velocity", &joints, map),
        );
        close(
            "effort",
            &floats(&got["input"]),
            &by_name(msg, "effort", &joints, map),
        );
    }
    let (header, rows) = residuals(out);
    assert_eq!(rows.len(), count);
    assert_eq!(header[0], "t [s]");
    for (c, j) in joints.iter().enumerate() {
        assert_eq!(header[1 + c], format!("r_{j} [N·m]"));
    }
    for key in ["0", "1", "100"] {
        let k: usize = key.parse().unwrap();
        assert_eq!(
            rows[k][0],
            stamp(&r["samples"][key]),
            "{bag}: time of row {k}"
        );
    }
    // The observer starts at the first sample: r = 0, e = 0 there.
    assert!(rows[0][1..].iter().all(|&x| x == 0.0));
    for f in ["alarms.csv", "residuals.svg", "encoder.svg", "summary.json"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    assert!(
        std::fs::read_to_string(out.join("residuals.svg"))
            .unwrap()
            .contains("<svg")
    );
}

#[test]
fn the_ur10_bag_through_the_monitor_matches_the_independent_decode() {
    let bag = shared("ros2/ur10_exciting_trajectory.db3");
    let robot = fixture("robots/ur10.json");
    let (s, out) = monitor(
        "ur10",
        &["--robot", &robot, "--log", &bag, "--input", "torque"],
    );
    assert_eq!(s["format"], "ros2");
    assert_eq!(s["input"], "torque");
    assert!(s["alarms"].as_array().unwrap().is_empty());
    check_bag_against_reference(&s, &out, "ur10_exciting_trajectory.db3", &|n| n.to_string());
}

/// The MCAP fixture holds the bag's first 500 messages: the command reads it to the same
/// residuals, row for row, as the first 500 rows of the sqlite bag's run (the observer is
/// causal: row k depends on rows ≤ k only).
#[test]
fn the_mcap_fixture_gives_the_sqlite_bags_first_500_rows() {
    let robot = fixture("robots/ur10.json");
    let bag = shared("ros2/ur10_exciting_trajectory.db3");
    let (_, full) = monitor(
        "mcap-db3",
        &["--robot", &robot, "--log", &bag, "--input", "torque"],
    );
    for (name, log) in [
        ("mcap-folder", fixture("logs/mcap/ur10_head")),
        ("mcap-zstd", fixture("logs/mcap/ur10_head_zstd.mcap")),
    ] {
        let (s, out) = monitor(
            name,
            &["--robot", &robot, "--log", &log, "--input", "torque"],
        );
        assert_eq!(s["samples"], 500);
        let (h1, a) = residuals(&out);
        let (h2, b) = residuals(&full);
        assert_eq!(h1, h2);
        assert_eq!(a[..], b[..500], "{name}");
        let r = &reference("ros2_bags.json")["ur10_exciting_trajectory.db3"]["samples"]["100"];
        assert_eq!(a[100][0], stamp(r));
    }
}

#[test]
fn the_panda_bag_needs_the_name_map() {
    let bag = shared("ros2/panda_exciting_trajectory.db3");
    let robot = fixture("robots/panda.json");
    let (s, out) = monitor(
        "panda-bag",
        &[
            "--robot",
            &robot,
            "--log",
            &bag,
            "--input",
            "torque",
            "--joint-map",
            PANDA_MAP,
        ],
    );
    let map = |n: &str| n.replace("fer_", "panda_");
    check_bag_against_reference(&s, &out, "panda_exciting_trajectory.db3", &map);
    let out = scratch("panda-nomap").join("out");
    let o = ftarm(&[
        "monitor",
        "--robot",
        &robot,
        "--log",
        &bag,
        "--input",
        "torque",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_one_line_error(
        &o,
        &[
            "panda_exciting_trajectory.db3",
            "joint `panda_joint1`",
            "fer_joint1",
        ],
    );
    assert!(!out.exists());
}

/// A UR RTDE recording (ur_rtde's, with a repeated row), split by hand here: the command's
/// first and last samples are the file's first and last rows.
#[test]
fn a_ur_rtde_recording_through_the_monitor() {
    let log = fixture("logs/ur_rtde_recording.csv");
    let robot = fixture("robots/ur5.json");
    let (s, out) = monitor(
        "rtde",
        &["--robot", &robot, "--log", &log, "--input", "torque"],
    );
    assert_eq!(s["format"], "ur-rtde");
    assert_eq!(s["samples"], 39);
    assert_eq!(s["repeats_dropped"], 1);
    let text = std::fs::read_to_string(&log).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    for (k, row) in [(0, &rows[0]), (1, rows.last().unwrap())] {
        let got = &s["first_last"][k];
        assert_eq!(got["t"].as_f64().unwrap(), row[col("timestamp")]);
        for j in 0..6 {
            assert_eq!(floats(&got["q"])[j], row[col(&format!("actual_q_{j}"))]);
            assert_eq!(
                floats(&got["qd"]).get(j),
                Some(&row[col(&format!("actual_qd_{j}"))])
            );
            assert_eq!(
                floats(&got["input"])[j],
                row[col(&format!("target_moment_{j}"))]
            );
        }
    }
    assert_eq!(residuals(&out).1.len(), 39);
}

/// Gaz et al.'s Panda log (a Franka folder): the first and last samples against the plain-Python
/// read; thresholds calibrated on it (Gumbel, 1 false alarm an hour) raise no alarm on the same
/// log (each threshold is above every block maximum of its channel), and the joint-side
/// friction of Gaz et al. lowers joint 7's threshold (its torque is mostly friction): a model
/// that fits worse shows up as a larger threshold, and the command names the joints.
#[test]
fn gaz_et_al_panda_log_calibrated_and_monitored() {
    let dir = scratch("gaz");
    let log = shared("franka-panda-gaz2019");
    let robot = fixture("robots/panda.json");
    let friction = fixture("torque/panda_gaz2019_friction.json");
    let calibrate = |t: &Path, extra: &[&str]| {
        let mut args = vec![
            "monitor",
            "calibrate",
            "--log",
            &log,
            "--robot",
            &robot,
            "--out",
        ];
        args.push(t.to_str().unwrap());
        args.extend_from_slice(extra);
        args.push("--json");
        json_of(&ftarm(&args))
    };
    let with = dir.join("with.json");
    let rigid = dir.join("rigid.json");
    let c = calibrate(&with, &["--torque-model", &friction]);
    let c0 = calibrate(&rigid, &[]);
    let h = floats(&c["thresholds"]["torque"]);
    let h0 = floats(&c0["thresholds"]["torque"]);
    assert!(
        h[6] < h0[6],
        "joint 7: {} with friction, {} without",
        h[6],
        h0[6]
    );
    check_panda_limits(&c, &h);
    assert!(c["lines"][0].as_str().unwrap().contains("Gumbel"));
    let (s, out) = monitor(
        "gaz-run",
        &[
            "--robot",
            &robot,
            "--log",
            &log,
            "--torque-model",
            &friction,
            "--thresholds",
            with.to_str().unwrap(),
        ],
    );
    assert_eq!(s["format"], "franka");
    assert!(
        s["alarms"].as_array().unwrap().is_empty(),
        "{}",
        s["alarms"]
    );
    check_gaz_samples(&s);
    assert_eq!(floats(&s["thresholds"][0]), h);
    // The CSV header names every channel, and every row's alarm flag is 0.
    let (header, rows) = residuals(&out);
    assert_eq!(header.len(), 1 + 2 * 7 + 1);
    assert!(rows.iter().all(|r| r[15] == 0.0));
    thresholds_of_another_arm_are_refused(&with);
}

/// The torque limits are the URDF's <limit effort> (87 N·m on joints 1-4, 12 N·m on 5-7); a
/// joint is flagged, and named in the lines, exactly when its threshold exceeds 5 % of it.
fn check_panda_limits(c: &serde_json::Value, h: &[f64]) {
    let limits = c["torque_limits"].as_array().unwrap();
    for (j, l) in limits.iter().enumerate() {
        let lim = if j < 4 { 87.0 } else { 12.0 };
        assert_eq!(l["limit"].as_f64(), Some(lim));
        assert_eq!(l["fraction"].as_f64(), Some(h[j] / lim));
        let large = l["large"].as_bool().unwrap();
        assert_eq!(large, h[j] / lim > 0.05, "joint {}", j + 1);
        let named = c["lines"].as_array().unwrap().iter().any(|s| {
            s.as_str().unwrap().starts_with(&format!(
                "joint {} (panda_joint{}): threshold",
                j + 1,
                j + 1
            ))
        });
        assert_eq!(named, large);
    }
}

/// The first and last samples the command read, against the plain-Python read of the log.
fn check_gaz_samples(s: &serde_json::Value) {
    let r = reference("franka_gaz2019.json");
    let n = r["samples_count"].as_u64().unwrap();
    assert_eq!(s["samples"].as_u64(), Some(n));
    for (k, key) in [(0, "0".to_string()), (1, (n - 1).to_string())] {
        let want = &r["samples"][key.as_str()];
        let got = &s["first_last"][k];
        assert_eq!(got["t"], want["t"]);
        assert_eq!(floats(&got["q"]), floats(&want["q"]));
        assert_eq!(floats(&got["qd"]), floats(&want["dq"]));
        assert_eq!(floats(&got["input"]), floats(&want["tau_J"]));
    }
}

/// Thresholds for one arm are refused on another, in one line, nothing written.
fn thresholds_of_another_arm_are_refused(with: &Path) {
    let out = scratch("gaz-wrong").join("out");
    let o = ftarm(&[
        "monitor",
        "--robot",
        &fixture("robots/ur10.json"),
        "--log",
        &shared("ros2/ur10_exciting_trajectory.db3"),
        "--input",
        "torque",
        "--thresholds",
        with.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_one_line_error(&o, &["with.json", "panda_joint1", "shoulder_pan_joint"]);
    assert!(!out.exists());
}

/// A bag whose only topic holds no joint states: one line naming the types it has.
#[test]
fn a_bag_without_joint_states_names_the_types_found() {
    let robot = fixture("robots/ur10.json");
    for (name, bag) in [
        ("validation", shared("ros2/ur10_validation_trajectory")),
        ("trajectory-mcap", fixture("logs/mcap/trajectory_only.mcap")),
    ] {
        let out = scratch(name).join("out");
        let o = ftarm(&[
            "monitor",
            "--robot",
            &robot,
            "--log",
            &bag,
            "--input",
            "torque",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_one_line_error(
            &o,
            &[
                "no sensor_msgs/msg/JointState topic",
                "trajectory_msgs/msg/JointTrajectory",
            ],
        );
        assert!(!out.exists(), "{name}");
    }
}

/// The record walk of an uncompressed MCAP file: the byte offset of each message's data.
fn mcap_message_data(bytes: &[u8]) -> Vec<usize> {
    let u64_at = |i: usize| u64::from_le_bytes(bytes[i..i + 8].try_into().unwrap()) as usize;
    let mut found = Vec::new();
    let walk = |mut i: usize, end: usize, found: &mut Vec<usize>| {
        while i + 9 <= end {
            let (op, len) = (bytes[i], u64_at(i + 1));
            if op == 0x05 {
                // channel u16, sequence u32, log and publish time u64: 22 bytes, then the data.
                found.push(i + 9 + 22);
            }
            i += 9 + len;
        }
    };
    let mut i = 8;
    while i + 9 <= bytes.len() {
        let (op, len) = (bytes[i], u64_at(i + 1));
        if op == 0x06 {
            // Chunk: start, end, uncompressed size (u64 each), CRC (u32), compression (string),
            // then the records' length (u64) and the records.
            let b = i + 9;
            let clen = u32::from_le_bytes(bytes[b + 28..b + 32].try_into().unwrap()) as usize;
            assert_eq!(clen, 0, "an uncompressed chunk");
            let recs = b + 32 + 8;
            walk(recs, recs + u64_at(b + 32), &mut found);
        }
        if op == 0x0f {
            break;
        }
        i += 9 + len;
    }
    found
}

/// Every bad log of the issue through the command (here and in the next two tests): one line
/// naming the file, the row or message and the field; exit 2; the output folder not created.
#[test]
fn bad_csv_rows_give_one_line_and_write_nothing() {
    let dir = scratch("bad");
    let rtde = std::fs::read_to_string(fixture("logs/ur_rtde_recording.csv")).unwrap();
    let lines: Vec<&str> = rtde.lines().collect();
    let edit = |row: usize, col: usize, value: &str| {
        let mut l: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        let mut f: Vec<&str> = lines[row].split(',').collect();
        f[col] = value;
        l[row] = f.join(",");
        l.join("\n") + "\n"
    };
    let t9: f64 = lines[9].split(',').next().unwrap().parse().unwrap();
    let cut = &rtde[..rtde.len() - 40];
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "truncated.csv",
            cut.to_string(),
            vec![
                "truncated.csv",
                "line 41",
                "truncated",
                "field `actual_current_as_torque_1` missing",
            ],
        ),
        (
            "nan.csv",
            edit(5, 3, "nan"),
            vec!["nan.csv", "line 6", "actual_q_2", "not finite"],
        ),
        (
            "back.csv",
            edit(10, 0, &format!("{}", t9 - 0.001)),
            vec!["back.csv", "line 11", "timestamp", "time goes back"],
        ),
        (
            "dup.csv",
            edit(10, 0, &format!("{t9}")),
            vec!["dup.csv", "line 11", "timestamp", "duplicate time stamp"],
        ),
    ];
    let robot = fixture("robots/ur5.json");
    for (name, text, needles) in &cases {
        let file = dir.join(name);
        std::fs::write(&file, text).unwrap();
        let out = dir.join(format!("out-{name}"));
        let o = ftarm(&[
            "monitor",
            "--robot",
            &robot,
            "--log",
            file.to_str().unwrap(),
            "--input",
            "torque",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_one_line_error(&o, needles);
        assert!(!out.exists(), "{name}");
    }
}

/// A CSV with a column map: a column the file lacks; a signal without its unit.
#[test]
fn bad_column_maps_give_one_line_and_write_nothing() {
    let dir = scratch("bad-maps");
    let generic = fixture("logs/generic_deg_ms.csv");
    for (map, needles) in [
        (
            "time=time_ms[ms]; joints=1..4; q=pos_{j}[deg]; qd=vel_{j}[deg/s]; input=tau_{j}[N·m]",
            vec!["generic_deg_ms.csv", "header", "pos_4"],
        ),
        (
            "time=time_ms[ms]; joints=1..3; q=pos_{j}; qd=vel_{j}[deg/s]; input=tau_{j}[N·m]",
            vec!["generic_deg_ms.csv", "field `q`", "no unit given"],
        ),
    ] {
        let out = dir.join("out-generic");
        let o = ftarm(&[
            "monitor",
            "--robot",
            &fixture("robots/ur5.json"),
            "--log",
            &generic,
            "--columns",
            map,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_one_line_error(&o, &needles);
        assert!(!out.exists());
    }
}

/// A truncated bag and a bad CDR message (the uncompressed MCAP fixture, copied and cut or
/// mutated here: the project's own file).
#[test]
fn bad_bags_give_one_line_and_write_nothing() {
    let dir = scratch("bad-bags");
    let bytes = std::fs::read(fixture("logs/mcap/ur10_head/ur10_head.mcap")).unwrap();
    let data = mcap_message_data(&bytes);
    assert_eq!(data.len(), 500);
    let mut bad = bytes.clone();
    bad[data[1] + 1] = 0x7f; // the second message's encapsulation kind
    let cases = [
        (
            "cut.mcap",
            bytes[..bytes.len() / 2].to_vec(),
            vec!["cut.mcap", "after message", "truncated"],
        ),
        (
            "badcdr.mcap",
            bad,
            vec![
                "badcdr.mcap",
                "message 2",
                "field `encapsulation`",
                "bad CDR",
            ],
        ),
    ];
    for (name, b, needles) in cases {
        let file = dir.join(name);
        std::fs::write(&file, b).unwrap();
        let out = dir.join(format!("out-{name}"));
        let o = ftarm(&[
            "monitor",
            "--robot",
            &fixture("robots/ur10.json"),
            "--log",
            file.to_str().unwrap(),
            "--input",
            "torque",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_one_line_error(&o, &needles);
        assert!(!out.exists(), "{name}");
    }
}

/// The MuJoCo UR5 logs' metadata, the commanded-torque column map, the robot file, and
/// thresholds calibrated on the two nominal logs (margin 4, see below) into `dir/T.json`, with
/// the calibration's summary.
fn mujoco_thresholds(
    dir: &Path,
) -> (
    serde_json::Value,
    String,
    String,
    PathBuf,
    serde_json::Value,
) {
    let meta: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(fixture("logs/mujoco/mujoco_ur5.json")).unwrap(),
    )
    .unwrap();
    let map = meta["columns"]["commanded"].as_str().unwrap().to_string();
    let robot = fixture("robots/ur5.json");
    let th = dir.join("T.json");
    let (a, b) = (
        fixture("logs/mujoco/ur5_nominal_a.csv"),
        fixture("logs/mujoco/ur5_nominal_b.csv"),
    );
    let c = json_of(&ftarm(&[
        "monitor",
        "calibrate",
        "--log",
        &a,
        &b,
        "--columns",
        &map,
        "--robot",
        &robot,
        "--block",
        "0.05",
        "--margin",
        "4",
        "--out",
        th.to_str().unwrap(),
        "--json",
    ]));
    (meta, map, robot, th, c)
}

/// The alarms through the command, on the project's MuJoCo logs of a UR5 (a CSV with the
/// column map of `mujoco_ur5.json`, the commanded torque as the input): thresholds calibrated on
/// the two nominal logs, then the torque-loss log of joint 2 (onset 0.5 s). The first alarm is
/// on that joint's torque channel, after the onset; alarms.csv lists the summary's alarms. The
/// margin is 4 (thresholds 5× the largest block maximum): with the default 0.1, thresholds from
/// 2 s of these noise-free logs are exceeded on a third trajectory before the onset (wrist 2 at
/// 1.01×). Per-case delays on every MuJoCo log are docs/fdi.md's, not this test's.
#[test]
fn an_injected_fault_raises_an_alarm_naming_its_joint_and_channel() {
    let dir = scratch("mujoco");
    let (meta, map, robot, th, c) = mujoco_thresholds(&dir);
    let map = map.as_str();
    assert_eq!(c["thresholds"]["joints"][1], "shoulder_lift_joint");
    let case = &meta["logs"]["ur5_torque_loss.csv"];
    let log = fixture("logs/mujoco/ur5_torque_loss.csv");
    let (s, out) = monitor(
        "mujoco-loss",
        &[
            "--robot",
            &robot,
            "--log",
            &log,
            "--columns",
            map,
            "--thresholds",
            th.to_str().unwrap(),
        ],
    );
    assert_eq!(s["format"], "csv");
    let alarms = s["alarms"].as_array().unwrap();
    let first = &alarms[0];
    assert_eq!(
        s["joints"][first["joint"].as_u64().unwrap() as usize],
        case["joint"]
    );
    assert_eq!(first["channel"], "torque");
    assert!(first["first_exceeded"].as_f64().unwrap() >= case["onset"].as_f64().unwrap());
    let text = std::fs::read_to_string(out.join("alarms.csv")).unwrap();
    let rows: Vec<&str> = text.lines().skip(1).collect();
    assert_eq!(rows.len(), alarms.len());
    let f: Vec<&str> = rows[0].split(',').collect();
    assert_eq!(
        f[0].parse::<f64>().unwrap(),
        first["time"].as_f64().unwrap()
    );
    assert_eq!((f[2], f[3], f[4]), ("2", "shoulder_lift_joint", "torque"));
    let svg = std::fs::read_to_string(out.join("residuals.svg")).unwrap();
    assert!(svg.contains("alarm") && svg.contains("threshold"));
}

/// `--input-hold`: the MuJoCo UR5 log's input is the controller's command, held over each
/// millisecond by the simulator. Under the trapezoid rule (`linear`, the default) each step of
/// the command reads as half its jump of unexplained torque; held (`zoh`) the residual drops
/// to the model's gap with MuJoCo (docs/fdi.md: 0.89 N·m against 0.2–0.5 mN·m thresholds).
/// Thresholds calibrated with one hold are refused with the other.
#[test]
fn the_input_hold_is_chosen_and_kept_with_the_thresholds() {
    let dir = scratch("hold");
    let meta: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(fixture("logs/mujoco/mujoco_ur5.json")).unwrap(),
    )
    .unwrap();
    let map = meta["columns"]["commanded"].as_str().unwrap();
    let robot = fixture("robots/ur5.json");
    let (a, b) = (
        fixture("logs/mujoco/ur5_nominal_a.csv"),
        fixture("logs/mujoco/ur5_nominal_b.csv"),
    );
    let base = ["--robot", &robot, "--log", &a, "--columns", map];
    let peak = |hold: &str| {
        let mut args = base.to_vec();
        args.extend_from_slice(&["--input-hold", hold]);
        let (s, _) = monitor(&format!("hold-{hold}"), &args);
        let want = if hold == "zoh" {
            "zero_order"
        } else {
            "linear"
        };
        assert_eq!(s["observer"]["input_hold"], want);
        floats(&s["residual_peak"]).into_iter().fold(0.0, f64::max)
    };
    let (linear, zoh) = (peak("linear"), peak("zoh"));
    assert!(
        zoh < 0.1 * linear,
        "peak |r| {zoh} (zoh) against {linear} (linear)"
    );
    let th = dir.join("T.json");
    json_of(&ftarm(&[
        "monitor",
        "calibrate",
        "--log",
        &a,
        &b,
        "--columns",
        map,
        "--robot",
        &robot,
        "--block",
        "0.05",
        "--input-hold",
        "zoh",
        "--out",
        th.to_str().unwrap(),
        "--json",
    ]));
    let t = th.to_str().unwrap();
    let mut args = base.to_vec();
    args.extend_from_slice(&["--thresholds", t]);
    let (s, _) = monitor("hold-kept", &args);
    assert_eq!(s["observer"]["input_hold"], "zero_order");
    let out = dir.join("out-refused");
    let mut args = vec!["monitor"];
    args.extend_from_slice(&base);
    args.extend_from_slice(&["--thresholds", t, "--input-hold", "linear"]);
    args.extend_from_slice(&["--out", out.to_str().unwrap()]);
    assert_one_line_error(&ftarm(&args), &["--input-hold linear", "calibrated", "zoh"]);
    assert!(!out.exists());
    let o = ftarm(&[
        "monitor",
        "--robot",
        &robot,
        "--log",
        &a,
        "--input-hold",
        "step",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

/// `--uncertainty`: the MuJoCo UR5 world carrying a 2 kg payload the model lacks. With the
/// thresholds calibrated on the two nominal logs the payload log alarms; with the same
/// thresholds plus the adaptive bound of a stated uncertainty (the friction and a payload up to
/// 2 kg, 10 cm out along the tool axis) it does not, and a stuck torque still does. The
/// uncertainty goes into the summary; without thresholds it is refused in one line.
#[test]
fn a_stated_uncertainty_quiets_a_payload_the_model_lacks_but_not_a_fault() {
    let dir = scratch("mujoco-uncertainty");
    let (_, map, robot, th, _) = mujoco_thresholds(&dir);
    let map = map.as_str();
    let unc = dir.join("U.json");
    std::fs::write(
        &unc,
        r#"{"coulomb_nm": [1.5, 1.5, 1.5, 0.28, 0.28, 0.28],
            "viscous_nms": [3.0, 3.0, 3.0, 0.56, 0.56, 0.56],
            "payload": {"mass_kg": 2.0, "offset_m": [0, 0, 0.10], "radius_m": 0.04}}"#,
    )
    .unwrap();
    let run = |name: &str, log: &str, with: bool| {
        let log = fixture(&format!("logs/mujoco/{log}"));
        let mut args = vec![
            "--robot",
            &robot,
            "--log",
            &log,
            "--columns",
            map,
            "--thresholds",
            th.to_str().unwrap(),
        ];
        if with {
            args.extend_from_slice(&["--uncertainty", unc.to_str().unwrap()]);
        }
        monitor(name, &args).0
    };
    let alarms = |s: &serde_json::Value| s["alarms"].as_array().unwrap().len();
    let without = run("payload-without", "ur5_payload_a.csv", false);
    assert!(
        alarms(&without) > 0,
        "the payload alone alarms without the bound"
    );
    assert!(without.get("uncertainty").is_none());
    let with = run("payload-with", "ur5_payload_a.csv", true);
    assert_eq!(alarms(&with), 0, "{:?}", with["alarms"]);
    assert_eq!(with["uncertainty"]["payload"]["mass_kg"], 2.0);
    let stuck = run("stuck-with", "ur5_stuck_torque.csv", true);
    assert!(
        alarms(&stuck) > 0,
        "a stuck torque is still seen through the bound"
    );
    // Without thresholds the bound has nothing to widen.
    let out = dir.join("refused");
    let log = fixture("logs/mujoco/ur5_payload_a.csv");
    let o = ftarm(&[
        "monitor",
        "--robot",
        &robot,
        "--log",
        &log,
        "--columns",
        map,
        "--uncertainty",
        unc.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_one_line_error(&o, &["--uncertainty", "--thresholds"]);
    assert!(!out.exists());
}
