//! The calibrated fixed threshold against the adaptive one ([`ftarm_fdi::adaptive`]) on the
//! same faults and seeds: the reference campaign of an arm with its uncertainty block at a
//! relative level r on every figure (links, friction, drive; no payload), N runs. Three
//! monitors see the same runs (the same true arms, faults and noise):
//!
//! - *fixed, calibrated*: the default scales, thresholds calibrated on the campaign's
//!   fault-free calibration runs, drawn with the same uncertainty (the calibration sees wrong
//!   models, as on a real arm);
//! - *adaptive, defaults*: the default scales at threshold 1, plus the bound β(t) from the
//!   uncertainty the block states ([`ftarm_fdi::ModelUncertainty::from_spec`]); no
//!   calibration at all;
//! - *adaptive, nominal calibration*: thresholds calibrated on fault-free runs of the nominal
//!   model (no uncertainty: what a simulation gives before the arm is built), plus β(t).
//!
//! A fault is *effective* when it exceeds the fixed, calibrated threshold of its channel: the
//! same set of faults is scored for the three monitors. Prints, per monitor, the detection
//! rate over every faulty run and over the effective ones, the median and p95 delay, and the
//! false alarms per fault-free hour with the 95 % upper bound, as JSON lines.
//!
//! `cargo run -p ftarm-fdi --example adaptive_vs_fixed -- [runs=200] [r=0.05] [campaign=reference]
//!  [robot=sirts.json]` (paths relative to fixtures/)

use ftarm_control::Arm;
use ftarm_fdi::{
    CampaignSetup, CampaignSpec, ModelUncertainty, MonitorOptions, RunRecord, UncertaintySpec,
    summarise,
};
use rayon::prelude::*;

fn arg<T: std::str::FromStr>(i: usize, default: T) -> T {
    std::env::args()
        .nth(i)
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

fn run_all(setup: &CampaignSetup, spec: &CampaignSpec) -> Vec<RunRecord> {
    let n = setup.dof();
    (0..spec.runs)
        .into_par_iter()
        .map(|i| {
            let run = spec.run_for(i, n);
            setup
                .simulate(&run)
                .unwrap_or_else(|e| RunRecord::failed(i, run.fault, e.to_string()))
        })
        .collect()
}

/// Prints the summary of `records`, scored on the effective faults of `reference`.
fn report(name: &str, r: f64, records: &[RunRecord], reference: &[RunRecord], deadline: f64) {
    let rescored: Vec<RunRecord> = records
        .iter()
        .zip(reference)
        .map(|(a, f)| RunRecord {
            effective: f.effective,
            ..a.clone()
        })
        .collect();
    let s = summarise(&rescored, deadline);
    println!(
        "{}",
        serde_json::json!({
            "threshold": name,
            "uncertainty": r,
            "runs": s.runs,
            "failed_runs": s.failed_runs,
            "faulty_runs": s.faulty_runs,
            "detection_rate": s.detection_rate,
            "effective_faulty_runs": s.effective_faulty_runs,
            "detection_rate_effective": s.detection_rate_effective,
            "delay_median_s": s.delay.median_s,
            "delay_p95_s": s.delay.p95_s,
            "fault_free_hours": s.fault_free_hours,
            "false_alarms": s.false_alarms,
            "runs_with_false_alarms": s.runs_with_false_alarms,
            "false_alarms_per_hour": s.false_alarms_per_hour,
            "false_alarms_per_hour_upper95": s.false_alarms_per_hour_upper95,
        })
    );
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let runs: usize = arg(1, 200);
    let r: f64 = arg(2, 0.05);
    let campaign: String = arg(3, "reference".to_string());
    let robot: String = arg(4, "sirts.json".to_string());
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures");
    let arm = Arm::from_file(format!("{root}/{robot}"))?;
    let mut spec = CampaignSpec::from_json_str(&std::fs::read_to_string(format!(
        "{root}/campaigns/{campaign}.json"
    ))?)?;
    spec.runs = runs;
    let nominal_spec = spec.clone();
    let u = UncertaintySpec::uniform(r);
    if r > 0.0 {
        spec.uncertainty = Some(u.clone());
    }
    let setup = CampaignSetup::new(&arm, &spec, None)?;
    let (_, calibrated) = setup.calibrate(&spec.calibration)?;
    let fixed = run_all(&setup.with_monitor(calibrated), &spec);
    report("fixed, calibrated", r, &fixed, &fixed, spec.deadline_s);

    let n = arm.dof();
    let stated = ModelUncertainty::from_spec(&u, arm.model().link_mass(n - 1));
    eprintln!("stated uncertainty: {stated:?}");
    let defaults = MonitorOptions {
        adaptive: Some(stated),
        ..setup.monitor().clone()
    };
    let adaptive = run_all(&setup.with_monitor(defaults), &spec);
    report("adaptive, defaults", r, &adaptive, &fixed, spec.deadline_s);

    let nominal = CampaignSetup::new(&arm, &nominal_spec, None)?;
    let (_, on_nominal) = nominal.calibrate(&nominal_spec.calibration)?;
    let both = MonitorOptions {
        adaptive: Some(stated),
        ..on_nominal
    };
    let adaptive_cal = run_all(&setup.with_monitor(both), &spec);
    report(
        "adaptive, nominal calibration",
        r,
        &adaptive_cal,
        &fixed,
        spec.deadline_s,
    );
    Ok(())
}
