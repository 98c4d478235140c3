//! `cargo xtask fmea`: the built binary on the fixtures and on bad files.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/fmea")
        .join(name)
}

fn ftarm(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ftarm"))
        .args(args)
        .output()
        .expect("the ftarm binary runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8(o.stdout.clone()).expect("UTF-8 output")
}

fn stderr(o: &Output) -> String {
    String::from_utf8(o.stderr.clone()).expect("UTF-8 output")
}

/// Writes `text` to a file named `name` under the test's scratch directory.
fn scratch(name: &str, text: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fmea_cli");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// Exit code 2 and exactly one line on stderr, which contains every `needle`.
fn assert_one_line_error(o: &Output, needles: &[&str]) {
    assert_eq!(o.status.code(), Some(2), "stderr: {}", stderr(o));
    let err = stderr(o);
    assert_eq!(err.lines().count(), 1, "one line expected, got: {err}");
    assert!(err.starts_with("error: "), "{err}");
    for n in needles {
        assert!(err.contains(n), "'{n}' missing from: {err}");
    }
    assert!(o.stdout.is_empty(), "nothing on stdout on error");
}

#[test]
fn markdown_of_table_1_ranks_as_printed() {
    let o = ftarm(&["fmea", fixture("actuators.json").to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let md = stdout(&o);
    // Ranked table lines start "| rank | id |": 12, 8, 6, 6, 4, 4.
    let order: Vec<&str> = md
        .lines()
        .filter(|l| l.starts_with("| ") && l.contains("| arm/actuators |"))
        .map(|l| l.split(" | ").nth(1).unwrap())
        .collect();
    assert_eq!(
        order,
        [
            "brake-deterioration",
            "motor-deterioration",
            "brake-loss",
            "brake-inappropriate",
            "motor-loss",
            "motor-inopportune"
        ]
    );
    assert!(md.contains("RPN > 8"));
}

#[test]
fn json_and_csv_of_the_whole_robot() {
    let file = fixture("sirts.json");
    let o = ftarm(&["fmea", file.to_str().unwrap(), "--format", "json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert_eq!(text.lines().count(), 1, "one JSON object on one line");
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 27);
    assert_eq!(rows[0]["id"], "brake-deterioration");
    assert_eq!(rows[0]["rpn"], 12);
    assert_eq!(v["critical_threshold"], 8);
    // --json is --format json.
    let o2 = ftarm(&["fmea", file.to_str().unwrap(), "--json"]);
    assert_eq!(stdout(&o2), text);

    // --threshold 11 keeps only the RPN-12 rows critical.
    let o = ftarm(&[
        "fmea",
        file.to_str().unwrap(),
        "--format",
        "csv",
        "--threshold",
        "11",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = stdout(&o);
    assert!(csv.starts_with(
        "# system: Robot manipulator 'Sirts'\n# scale: 1-4\n# critical_threshold: 11\n"
    ));
    let mut reader = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .from_reader(csv.as_bytes());
    let headers = reader.headers().unwrap().clone();
    let rpn = headers.iter().position(|h| h == "rpn").unwrap();
    let critical = headers.iter().position(|h| h == "critical").unwrap();
    let mut n = 0;
    for rec in reader.records() {
        let rec = rec.unwrap();
        let r: u32 = rec[rpn].parse().unwrap();
        assert_eq!(&rec[critical] == "true", r > 11);
        n += 1;
    }
    assert_eq!(n, 27);
}

#[test]
fn csv_input() {
    let o = ftarm(&[
        "fmea",
        fixture("actuators.csv").to_str().unwrap(),
        "--format",
        "csv",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = stdout(&o);
    let first = csv.lines().nth(4).unwrap();
    assert!(first.starts_with("1,brake-deterioration,"), "{first}");
}

#[test]
fn index_off_the_scale_is_one_line_and_exit_2() {
    let text = std::fs::read_to_string(fixture("actuators.json"))
        .unwrap()
        .replacen("\"occurrence\": 2", "\"occurrence\": 5", 1);
    let bad = scratch("off_scale.json", &text);
    let o = ftarm(&["fmea", bad.to_str().unwrap()]);
    assert_one_line_error(
        &o,
        &[
            "off_scale.json",
            "row 2",
            "motor-deterioration",
            "occurrence",
            "5",
            "1–4",
        ],
    );
}

#[test]
fn other_bad_inputs_are_one_line_and_exit_2() {
    let csv = scratch(
        "non_numeric.csv",
        "# system: S\n# scale: 1-4\nid,subsystem,component,function,failure_mode,occurrence,severity,detection\n\
         a,controller,Computer,Computes,Loss of function,1,two,2\n",
    );
    assert_one_line_error(
        &ftarm(&["fmea", csv.to_str().unwrap()]),
        &["row 1", "severity", "two"],
    );

    let json = scratch(
        "bad_link.json",
        r#"{"system": "S", "scale": "1-4", "rows": [
            {"id": "a", "subsystem": "arm/actuators", "component": "Motor", "function": "f",
             "failure_mode": "Loss of function", "occurrence": 1, "severity": 2, "detection": 2,
             "fault": {"kind": "torque_loss", "joint": 0}}]}"#,
    );
    assert_one_line_error(
        &ftarm(&["fmea", json.to_str().unwrap()]),
        &["row 1", "fault", "joint 0"],
    );

    // A threshold that cannot be exceeded on 1–4.
    assert_one_line_error(
        &ftarm(&[
            "fmea",
            fixture("actuators.json").to_str().unwrap(),
            "--threshold",
            "100",
        ]),
        &["threshold 100"],
    );
    // A missing file.
    let o = ftarm(&["fmea", "no/such/file.json"]);
    assert_one_line_error(&o, &["cannot read no/such/file.json"]);
    assert_eq!(
        stderr(&o).matches("no/such/file.json").count(),
        1,
        "path named once"
    );
    // Not an FMEA file type.
    let txt = scratch("analysis.txt", "hello");
    assert_one_line_error(&ftarm(&["fmea", txt.to_str().unwrap()]), &[".json or .csv"]);
}
