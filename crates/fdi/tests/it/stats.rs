//! Campaign statistics on hand-made records with known answers.

use ftarm_fdi::stats::{DelayStats, poisson_upper95, quantile};
use ftarm_fdi::{FaultKind, FaultLocation, InjectedFault, RunRecord, summarise};

fn faulty(
    id: usize,
    kind: FaultKind,
    joint: usize,
    delay: Option<f64>,
    diag: Option<FaultLocation>,
) -> RunRecord {
    let onset = 0.5;
    RunRecord {
        id,
        fault: Some(InjectedFault {
            kind,
            joint,
            onset_s: onset,
            magnitude: 1.0,
        }),
        duration_s: 1.0,
        false_alarms: 0,
        first_false_alarm_s: None,
        detection_s: delay.map(|d| onset + d),
        delay_s: delay,
        diagnosis: diag,
        diagnosis_s: delay.map(|d| onset + d),
        fault_effect: None,
        effective: None,
        model_draw: None,
        error: None,
    }
}

fn fault_free(id: usize, false_alarms: usize, diag: Option<FaultLocation>) -> RunRecord {
    RunRecord {
        id,
        fault: None,
        duration_s: 1.0,
        false_alarms,
        first_false_alarm_s: (false_alarms > 0).then_some(0.3),
        detection_s: None,
        delay_s: None,
        diagnosis: diag,
        diagnosis_s: None,
        fault_effect: None,
        effective: None,
        model_draw: None,
        error: None,
    }
}

#[test]
fn quantiles_interpolate_linearly() {
    // Type 7: h = (n − 1)·q; [1, 2, 3, 4]: median 2.5, p95 at h = 2.85 → 3.85.
    let v = [4.0, 2.0, 1.0, 3.0];
    assert_eq!(quantile(&v, 0.5), Some(2.5));
    assert!((quantile(&v, 0.95).unwrap() - 3.85).abs() < 1e-12);
    assert_eq!(quantile(&v, 0.0), Some(1.0));
    assert_eq!(quantile(&v, 1.0), Some(4.0));
    assert_eq!(quantile(&[], 0.5), None);
    assert_eq!(quantile(&[7.0], 0.95), Some(7.0));
    let d = DelayStats::of(&[0.01, 0.03]);
    assert_eq!(d.count, 2);
    assert!((d.mean_s.unwrap() - 0.02).abs() < 1e-15);
    assert_eq!(d.max_s, Some(0.03));
}

#[test]
fn poisson_bound_matches_chi_square_tables() {
    // χ²₀.₉₅(2)/2 = −ln 0.05 = 2.996, χ²₀.₉₅(4)/2 = 4.744, χ²₀.₉₅(10)/2 = 9.154 (tables);
    // the Wilson–Hilferty approximation is within 1 %.
    for (n, exact) in [
        (0, 0.05f64.ln().abs()),
        (1, 9.4877 / 2.0),
        (4, 18.307 / 2.0),
    ] {
        let u = poisson_upper95(n);
        assert!((u / exact - 1.0).abs() < 0.01, "n = {n}: {u} vs {exact}");
    }
}

