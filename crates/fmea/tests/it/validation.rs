//! Every way a file is refused, each naming the row (1-based position and id) and the field.

use ftarm_fmea::{Analysis, FaultLink, FmeaError, ReportOptions, RowRef};
use serde_json::{Value, json};
use std::path::Path;

/// A valid two-row analysis on the 1–4 scale.
fn base() -> Value {
    json!({
        "system": "Robot manipulator 'Sirts'",
        "scale": "1-4",
        "rows": [
            {"id": "motor-loss", "subsystem": "arm/actuators", "component": "Motor",
             "function": "Provides torque", "failure_mode": "Loss of function",
             "occurrence": 1, "severity": 2, "detection": 2},
            {"id": "brake-loss", "subsystem": "arm/actuators", "component": "Brake",
             "function": "Brakes shaft 2 and 3 to immobilise the joint",
             "failure_mode": "Loss of function",
             "occurrence": 1, "severity": 3, "detection": 2,
             "fault": {"kind": "brake_slip", "joint": 2}}
        ]
    })
}

/// `base()` with `field` of row 2 set to `value`.
fn with_row2(field: &str, value: Value) -> String {
    let mut v = base();
    v["rows"][1][field] = value;
    v.to_string()
}

fn err(text: &str) -> FmeaError {
    Analysis::from_json_str(text).expect_err("must be refused")
}

fn row2() -> RowRef {
    RowRef::new(2, Some("brake-loss".to_string()))
}

/// A valid CSV analysis; `{O2}` is row 2's occurrence cell.
const CSV: &str = "# system: Robot manipulator 'Sirts'\n# scale: 1-4\n\
id,subsystem,component,function,failure_mode,occurrence,severity,detection\n\
motor-loss,arm/actuators,Motor,Provides torque,Loss of function,1,2,2\n\
brake-loss,arm/actuators,Brake,Brakes shafts,Loss of function,{O2},3,2\n";

#[test]
fn the_base_is_valid() {
    let a = Analysis::from_json_str(&base().to_string()).unwrap();
    assert_eq!(a.rows.len(), 2);
    assert_eq!(
        a.rows[1].fault,
        Some(FaultLink::BrakeSlip {
            joint: 1,
            holding_fraction: 0.0
        })
    );
    Analysis::from_csv_str(&CSV.replace("{O2}", "1")).unwrap();
}

#[test]
fn index_above_the_scale() {
    // 5 on a 1–4 scale.
    match err(&with_row2("occurrence", json!(5))) {
        FmeaError::IndexOutOfScale {
            row,
            field,
            value,
            min,
            max,
        } => {
            assert_eq!(
                (row, field, value, min, max),
                (row2(), "occurrence", 5, 1, 4)
            );
        }
        e => panic!("{e}"),
    }
    // 11 on a 1–10 scale.
    let mut v = base();
    v["scale"] = json!("1-10");
    v["rows"][0]["detection"] = json!(11);
    match err(&v.to_string()) {
        FmeaError::IndexOutOfScale {
            row,
            field,
            value,
            max,
            ..
        } => {
            assert_eq!(row.position, 1);
            assert_eq!((field, value, max), ("detection", 11, 10));
        }
        e => panic!("{e}"),
    }
}

#[test]
fn index_zero_and_negative() {
    for bad in [0, -1] {
        match err(&with_row2("severity", json!(bad))) {
            FmeaError::IndexOutOfScale {
                row, field, value, ..
            } => {
                assert_eq!((row, field, value), (row2(), "severity", bad));
            }
            e => panic!("{e}"),
        }
    }
}

#[test]
fn empty_failure_mode() {
    for blank in ["", "   "] {
        match err(&with_row2("failure_mode", json!(blank))) {
            FmeaError::EmptyField { row, field } => {
                assert_eq!((row, field), (Some(row2()), "failure_mode"));
            }
            e => panic!("{e}"),
        }
    }
}

