//! The uncertainty sweep of one arm ([`ftarm_fdi::sweep`]), small: detection against false
//! alarms for the fixed and the adaptive threshold at each uncertainty level, printed as one
//! JSON line per (level, rule, multiplier).
//!
//! `cargo run --release -p ftarm-fdi --example sweep -- [robot=sirts.json] [campaign=reference]
//! [faulty_runs=60] [fault_free_hours=0.05]`
//!
//! The full sweep of the report is `cargo xtask sweep` (docs/fdi.md).

use ftarm_control::Arm;
use ftarm_fdi::CampaignSpec;
use ftarm_fdi::sweep::{SweepSpec, sweep_arm};
use ftarm_fdi::task::TaskSpec;

fn arg<T: std::str::FromStr>(i: usize, default: T) -> T {
    std::env::args()
        .nth(i)
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let robot: String = arg(1, "sirts.json".to_string());
    let campaign: String = arg(2, "reference".to_string());
    let faulty_runs: usize = arg(3, 60);
    let hours: f64 = arg(4, 0.05);
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures");
    let arm = Arm::from_file(format!("{root}/{robot}"))?;
    let base = CampaignSpec::from_json_str(&std::fs::read_to_string(format!(
        "{root}/campaigns/{campaign}.json"
    ))?)?;
    let levels = vec![0.0, 0.02, 0.05, 0.1];
    let spec = SweepSpec {
        fault_free_hours: vec![hours; levels.len()],
        levels,
        multipliers: vec![0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.5],
        faulty_runs,
        task_duration_s: 30.0,
        task: TaskSpec {
            amplitude_deg: 15.0,
            move_s: [1.0, 2.5],
            hold_s: [1.0, 4.0],
        },
    };
    for level in sweep_arm(&arm, &base, &spec, &|| {})? {
        for (rule, curve) in [("fixed", &level.fixed), ("adaptive", &level.adaptive)] {
            for p in curve {
                println!(
                    "{}",
                    serde_json::json!({
                        "level": level.level, "rule": rule, "m": p.multiplier,
                        "detected_effective": p.detected_effective, "effective": p.effective,
                        "delay_median_ms": p.delay_median_s.map(|d| d * 1e3),
                        "delay_p95_ms": p.delay_p95_s.map(|d| d * 1e3),
                        "false_alarms": p.false_alarms, "hours": level.fault_free_hours,
                        "fa_upper95": p.false_alarms_upper95_per_hour,
                    })
                );
            }
        }
    }
    Ok(())
}
