//! A user's CSV with a column map, on the minted fixture (fixtures/logs/make_log_fixtures.py):
//! ms, degrees and a semicolon delimiter, checked against the closed-form signals in SI units.

use std::path::{Path, PathBuf};

use ftarm_log::columns::{ColumnMap, read_csv, read_csv_from};
use ftarm_log::{Budget, InputKind, LogError};

const W: f64 = 2.0 * std::f64::consts::PI * 0.5;

fn fixture() -> PathBuf {
    Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/logs/generic_deg_ms.csv"
    ))
    .to_path_buf()
}

fn check(map: &str) {
    let map = ColumnMap::parse(&fixture(), map).unwrap();
    let t = read_csv(&fixture(), &map, Budget::default()).unwrap();
    assert_eq!(t.len(), 25);
    assert_eq!(t.joints(), ["1", "2", "3"]);
    assert_eq!(t.input_kind(), Some(InputKind::Torque));
    let mut time = 0.0;
    for i in 0..25 {
        time += 0.001 + if i % 3 == 0 { 0.0005 } else { 0.0 };
        assert!((t.time()[i] - time).abs() < 1e-9, "row {i}");
        for k in 0..3 {
            let a = 0.1 * (k as f64 + 1.0);
            let ph = W * time + 0.3 * k as f64;
            assert!((t.q(i)[k] - a * ph.sin()).abs() < 1e-10);
            assert!((t.qd(i).unwrap()[k] - a * W * ph.cos()).abs() < 1e-9);
            assert!((t.input(i).unwrap()[k] - (2.0 * (k as f64 + 1.0) - 0.1 * time)).abs() < 1e-9);
        }
    }
}

#[test]
fn string_and_json_maps_agree_with_the_closed_form() {
    check("time=time_ms[ms]; joints=1..3; q=pos_{j}[deg]; qd=vel_{j}[deg/s]; input=tau_{j}[N·m]");
    check(
        r#"{"time": "time_ms[ms]", "joints": ["1", "2", "3"], "q": "pos_{j}[deg]",
            "qd": "vel_{j}[deg/s]", "input": "tau_{j}[Nm]"}"#,
    );
}

#[test]
fn map_errors_name_the_field() {
    let f = fixture();
    let cases = [
        (
            "time=time_ms; joints=1..3; q=pos_{j}[deg]",
            "field `time`: no unit given",
        ),
        (
            "time=time_ms[ms]; joints=1..3; q=pos_{j}",
            "field `q`: no unit given",
        ),
        (
            "time=time_ms[ms]; joints=1..3; q=pos_{j}[rad]; input=tau_{j}",
            "field `input`: no unit",
        ),
        (
            "time=time_ms[ms]; joints=1..3; q=pos_{j}[grad]",
            "unknown unit `grad`",
        ),
        ("time=time_ms[ms]; q=pos_{j}[rad]", "no `joints` entry"),
        (
            "time=t[s]; joints=1..3; q=p_{j}[rad]; input=i_{j}[mA]",
            "`input`: unknown unit `mA`",
        ),
        (
            "time=t[s]; joints=1..3; q=p_{j}[rad]; speed=v",
            "unknown entry `speed`",
        ),
    ];
    for (m, want) in cases {
        let e = ColumnMap::parse(&f, m).unwrap_err().to_string();
        assert!(e.contains(want), "{e:?} lacks {want:?}");
    }
    let map = ColumnMap::parse(&f, "time=time_ms[ms]; joints=1..4; q=pos_{j}[deg]").unwrap();
    let e = read_csv(&f, &map, Budget::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.ends_with("generic_deg_ms.csv: header: unknown column `pos_4`"),
        "{e}"
    );
}

#[test]
fn values_are_checked_per_row() {
    let map = ColumnMap::parse(Path::new("u.csv"), "time=t[s]; joints=a,b; q=q_{j}[rad]").unwrap();
    let read = |s: &str| read_csv_from(Path::new("u.csv"), s.as_bytes(), &map, Budget::default());
    let e = read("t,q_a,q_b\n0,1,2\n1,inf,2\n").unwrap_err().to_string();
    assert!(e.contains("u.csv: line 3: field `q_a`: not finite"), "{e}");
    let e = read("t,q_a,q_b\n0,1,2\n-1,1,2\n").unwrap_err();
    assert!(matches!(e, LogError::TimeBack { .. }), "{e}");
    let t = read("t,q_b,q_a\n0,2,1\n").unwrap();
    assert_eq!(t.q(0), [1.0, 2.0], "matched by name, not by position");
}
