//! Model uncertainty in campaigns: the true arm drawn apart from the monitor's model.

mod common;

use common::*;
use ftarm_control::Arm;
use ftarm_fdi::{CampaignSetup, RunnerOptions, run_campaign};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn paper_arm() -> Arm {
    Arm::from_file(root().join("fixtures/sirts.json")).unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("fdi_uncertainty")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The lines of a runs file, sorted by run id (workers finish in any order).
fn sorted_lines(path: &Path) -> Vec<String> {
    let mut lines: Vec<(u64, String)> = std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            (v["id"].as_u64().unwrap(), l.to_owned())
        })
        .collect();
    lines.sort();
    lines.into_iter().map(|(_, l)| l).collect()
}

/// Runs `spec` (calibrated as the CLI does) into `dir` and returns its sorted runs lines.
fn run_calibrated(arm: &Arm, spec: &ftarm_fdi::CampaignSpec, dir: &Path) -> Vec<String> {
    let setup = CampaignSetup::new(arm, spec, None).unwrap();
    let setup = if spec.calibration.runs > 0 {
        let (_, monitor) = setup.calibrate(&spec.calibration).unwrap();
        setup.with_monitor(monitor)
    } else {
        setup
    };
    let limits = CampaignSetup::limits(arm);
    let opts = RunnerOptions {
        jobs: Some(2),
        ..RunnerOptions::default()
    };
    let out = run_campaign(spec, &limits, dir, &opts, |r| setup.simulate(r), &|_, _| {}).unwrap();
    sorted_lines(&out.runs_path)
}

/// The golden: the first 40 runs of the reference campaign (its seed, its calibration), minted
/// from the code before model uncertainty existed (commit a41c274). `FTARM_MINT=1` rewrites it.
const GOLDEN: &str = "fixtures/campaigns/golden/reference-40.runs.jsonl";

#[test]
fn reference_campaign_without_the_block_is_bit_identical_to_the_golden() {
    let spec = reference_campaign(40, 1);
    let lines = run_calibrated(&paper_arm(), &spec, &scratch("golden"));
    let text: String = lines.iter().map(|l| format!("{l}\n")).collect();
    let path = root().join(GOLDEN);
    if std::env::var_os("FTARM_MINT").is_some() {
        std::fs::write(&path, &text).unwrap();
    }
    let golden = std::fs::read_to_string(&path).unwrap();
    assert!(text == golden, "runs differ from {GOLDEN}");
}