#[test]
fn summary_counts_known_campaign() {
    use FaultKind::*;
    let a3 = FaultLocation::actuator(2);
    let s1 = FaultLocation::sensor(0);
    let records = vec![
        // Three actuator-3 faults detected in 10, 20, 30 ms, one of them misdiagnosed.
        faulty(0, ActuatorStuck, 2, Some(0.01), Some(a3)),
        faulty(1, ActuatorStuck, 2, Some(0.02), Some(a3)),
        faulty(
            2,
            ActuatorGainLoss,
            2,
            Some(0.03),
            Some(FaultLocation::actuator(1)),
        ),
        // One late (200 ms > 50 ms deadline), one never detected.
        faulty(3, ActuatorGainLoss, 2, Some(0.2), Some(a3)),
        faulty(4, EncoderOffset, 0, None, None),
        // A sensor fault detected at 5 ms and diagnosed right.
        faulty(5, EncoderOffset, 0, Some(0.005), Some(s1)),
        // Two fault-free runs, one with a false alarm diagnosed as actuator 3.
        fault_free(6, 0, None),
        fault_free(7, 1, Some(a3)),
        // A failed run, counted apart.
        RunRecord::failed(8, None, "diverged"),
    ];
    let mut records = records;
    // Runs 0, 1, 3 and 4 had an effect above the threshold; 4 was still never detected.
    for id in [0, 1, 3, 4] {
        records[id].effective = Some(true);
    }
    records[2].effective = Some(false);
    let s = summarise(&records, 0.05);
    assert_eq!((s.effective_faulty_runs, s.detected_effective), (4, 2));
    assert!((s.detection_rate_effective - 0.5).abs() < 1e-15);
    assert_eq!(s.runs, 8);
    assert_eq!(s.failed_runs, 1);
    assert_eq!((s.faulty_runs, s.fault_free_runs), (6, 2));
    assert_eq!((s.detected, s.late, s.missed), (4, 1, 1));
    assert_eq!(s.missed_within_deadline, 2);
    assert!((s.detection_rate - 4.0 / 6.0).abs() < 1e-15);
    // Fault-free time: 2 runs × 1 s + 6 runs × 0.5 s before onset = 5 s; 1 alarm → 720 /h.
    assert!((s.fault_free_hours - 5.0 / 3600.0).abs() < 1e-15);
    assert_eq!(s.false_alarms, 1);
    assert!((s.false_alarms_per_hour - 720.0).abs() < 1e-9);
    assert!((s.false_alarms_per_hour_upper95 - poisson_upper95(1) * 720.0).abs() < 1e-9);
    assert_eq!(s.runs_with_false_alarms, 1);
    // Delays within the deadline: 5, 10, 20, 30 ms → median 15 ms, p95 at h = 2.85 → 28.5 ms.
    assert_eq!(s.delay.count, 4);
    assert!((s.delay.median_s.unwrap() - 0.015).abs() < 1e-12);
    assert!((s.delay.p95_s.unwrap() - 0.0285).abs() < 1e-12);
    assert_eq!(s.isolated, 3);
    assert!((s.isolation_accuracy - 0.75).abs() < 1e-15);
    // Confusion matrix.
    let c = &s.confusion;
    assert_eq!(
        c.labels,
        vec!["actuator 2", "actuator 3", "sensor 1", "none"]
    );
    assert_eq!(c.get("actuator 3", "actuator 3"), 2);
    assert_eq!(c.get("actuator 3", "actuator 2"), 1);
    assert_eq!(c.get("actuator 3", "none"), 1); // the late one
    assert_eq!(c.get("sensor 1", "sensor 1"), 1);
    assert_eq!(c.get("sensor 1", "none"), 1);
    assert_eq!(c.get("none", "none"), 1);
    assert_eq!(c.get("none", "actuator 3"), 1);
    let total: usize = c.counts.iter().flatten().sum();
    assert_eq!(total, 8);
    // Per kind.
    let stuck = &s.by_kind[&ActuatorStuck];
    assert_eq!((stuck.runs, stuck.detected, stuck.isolated), (2, 2, 2));
    let gain = &s.by_kind[&ActuatorGainLoss];
    assert_eq!((gain.runs, gain.detected, gain.isolated), (2, 1, 0));
    assert_eq!(s.by_cell.len(), 3);
}

#[test]
fn summary_serialises_with_one_based_joints() {
    let records = vec![faulty(
        0,
        FaultKind::ActuatorStuck,
        2,
        Some(0.01),
        Some(FaultLocation::actuator(2)),
    )];
    let s = summarise(&records, 0.05);
    let json = serde_json::to_value(&s).unwrap();
    assert_eq!(json["by_cell"][0]["joint"], 3);
    assert_eq!(json["by_kind"]["actuator_stuck"]["detected"], 1);
    let line = serde_json::to_string(&records[0]).unwrap();
    assert!(line.contains("\"joint\":3"), "{line}");
    let back: RunRecord = serde_json::from_str(&line).unwrap();
    assert_eq!(back, records[0]);
}
