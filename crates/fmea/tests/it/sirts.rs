//! The whole-robot fixture: it covers §2's decomposition, marks every row not in the paper as
//! assumed, links the rows a simulation can represent, and ranks and exports in all three
//! formats, the exports loading back.

use ftarm_fmea::{Analysis, FaultLink, Format, ReportOptions, Scale};
use std::collections::BTreeSet;
use std::path::PathBuf;

fn load(name: &str) -> Analysis {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/fmea")
        .join(name);
    Analysis::from_path(&path).unwrap_or_else(|e| panic!("{name}: {e}"))
}

#[test]
fn covers_the_decomposition_of_section_2() {
    // §2: controller (computer, microcontrollers, communication links, electronic boards,
    // power suppliers); arm: mechanical (links, joints, gears), actuators (motors, brakes),
    // sensors (optical encoders, limit switches).
    let a = load("sirts.json");
    let expected = [
        ("controller", "Computer"),
        ("controller", "Microcontrollers"),
        ("controller", "Communication links"),
        ("controller", "Electronic boards"),
        ("controller", "Power supplies"),
        ("arm/mechanical", "Links"),
        ("arm/mechanical", "Joints"),
        ("arm/mechanical", "Gears"),
        ("arm/actuators", "Motor"),
        ("arm/actuators", "Brake"),
        ("arm/sensors", "Optical encoders"),
        ("arm/sensors", "Limit switches"),
    ];
    let got: BTreeSet<(&str, &str)> = a
        .rows
        .iter()
        .map(|r| (r.subsystem.as_str(), r.component.as_str()))
        .collect();
    assert_eq!(got, expected.into_iter().collect());
    for path in ftarm_paper::SUBSYSTEMS {
        assert!(a.rows.iter().any(|r| r.subsystem == path), "{path}");
    }
}

#[test]
fn rows_not_in_the_paper_are_assumed() {
    // The paper's rows are exactly Table 1's; they appear unchanged (except for the
    // simulation link) and are the only rows not marked assumed.
    let table1 = load("actuators.json");
    let robot = load("sirts.json");
    assert_eq!(robot.scale, table1.scale);
    assert_eq!(robot.system, table1.system);
    let paper: Vec<_> = robot.rows.iter().filter(|r| !r.assumed).collect();
    assert_eq!(paper.len(), table1.rows.len());
    for (r, t) in paper.into_iter().zip(&table1.rows) {
        let mut r = r.clone();
        r.fault = None;
        assert_eq!(&r, t);
    }
}

#[test]
fn simulable_rows_are_linked_as_the_dynamics_models_them() {
    let a = load("sirts.json");
    let link = |id: &str| a.row(id).unwrap().fault;
    // Loss of function → zero torque; deterioration → gain loss; inopportune → amplifier
    // stuck (the paper's +5 V on joint 3, 0-based joint 2 here).
    assert_eq!(link("motor-loss"), Some(FaultLink::TorqueLoss { joint: 2 }));
    assert!(matches!(
        link("motor-deterioration"),
        Some(FaultLink::GainLoss { joint: 2, .. })
    ));
    assert_eq!(
        link("motor-inopportune"),
        Some(FaultLink::AmplifierStuck {
            joint: 2,
            voltage: 5.0
        })
    );
    // Brake inappropriate → locked joint (§5.1 locks joint 3); brake loss → falls.
    assert_eq!(
        link("brake-inappropriate"),
        Some(FaultLink::Locked { joint: 2 })
    );
    assert!(matches!(
        link("brake-loss"),
        Some(FaultLink::BrakeSlip { holding_fraction, .. }) if holding_fraction == 0.0
    ));
    // Encoder fault → sensor offset; joint wear → the paper's Coulomb × 100 on joint 2.
    assert!(link("encoder-deterioration").unwrap().is_sensor_fault());
    assert_eq!(
        link("joint-deterioration"),
        Some(FaultLink::FrictionScale {
            joint: 1,
            factor: 100.0
        })
    );
    // Every link is on one of the arm's five joints.
    a.check_fault_joints(5).unwrap();
    assert!(a.linked_rows().count() >= 12);
}

