//! The parallel runner with a synthetic simulator: one line per run, resume, refusals.

use crate::common;

use common::*;
use ftarm_fdi::campaign::RunSpec;
use ftarm_fdi::layout::{RUNS_FILE, SPEC_FILE};
use ftarm_fdi::runner::read_runs;
use ftarm_fdi::{FaultLocation, FdiError, RunRecord, RunnerOptions, run_campaign};
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

fn scratch(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("fdi_runner")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A stand-in simulator: every fault detected 10 ms after onset at its true location.
fn fake(run: &RunSpec) -> ftarm_fdi::Result<RunRecord> {
    if run.id == 7 {
        return Err(FdiError::Invalid {
            field: "run".into(),
            reason: "synthetic failure".into(),
        });
    }
    let det = run.fault.map(|f| f.onset_s + 0.01);
    Ok(RunRecord {
        id: run.id,
        fault: run.fault,
        duration_s: 1.2,
        false_alarms: 0,
        first_false_alarm_s: None,
        detection_s: det,
        delay_s: run.fault.map(|_| 0.01),
        diagnosis: run.fault.map(|f| f.location()),
        diagnosis_s: det,
        fault_effect: None,
        effective: None,
        model_draw: None,
        error: None,
    })
}

fn no_progress(_: usize, _: usize) {}

#[test]
fn writes_one_line_per_run_and_resumes() {
    let dir = scratch("resume");
    let spec = reference_campaign(40, 5);
    let opts = RunnerOptions {
        jobs: Some(2),
        resume: false,
        shard: None,
    };
    let last = AtomicUsize::new(0);
    let progress = |done: usize, total: usize| {
        assert_eq!(total, 40);
        last.fetch_max(done, Ordering::Relaxed);
    };
    let out = run_campaign(&spec, &paper_arm_limits(), &dir, &opts, fake, &progress).unwrap();
    assert_eq!((out.executed, out.skipped), (40, 0));
    assert_eq!(last.load(Ordering::Relaxed), 40);
    assert!(out.records.iter().enumerate().all(|(i, r)| r.id == i));
    assert!(out.records[7].error.is_some());
    let text = std::fs::read_to_string(dir.join(RUNS_FILE)).unwrap();
    assert_eq!(text.lines().count(), 40);
    assert!(dir.join(SPEC_FILE).exists());

    // A second start without resume is refused.
    let e = run_campaign(&spec, &paper_arm_limits(), &dir, &opts, fake, &no_progress).unwrap_err();
    assert!(matches!(e, FdiError::AlreadyStarted { runs: 40, .. }));

    // Interrupt: keep 25 complete lines and a torn 26th, then resume.
    let lines: Vec<&str> = text.lines().collect();
    let kept: Vec<u64> = lines[..25]
        .iter()
        .map(|l| {
            serde_json::from_str::<serde_json::Value>(l).unwrap()["id"]
                .as_u64()
                .unwrap()
        })
        .collect();
    let mut torn = lines[..25].join("\n");
    torn.push('\n');
    torn.push_str(&lines[25][..lines[25].len() / 2]);
    std::fs::write(dir.join(RUNS_FILE), torn).unwrap();
    assert_eq!(read_runs(&dir.join(RUNS_FILE)).unwrap().len(), 25);
    let calls = AtomicUsize::new(0);
    let counting = |r: &RunSpec| {
        calls.fetch_add(1, Ordering::Relaxed);
        assert!(!kept.contains(&(r.id as u64)), "run {} was redone", r.id);
        fake(r)
    };
    let resume = RunnerOptions {
        jobs: Some(2),
        resume: true,
        shard: None,
    };
    let out = run_campaign(
        &spec,
        &paper_arm_limits(),
        &dir,
        &resume,
        counting,
        &no_progress,
    )
    .unwrap();
    assert_eq!((out.executed, out.skipped), (15, 25));
    assert_eq!(calls.load(Ordering::Relaxed), 15);
    let again = read_runs(&dir.join(RUNS_FILE)).unwrap();
    assert_eq!(again.len(), 40);
    let mut ids: Vec<usize> = again.iter().map(|r| r.id).collect();
    ids.sort();
    assert_eq!(ids, (0..40).collect::<Vec<_>>());
    assert_eq!(out.records, {
        let mut a = again.clone();
        a.sort_by_key(|r| r.id);
        a
    });
    // Resuming a finished campaign runs nothing.
    let out = run_campaign(
        &spec,
        &paper_arm_limits(),
        &dir,
        &resume,
        fake,
        &no_progress,
    )
    .unwrap();
    assert_eq!(out.executed, 0);
    let s = ftarm_fdi::summarise(&out.records, spec.deadline_s);
    assert_eq!(s.failed_runs, 1);
    assert_eq!(s.isolation_accuracy, 1.0);
    // Every completed actuator-3 run lands on the diagonal.
    let a3 = out
        .records
        .iter()
        .filter(|r| {
            r.error.is_none() && r.fault.map(|f| f.location()) == Some(FaultLocation::actuator(2))
        })
        .count();
    assert!(a3 > 0);
    assert_eq!(s.confusion.get("actuator 3", "actuator 3"), a3);
}

#[test]
fn resume_with_another_spec_is_refused() {
    let dir = scratch("mismatch");
    let spec = reference_campaign(5, 1);
    let opts = RunnerOptions::default();
    run_campaign(&spec, &paper_arm_limits(), &dir, &opts, fake, &no_progress).unwrap();
    let other = reference_campaign(5, 2);
    let e = run_campaign(
        &other,
        &paper_arm_limits(),
        &dir,
        &RunnerOptions {
            jobs: None,
            resume: true,
            shard: None,
        },
        fake,
        &no_progress,
    )
    .unwrap_err();
    assert!(matches!(e, FdiError::SpecMismatch { .. }), "{e}");
}

#[test]
fn a_bad_spec_runs_nothing() {
    let dir = scratch("bad");
    let mut spec = reference_campaign(5, 1);
    spec.families[0].joints = vec![5];
    let e = run_campaign(
        &spec,
        &paper_arm_limits(),
        &dir,
        &RunnerOptions::default(),
        fake,
        &no_progress,
    )
    .unwrap_err();
    assert!(matches!(e, FdiError::JointOutOfRange { joint: 6, .. }));
    assert!(!dir.join(RUNS_FILE).exists());
}