#[test]
fn empty_system_and_subsystem_segment() {
    let mut v = base();
    v["system"] = json!("");
    assert!(matches!(
        err(&v.to_string()),
        FmeaError::EmptyField {
            row: None,
            field: "system"
        }
    ));
    match err(&with_row2("subsystem", json!("arm//actuators"))) {
        FmeaError::InvalidField { row, field, .. } => {
            assert_eq!((row, field), (Some(row2()), "subsystem"));
        }
        e => panic!("{e}"),
    }
}

#[test]
fn duplicate_id() {
    match err(&with_row2("id", json!("motor-loss"))) {
        FmeaError::DuplicateId {
            row,
            id,
            first_position,
        } => {
            assert_eq!(row, RowRef::new(2, Some("motor-loss".to_string())));
            assert_eq!((id.as_str(), first_position), ("motor-loss", 1));
        }
        e => panic!("{e}"),
    }
}

#[test]
fn non_numeric_index_in_csv() {
    match Analysis::from_csv_str(&CSV.replace("{O2}", "two")).unwrap_err() {
        FmeaError::NotAnInteger { row, field, text } => {
            assert_eq!(
                (row, field, text.as_str()),
                (row2(), "occurrence", "\"two\"")
            );
        }
        e => panic!("{e}"),
    }
    match Analysis::from_csv_str(&CSV.replace("{O2}", "")).unwrap_err() {
        FmeaError::NotAnInteger { text, .. } => assert_eq!(text, "an empty cell"),
        e => panic!("{e}"),
    }
    // 2.5 is not an index either.
    assert!(matches!(
        Analysis::from_csv_str(&CSV.replace("{O2}", "2.5")).unwrap_err(),
        FmeaError::NotAnInteger {
            field: "occurrence",
            ..
        }
    ));
    // Out of scale in CSV as in JSON.
    assert!(matches!(
        Analysis::from_csv_str(&CSV.replace("{O2}", "5")).unwrap_err(),
        FmeaError::IndexOutOfScale { value: 5, .. }
    ));
}

#[test]
fn non_numeric_index_in_json() {
    for bad in [json!("two"), json!(2.5), json!("2"), json!(null)] {
        match err(&with_row2("detection", bad.clone())) {
            FmeaError::NotAnInteger { row, field, .. } => {
                assert_eq!((row, field), (row2(), "detection"), "{bad}");
            }
            e => panic!("{bad}: {e}"),
        }
    }
}

#[test]
fn unknown_field() {
    match err(&with_row2("severty", json!(3))) {
        FmeaError::UnknownField { row, field } => {
            assert_eq!((row, field.as_str()), (Some(row2()), "severty"));
        }
        e => panic!("{e}"),
    }
    let mut v = base();
    v["treshold"] = json!(8);
    assert!(matches!(
        err(&v.to_string()),
        FmeaError::UnknownField { row: None, field } if field == "treshold"
    ));
    // An unknown CSV column.
    let csv = CSV
        .replace("detection\n", "detection,owner\n")
        .replace(",2\n", ",2,x\n");
    assert!(matches!(
        Analysis::from_csv_str(&csv.replace("{O2}", "1")).unwrap_err(),
        FmeaError::UnknownField { row: None, field } if field == "owner"
    ));
}

#[test]
fn missing_field() {
    let mut v = base();
    v["rows"][1].as_object_mut().unwrap().remove("component");
    match err(&v.to_string()) {
        FmeaError::MissingField { row, field } => {
            assert_eq!((row, field), (Some(row2()), "component"));
        }
        e => panic!("{e}"),
    }
    let mut v = base();
    v.as_object_mut().unwrap().remove("scale");
    assert!(matches!(
        err(&v.to_string()),
        FmeaError::MissingField {
            row: None,
            field: "scale"
        }
    ));
    let csv = CSV.replace("# scale: 1-4\n", "");
    assert!(matches!(
        Analysis::from_csv_str(&csv.replace("{O2}", "1")).unwrap_err(),
        FmeaError::MissingField {
            row: None,
            field: "scale"
        }
    ));
    let csv = CSV.replace(",detection\n", "\n").replace(",2\n", "\n");
    assert!(matches!(
        Analysis::from_csv_str(&csv.replace("{O2}", "1")).unwrap_err(),
        FmeaError::MissingField {
            row: None,
            field: "detection"
        }
    ));
}