#[test]
fn ranks_and_summarises() {
    let a = load("sirts.json");
    let report = a.report(&ReportOptions::default()).unwrap();
    assert_eq!(report.rows.len(), a.rows.len());
    // Non-increasing RPN down the table.
    assert!(report.rows.windows(2).all(|w| w[0].rpn >= w[1].rpn));
    // Among the rows of RPN 12, Table 1's brake deterioration (S = 3, O = 2) comes first.
    assert_eq!(report.rows[0].row.id, "brake-deterioration");
    assert_eq!(report.rows[0].rpn, 12);
    // Summaries: parents before children, in order of first appearance; the arm sums its
    // three subsystems; the root paths sum to every row.
    let paths: Vec<&str> = report.summaries.iter().map(|s| s.path.as_str()).collect();
    assert_eq!(
        paths,
        [
            "controller",
            "arm",
            "arm/mechanical",
            "arm/actuators",
            "arm/sensors"
        ]
    );
    let get = |p: &str| report.summaries.iter().find(|s| s.path == p).unwrap();
    let arm = get("arm");
    let parts = ["arm/mechanical", "arm/actuators", "arm/sensors"].map(get);
    assert_eq!(arm.rows, parts.iter().map(|s| s.rows).sum::<usize>());
    assert_eq!(
        arm.total_rpn,
        parts.iter().map(|s| s.total_rpn).sum::<u32>()
    );
    assert_eq!(
        arm.critical,
        parts.iter().map(|s| s.critical).sum::<usize>()
    );
    assert_eq!(get("controller").rows + arm.rows, a.rows.len());
    let act = get("arm/actuators");
    assert_eq!((act.rows, act.max_rpn, act.total_rpn), (6, 12, 40));
    assert_eq!(act.top_id, "brake-deterioration");
    assert_eq!(act.assumed, 0);
    // Matrix: every row in exactly one (S, O) cell.
    assert_eq!(report.matrix.total(), a.rows.len());
    for r in &a.rows {
        assert!(report.matrix.ids(r.severity, r.occurrence).contains(&r.id));
    }
}

#[test]
fn exports_in_all_three_formats_and_loads_them_back() {
    let a = load("sirts.json");
    let report = a.report(&ReportOptions::default()).unwrap();
    let ranked: Vec<_> = report.rows.iter().map(|r| r.row.clone()).collect();

    // JSON: loads back as the analysis with its rows in ranked order (file order is the last
    // tie-break, so re-ranking the reloaded analysis gives the same ranking).
    let json = report.render(Format::Json);
    assert_eq!(json.lines().count(), 1);
    let back = Analysis::from_json_str(&json).unwrap();
    assert_eq!(back.rows, ranked);
    assert_eq!(back.threshold(), a.threshold());
    assert_eq!(
        (back.system.as_str(), back.scale),
        (a.system.as_str(), a.scale)
    );
    let again = back.report(&ReportOptions::default()).unwrap();
    assert_eq!(
        again.rows,
        report
            .rows
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let mut r = r.clone();
                r.position = i;
                r
            })
            .collect::<Vec<_>>()
    );
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["rows"][0]["rank"], 1);
    assert_eq!(v["rows"][0]["rpn"], 12);
    // counts[S-1][O-1]: S 3, O 2 holds the brake's deterioration alone.
    assert_eq!(v["criticality_matrix"]["counts"][2][1], 1);
    assert_eq!(v["criticality_matrix"]["cells"][0]["ids"][0], "link-loss"); // S 4, O 1
    assert!(
        v["rows"][0].get("action_priority").is_none(),
        "no AP on 1–4"
    );

    // CSV: loads back the same way.
    let csv = report.render(Format::Csv);
    let back = Analysis::from_csv_str(&csv).unwrap();
    assert_eq!(back.rows, ranked);
    assert_eq!(back.threshold(), a.threshold());
    let mut reader = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .from_reader(csv.as_bytes());
    assert_eq!(reader.records().count(), a.rows.len());

    // Markdown: one table line per row, every id present, the matrix and the summary.
    let md = report.render(Format::Markdown);
    for r in &report.rows {
        let start = format!("| {} | {} |", r.rank, r.row.id);
        assert_eq!(
            md.lines().filter(|l| l.starts_with(&start)).count(),
            1,
            "{start}"
        );
    }
    assert!(md.contains("## Summary by subsystem"));
    assert!(md.contains("## Criticality matrix"));
    assert!(md.contains("RPN > 8"));
}

#[test]
fn action_priority_on_a_ten_point_scale() {
    // The same rows rescaled to 1–10 (index × 2.5, rounded) get an AP; 1–4 rows have none.
    let mut a = load("sirts.json");
    a.scale = Scale::OneToTen;
    for r in &mut a.rows {
        for i in [&mut r.occurrence, &mut r.severity, &mut r.detection] {
            *i = ((*i as f64) * 2.5).round() as u8;
        }
    }
    let report = a.report(&ReportOptions::default()).unwrap();
    assert_eq!(report.threshold, 125);
    for r in &report.rows {
        let expected =
            ftarm_fmea::action_priority(r.row.severity, r.row.occurrence, r.row.detection);
        assert_eq!(r.action_priority, expected);
        assert!(expected.is_some());
    }
    let counts = report.summaries[0].action_priority.unwrap();
    assert_eq!(
        counts.high + counts.medium + counts.low,
        report.summaries[0].rows
    );
    assert!(report.render(Format::Markdown).contains("| AP |"));
    let csv = report.render(Format::Csv);
    assert!(csv.lines().nth(3).unwrap().contains("action_priority"));
    // And the export loads back on its 1–10 scale.
    assert_eq!(Analysis::from_csv_str(&csv).unwrap().scale, Scale::OneToTen);
}
