//! The uncertainty sweep ([`ftarm_fdi::sweep`]): its one-pass scoring at every threshold
//! multiplier against the monitor's own alarms, run by run, and its refusals.

use crate::common::reference_campaign;
use ftarm_control::Arm;
use ftarm_fdi::CampaignSetup;
use ftarm_fdi::sweep::{SweepSpec, level_campaigns, level_monitor, sweep_arm};
use ftarm_fdi::task::TaskSpec;

fn small() -> SweepSpec {
    SweepSpec {
        levels: vec![0.05],
        multipliers: vec![0.2, 1.0],
        faulty_runs: 30,
        fault_free_hours: vec![4.0 * 10.0 / 3600.0],
        task_duration_s: 10.0,
        task: TaskSpec {
            amplitude_deg: 15.0,
            move_s: [0.5, 1.0],
            hold_s: [0.5, 1.0],
        },
    }
}

/// At m = 1 the sweep's adaptive curve is the monitor as it runs (default thresholds plus the
/// bound): its false alarms and detections must be the monitor's own alarm rises, counted here
/// from the same runs by the campaign loop.
#[test]
fn scoring_at_one_is_the_monitors_own_alarms() {
    let arm = Arm::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/sirts.json"
    ))
    .unwrap();
    let base = reference_campaign(1000, 3);
    let spec = small();
    let level = &sweep_arm(&arm, &base, &spec, &|| {}).unwrap()[0];
    let monitor = level_monitor(&arm, &base, 0.05).unwrap();
    let (faulty, task) = level_campaigns(&base, &spec, 0);
    let (mut false_alarms, mut detected) = (0, 0);
    for (s, is_faulty) in [(&faulty, true), (&task, false)] {
        let setup = CampaignSetup::new(&arm, s, Some(monitor.clone())).unwrap();
        for id in 0..s.runs {
            let run = s.run_for(id, 5);
            let onset = run.fault.map_or(f64::INFINITY, |f| f.onset_s);
            let mut first = None;
            setup
                .trace(&run, |tk| {
                    if tk.monitor.raised.is_some() {
                        if tk.t < onset {
                            false_alarms += usize::from(!is_faulty);
                        } else {
                            first.get_or_insert(tk.t);
                        }
                    }
                    tk.t < onset + s.deadline_s
                })
                .unwrap();
            if is_faulty && first.is_some_and(|t| t - onset <= s.deadline_s) {
                detected += 1;
            }
        }
    }
    let p = &level.adaptive[1];
    assert_eq!(p.multiplier, 1.0);
    assert_eq!(p.false_alarms, false_alarms);
    assert_eq!(p.detected, detected);
    assert_eq!(p.faulty, 30);
    assert!(p.detected > 10, "{} detected", p.detected);
    assert_eq!(level.fault_free_runs, 4);
    assert!((level.fault_free_hours - 40.0 / 3600.0).abs() < 1e-9);
    // A lower threshold detects at least as much.
    assert!(level.adaptive[0].detected >= p.detected);
    assert!(level.fixed[0].detected >= level.fixed[1].detected);
}

#[test]
fn a_bad_sweep_is_refused_by_name() {
    let cases: Vec<(SweepSpec, &str)> = vec![
        (
            SweepSpec {
                levels: vec![1.0],
                ..small()
            },
            "levels",
        ),
        (
            SweepSpec {
                levels: vec![-0.1],
                ..small()
            },
            "levels",
        ),
        (
            SweepSpec {
                multipliers: vec![0.0],
                ..small()
            },
            "multipliers",
        ),
        (
            SweepSpec {
                fault_free_hours: vec![1.0, 1.0],
                ..small()
            },
            "fault_free_hours",
        ),
        (
            SweepSpec {
                fault_free_hours: vec![1e9],
                ..small()
            },
            "fault_free_hours",
        ),
        (
            SweepSpec {
                faulty_runs: 0,
                ..small()
            },
            "faulty_runs",
        ),
        (
            SweepSpec {
                task_duration_s: 0.0,
                ..small()
            },
            "task_duration_s",
        ),
    ];
    for (s, field) in cases {
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains(field), "{field}: {e}");
    }
}