#[test]
fn bad_fault_link() {
    // Joint 0: joints are numbered from 1 in files.
    match err(&with_row2("fault", json!({"kind": "locked", "joint": 0}))) {
        FmeaError::BadFaultLink { row, reason } => {
            assert_eq!(row, row2());
            assert!(reason.contains("joint 0"), "{reason}");
        }
        e => panic!("{e}"),
    }
    for (link, needle) in [
        (json!({"kind": "locked"}), "missing field `joint`"),
        (json!({"kind": "teleport", "joint": 2}), "unknown variant"),
        (
            json!({"kind": "gain_loss", "joint": 2, "factor": 2.0}),
            "[0, 1)",
        ),
        (
            json!({"kind": "locked", "joint": 2, "angle": 0.3}),
            "unknown field",
        ),
        (json!("locked"), "invalid type"),
    ] {
        match err(&with_row2("fault", link.clone())) {
            FmeaError::BadFaultLink { reason, .. } => {
                assert!(reason.contains(needle), "{link}: {reason}")
            }
            e => panic!("{link}: {e}"),
        }
    }
    // In CSV the link is JSON text in the `fault` column.
    let csv = CSV
        .replace("detection\n", "detection,fault\n")
        .replace(",2,2\n", ",2,2,\n")
        .replace(
            ",3,2\n",
            ",3,2,\"{\"\"kind\"\":\"\"torque_loss\"\",\"\"joint\"\":0}\"\n",
        );
    assert!(matches!(
        Analysis::from_csv_str(&csv.replace("{O2}", "1")).unwrap_err(),
        FmeaError::BadFaultLink { row, .. } if row == row2()
    ));
}

#[test]
fn fault_joint_beyond_the_robot() {
    let mut v = base();
    v["rows"][1]["fault"] = json!({"kind": "locked", "joint": 6});
    let a = Analysis::from_json_str(&v.to_string()).unwrap();
    match a.check_fault_joints(5).unwrap_err() {
        FmeaError::FaultJointOutOfRange { row, joint, joints } => {
            assert_eq!((row, joint, joints), (row2(), 6, 5));
        }
        e => panic!("{e}"),
    }
    a.check_fault_joints(6).unwrap();
}

#[test]
fn unknown_scale_and_bad_threshold() {
    let mut v = base();
    v["scale"] = json!("1-5");
    assert!(matches!(
        err(&v.to_string()),
        FmeaError::InvalidField {
            row: None,
            field: "scale",
            ..
        }
    ));
    // 100 cannot be exceeded on 1–4 (RPN ≤ 64).
    let mut v = base();
    v["critical_threshold"] = json!(100);
    assert!(matches!(
        err(&v.to_string()),
        FmeaError::ThresholdOutOfRange {
            threshold: 100,
            max_rpn: 64,
            ..
        }
    ));
    let mut v = base();
    v["critical_threshold"] = json!("high");
    assert!(matches!(
        err(&v.to_string()),
        FmeaError::InvalidField {
            field: "critical_threshold",
            ..
        }
    ));
    let a = Analysis::from_json_str(&base().to_string()).unwrap();
    assert!(matches!(
        a.report(&ReportOptions {
            threshold: Some(65)
        })
        .unwrap_err(),
        FmeaError::ThresholdOutOfRange { threshold: 65, .. }
    ));
}

#[test]
fn stated_rpn_must_be_o_s_d() {
    match err(&with_row2("rpn", json!(7))) {
        FmeaError::RpnMismatch {
            row,
            stated,
            computed,
        } => {
            assert_eq!((row, stated, computed), (row2(), 7, 6));
        }
        e => panic!("{e}"),
    }
    // A correct one is accepted.
    Analysis::from_json_str(&with_row2("rpn", json!(6))).unwrap();
}

