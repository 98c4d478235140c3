//! Table 1 of the paper (FMEA of the actuator subsystem): the fixture holds it exactly, and
//! its RPNs and ranking come out as printed.

use ftarm_fmea::{Analysis, ReportOptions, Scale};
use std::path::PathBuf;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/fmea")
        .join(name)
}

/// Table 1 as printed: component, function, characteristics, failure mode, causes, local
/// effects (arm), global effects (robot), O, S, D, RPN (typed from the paper, not from the
/// fixture).
struct Printed {
    component: &'static str,
    function: &'static str,
    characteristics: &'static str,
    mode: &'static str,
    causes: &'static str,
    local: &'static str,
    global: &'static str,
    osd: (u8, u8, u8),
    rpn: u32,
}

const TABLE_1: [Printed; 6] = [
    Printed {
        component: "Motor",
        function: "Provides torque",
        characteristics: "Direct current and permanent magnet",
        mode: "Loss of function",
        causes: "Power supply off, short circuit, shaft break",
        local: "Stillness",
        global: "Unaccomplished task",
        osd: (1, 2, 2),
        rpn: 4,
    },
    Printed {
        component: "Motor",
        function: "Provides torque",
        characteristics: "Direct current and permanent magnet",
        mode: "Deterioration of function",
        causes: "Overvoltage, overcurrent, wear-out, greasing, shaft geometrical defect",
        local: "Velocity and position distorsion, vibrations",
        global: "Velocity and position alteration, vibrations",
        osd: (2, 2, 2),
        rpn: 8,
    },
    Printed {
        component: "Motor",
        function: "Provides torque",
        characteristics: "Direct current and permanent magnet",
        mode: "Inopportune function",
        causes: "Mechanical overload",
        local: "Random motion",
        global: "Unaccomplished task",
        osd: (1, 2, 2),
        rpn: 4,
    },
    Printed {
        component: "Brake",
        function: "Brakes shaft 2 and 3 to immobilise the joint",
        characteristics: "Active when electrical power is interrupted",
        mode: "Loss of function",
        causes: "Complete characteristics loss, wrong programming",
        local: "Failing down",
        global: "Security non assured",
        osd: (1, 3, 2),
        rpn: 6,
    },
    Printed {
        component: "Brake",
        function: "Brakes shaft 2 and 3 to immobilise the joint",
        characteristics: "Active when electrical power is interrupted",
        mode: "Deterioration of function",
        causes: "Characteristics loss",
        local: "Bad braking",
        global: "Security non assured",
        osd: (2, 3, 2),
        rpn: 12,
    },
    Printed {
        component: "Brake",
        function: "Brakes shaft 2 and 3 to immobilise the joint",
        characteristics: "Active when electrical power is interrupted",
        mode: "Inappropriate function",
        causes: "Wrong programming",
        local: "Locked",
        global: "Unaccomplished task",
        osd: (1, 3, 2),
        rpn: 6,
    },
];

fn load(name: &str) -> Analysis {
    Analysis::from_path(&fixture(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

#[test]
fn fixture_is_table_1_exactly() {
    let a = load("actuators.json");
    assert_eq!(a.system, "Robot manipulator 'Sirts'");
    assert_eq!(a.scale, Scale::OneToFour);
    assert_eq!(a.rows.len(), TABLE_1.len());
    for (row, t) in a.rows.iter().zip(TABLE_1) {
        assert_eq!(row.subsystem, "arm/actuators");
        assert_eq!(row.component, t.component);
        assert_eq!(row.function, t.function);
        assert_eq!(row.characteristics, t.characteristics);
        assert_eq!(row.failure_mode, t.mode);
        assert_eq!(row.causes, t.causes);
        assert_eq!(row.local_effect, t.local);
        assert_eq!(row.global_effect, t.global);
        assert_eq!((row.occurrence, row.severity, row.detection), t.osd);
        assert!(!row.assumed, "{}: Table 1 rows are the paper's", row.id);
        assert!(
            row.fault.is_none(),
            "the Table 1 fixture carries only the paper's data"
        );
    }
}

#[test]
fn rpns_are_as_printed() {
    // RPN = O·S·D, and the printed RPN column is 4, 8, 4, 6, 12, 6.
    let a = load("actuators.json");
    for (row, t) in a.rows.iter().zip(TABLE_1) {
        assert_eq!(row.rpn(), t.rpn, "{}", row.id);
    }
}

#[test]
fn ranking_is_decreasing_rpn_with_ties_in_table_order() {
    // Decreasing criticality: brake deterioration 12, motor deterioration 8, then the two
    // brake rows of 6 and the two motor rows of 4, each tied pair in the table's order
    // (equal O, S and D, so the file order decides).
    let a = load("actuators.json");
    let report = a.report(&ReportOptions::default()).unwrap();
    let got: Vec<(&str, u32)> = report
        .rows
        .iter()
        .map(|r| (r.row.id.as_str(), r.rpn))
        .collect();
    assert_eq!(
        got,
        [
            ("brake-deterioration", 12),
            ("motor-deterioration", 8),
            ("brake-loss", 6),
            ("brake-inappropriate", 6),
            ("motor-loss", 4),
            ("motor-inopportune", 4),
        ]
    );
    let ranks: Vec<usize> = report.rows.iter().map(|r| r.rank).collect();
    assert_eq!(ranks, [1, 2, 3, 4, 5, 6]);
}

#[test]
fn default_threshold_flags_only_the_brake_deterioration() {
    // Default threshold on 1–4: 2·2·2 = 8, critical when RPN > 8.
    let a = load("actuators.json");
    let report = a.report(&ReportOptions::default()).unwrap();
    assert_eq!(report.threshold, 8);
    let critical: Vec<&str> = report.critical_rows().map(|r| r.row.id.as_str()).collect();
    assert_eq!(critical, ["brake-deterioration"]);
    // A threshold of 5 also flags the 8 and the two 6s.
    let report = a.report(&ReportOptions { threshold: Some(5) }).unwrap();
    assert_eq!(report.critical_rows().count(), 4);
    // No AP on the paper's 1–4 scale.
    assert!(report.rows.iter().all(|r| r.action_priority.is_none()));
}

#[test]
fn csv_fixture_is_the_same_analysis() {
    let json = load("actuators.json");
    let csv = load("actuators.csv");
    assert_eq!(csv, json);
}