#[test]
fn wrong_types_and_shapes() {
    assert!(matches!(
        err(&with_row2("component", json!(5))),
        FmeaError::InvalidField {
            field: "component",
            ..
        }
    ));
    assert!(matches!(
        err(&with_row2("assumed", json!("yes"))),
        FmeaError::InvalidField {
            field: "assumed",
            ..
        }
    ));
    let mut v = base();
    v["rows"] = json!([]);
    assert!(matches!(err(&v.to_string()), FmeaError::NoRows));
    assert!(matches!(err("[1, 2]"), FmeaError::Json { .. }));
    match err("{\"system\": ") {
        FmeaError::Json { line, .. } => assert_eq!(line, 1),
        e => panic!("{e}"),
    }
    // A CSV record with a missing cell.
    let csv = CSV.replace("{O2},3,2\n", "1,3\n");
    assert!(matches!(
        Analysis::from_csv_str(&csv).unwrap_err(),
        FmeaError::Csv { line: Some(5), .. }
    ));
}

#[test]
fn files_by_extension() {
    assert!(matches!(
        Analysis::from_path(Path::new("analysis.xlsx")).unwrap_err(),
        FmeaError::UnknownFormat { .. }
    ));
    assert!(matches!(
        Analysis::from_path(Path::new("/nonexistent/analysis.json")).unwrap_err(),
        FmeaError::Io { .. }
    ));
}

#[test]
fn messages_are_one_line_naming_row_and_field() {
    let e = err(&with_row2("occurrence", json!(5)));
    assert_eq!(
        e.to_string(),
        "row 2 (id \"brake-loss\"): field `occurrence` = 5 is outside the 1–4 scale of this analysis"
    );
    let e = Analysis::from_csv_str(&CSV.replace("{O2}", "two")).unwrap_err();
    assert_eq!(
        e.to_string(),
        "row 2 (id \"brake-loss\"): field `occurrence` must be an integer index, found \"two\""
    );
    let e = err(&with_row2("id", json!("motor-loss")));
    assert_eq!(
        e.to_string(),
        "row 2 (id \"motor-loss\"): duplicate id \"motor-loss\" (first used by row 1)"
    );
    // A row whose id is empty is named by its position alone.
    let e = err(&with_row2("id", json!("")));
    assert_eq!(e.to_string(), "row 2: field `id` is empty");
    let e = err(&with_row2(
        "fault",
        json!({"kind": "torque_loss", "joint": 0}),
    ));
    assert_eq!(
        e.to_string(),
        "row 2 (id \"brake-loss\"): bad fault link: joint 0: joints are numbered from 1"
    );
}

#[test]
fn built_in_code_is_validated_too() {
    let mut a = Analysis::from_json_str(&base().to_string()).unwrap();
    a.rows[0].detection = 9;
    assert!(matches!(
        a.validate().unwrap_err(),
        FmeaError::IndexOutOfScale {
            field: "detection",
            value: 9,
            ..
        }
    ));
    assert!(a.report(&ReportOptions::default()).is_err());
    let mut a = Analysis::from_json_str(&base().to_string()).unwrap();
    a.rows[1].fault = Some(FaultLink::GainLoss {
        joint: 2,
        factor: f64::NAN,
    });
    assert!(matches!(
        a.validate().unwrap_err(),
        FmeaError::BadFaultLink { .. }
    ));
    // serde's Deserialize goes through the same loader.
    let r: Result<Analysis, _> = serde_json::from_str(&with_row2("occurrence", json!(5)));
    assert!(
        r.unwrap_err()
            .to_string()
            .contains("field `occurrence` = 5")
    );
}

#[test]
fn spreadsheet_csv_with_bom_and_crlf_loads() {
    // A byte-order mark and CRLF line ends, as spreadsheets write CSV.
    let text = format!("\u{feff}{}", CSV.replace("{O2}", "2").replace('\n', "\r\n"));
    let a = Analysis::from_csv_str(&text).unwrap();
    assert_eq!(a.system, "Robot manipulator 'Sirts'");
    assert_eq!(a.rows[1].occurrence, 2);
    assert_eq!(a.rows[1].detection, 2);
}
