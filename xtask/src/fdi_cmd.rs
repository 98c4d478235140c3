//! `cargo xtask campaign`: a fault-detection campaign over many seeded runs.
//!
//! `cargo xtask campaign --runs N --seed S --out DIR [--jobs J] [--quiet] [--resume]
//! [--spec FILE] [--robot FILE] [--json]`
//!
//! The campaign (the reference one of `ftarm_fdi::CampaignSpec::reference`, or a JSON spec
//! file, with `--runs`/`--seed` overriding it) is validated first: a bad spec (negative
//! magnitude, a joint the arm lacks, an onset past the end, …) is an error and nothing runs.
//! The monitor's thresholds are then calibrated on fault-free runs seeded apart from the
//! campaign's (`DIR/calibration.json`), and the runs go to rayon's workers with a progress bar:
//! each finished run is appended to `DIR/runs.jsonl` at once, so an interrupted campaign keeps
//! what it did and `--resume` continues it. At the end `DIR/summary.json` (written whole) holds
//! the statistics: detection rate, false alarms per hour of fault-free operation, missed
//! detections within the deadline, delay median and 95th percentile, confusion matrix.

use crate::cli_util;
use anyhow::{Context, Result};
use ftarm_control::Arm;
use ftarm_fdi::{CampaignSetup, CampaignSpec, CampaignStats, MonitorCalibration, RunnerOptions};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Subcommands of this module.
#[derive(clap::Subcommand)]
pub enum Cmd {
    /// Fault-detection campaign: many seeded runs over fault kind × joint × onset × magnitude,
    /// in parallel; writes DIR/runs.jsonl (one line per run) and DIR/summary.json.
    Campaign(CampaignArgs),
}

/// Arguments of `campaign`.
#[derive(clap::Args, Debug)]
pub struct CampaignArgs {
    /// Number of runs (overrides the spec file's).
    #[arg(long)]
    pub runs: Option<usize>,
    /// Seed of every random draw (overrides the spec file's; default 1).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Continue the campaign already in DIR (skips the run ids in DIR/runs.jsonl).
    #[arg(long)]
    pub resume: bool,
    /// Campaign spec (JSON); default the reference campaign over the five joints.
    #[arg(long)]
    pub spec: Option<PathBuf>,
    /// Robot file (.json).
    #[arg(long, default_value = "fixtures/sirts.json")]
    pub robot: PathBuf,
    /// Print the summary as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Default number of runs without a spec file.
const DEFAULT_RUNS: usize = 1000;
/// Default seed.
const DEFAULT_SEED: u64 = 1;

/// `DIR/summary.json`.
#[derive(Serialize)]
struct Summary<'a> {
    robot: String,
    runs_file: String,
    executed_runs: usize,
    resumed_runs: usize,
    jobs: usize,
    wall_time_s: f64,
    calibration: Option<&'a MonitorCalibration>,
    #[serde(flatten)]
    stats: &'a CampaignStats,
}

/// Runs one subcommand.
pub fn run(cmd: Cmd) -> Result<()> {
    match cmd {
        Cmd::Campaign(a) => campaign(&a),
    }
}

fn load_spec(a: &CampaignArgs) -> Result<CampaignSpec> {
    let mut spec = match &a.spec {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading {}", path.display()))?;
            CampaignSpec::from_json_str(&text)
                .with_context(|| format!("campaign spec {}", path.display()))?
        }
        None => CampaignSpec::reference(DEFAULT_RUNS, DEFAULT_SEED),
    };
    if let Some(n) = a.runs {
        spec.runs = n;
    }
    if let Some(s) = a.seed {
        spec.seed = s;
    }
    Ok(spec)
}

fn progress_bar(quiet: bool, total: usize) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(
        Some(total as u64),
        if quiet {
            ProgressDrawTarget::hidden()
        } else {
            ProgressDrawTarget::stderr()
        },
    );
    bar.set_style(
        ProgressStyle::with_template(
            "{prefix} [{elapsed_precise}] {wide_bar} {pos}/{len} runs (eta {eta})",
        )
        .expect("a valid template"),
    );
    bar
}

/// The copy of the robot file kept with a campaign's runs.
const ROBOT_COPY: &str = "robot_file.json";

/// With `--resume`, before anything is recomputed or written: the folder's spec and robot must
/// be this campaign's, or its runs would be mixed with another campaign's (and its
/// calibration.json overwritten).
fn check_resume(a: &CampaignArgs, spec: &ftarm_fdi::CampaignSpec) -> Result<()> {
    if !a.resume {
        return Ok(());
    }
    let spec_path = a.out.join(ftarm_fdi::runner::SPEC_FILE);
    if let Ok(text) = std::fs::read_to_string(&spec_path) {
        let old: serde_json::Value = serde_json::from_str(&text)
            .with_context(|| format!("--resume: {}", spec_path.display()))?;
        if old != serde_json::to_value(spec)? {
            anyhow::bail!(
                "--resume: {} holds another campaign's spec; use a new --out folder",
                spec_path.display()
            );
        }
    }
    let robot_copy = a.out.join(ROBOT_COPY);
    if let Ok(old) = std::fs::read(&robot_copy) {
        let now =
            std::fs::read(&a.robot).with_context(|| format!("robot file {}", a.robot.display()))?;
        if old != now {
            anyhow::bail!(
                "--resume: the campaign in {} was run on another robot file ({} differs from {})",
                a.out.display(),
                robot_copy.display(),
                a.robot.display()
            );
        }
    }
    Ok(())
}

fn campaign(a: &CampaignArgs) -> Result<()> {
    let started = Instant::now();
    let spec = load_spec(a)?;
    let robot = cli_util::load_robot(&a.robot)?;
    let name = robot.name().to_string();
    let arm = Arm::new(robot).with_context(|| format!("robot file {}", a.robot.display()))?;
    let limits = CampaignSetup::limits(&arm);
    // Validate before anything is written or simulated.
    spec.validate(&limits).context("campaign spec")?;
    ftarm_fdi::runner::check_jobs(a.jobs).context("--jobs")?;
    if std::fs::metadata(&a.out).is_ok_and(|m| !m.is_dir()) {
        anyhow::bail!("--out {} exists and is not a folder", a.out.display());
    }
    check_resume(a, &spec)?;
    // A finished or started campaign without --resume is refused now, before the calibration
    // would rewrite its calibration.json.
    if !a.resume {
        let done = ftarm_fdi::runner::count_runs(&a.out).context("campaign")?;
        if done > 0 {
            anyhow::bail!(
                "campaign: {} already holds {done} runs; pass --resume to continue it, or use another --out",
                a.out.join(ftarm_fdi::runner::RUNS_FILE).display()
            );
        }
    }
    let setup = CampaignSetup::new(&arm, &spec, None).context("campaign setup")?;
    let pool = match a.jobs {
        Some(j) => Some(
            rayon::ThreadPoolBuilder::new()
                .num_threads(j)
                .build()
                .context("starting the worker threads")?,
        ),
        None => None,
    };
    let jobs = pool
        .as_ref()
        .map_or_else(rayon::current_num_threads, |p| p.current_num_threads());

    // Calibration on fault-free runs (seeded: a resumed campaign gets the same thresholds),
    // in memory: nothing is written, no folder created, until it has succeeded.
    let (calibration, setup) = if spec.calibration.runs > 0 {
        let cal_bar = progress_bar(a.quiet, 1);
        cal_bar.set_prefix("calibrating");
        let calibrate = || setup.calibrate(&spec.calibration);
        let (cal, monitor) = match &pool {
            Some(p) => p.install(calibrate),
            None => calibrate(),
        }
        .context("threshold calibration")?;
        cal_bar.finish_and_clear();
        (Some(cal), setup.with_monitor(monitor))
    } else {
        (None, setup)
    };

    // The robot the runs are made on (so that `--resume` can refuse another one) and the
    // thresholds, written as one set.
    let mut files = Vec::new();
    if !a.out.join(ROBOT_COPY).exists() {
        let text =
            std::fs::read(&a.robot).with_context(|| format!("robot file {}", a.robot.display()))?;
        files.push((ROBOT_COPY.to_string(), text));
    }
    if let Some(cal) = &calibration {
        files.push((
            "calibration.json".to_string(),
            serde_json::to_string_pretty(cal)?.into_bytes(),
        ));
    }
    if !files.is_empty() {
        cli_util::write_set(&a.out, &files)?;
    }

    let bar = progress_bar(a.quiet, spec.runs);
    bar.set_prefix("campaign");
    let progress = |done: usize, _total: usize| bar.set_position(done as u64);
    let opts = RunnerOptions {
        jobs: a.jobs,
        resume: a.resume,
    };
    let outcome = ftarm_fdi::run_campaign(
        &spec,
        &limits,
        &a.out,
        &opts,
        |r| setup.simulate(r),
        &progress,
    )
    .context("campaign")?;
    bar.finish_and_clear();

    let stats = ftarm_fdi::summarise(&outcome.records, spec.deadline_s);
    let summary = Summary {
        robot: name,
        runs_file: outcome.runs_path.display().to_string(),
        executed_runs: outcome.executed,
        resumed_runs: outcome.skipped,
        jobs,
        wall_time_s: started.elapsed().as_secs_f64(),
        calibration: calibration.as_ref(),
        stats: &stats,
    };
    let path = a.out.join("summary.json");
    cli_util::write_file(&path, serde_json::to_string_pretty(&summary)?.as_bytes())?;
    if a.json {
        cli_util::print_json(&summary)?;
    } else {
        print_human(&stats, &summary, &path);
    }
    Ok(())
}

fn ms(x: Option<f64>) -> String {
    x.map_or("-".into(), |v| format!("{:.1} ms", v * 1e3))
}

fn print_human(s: &CampaignStats, summary: &Summary<'_>, path: &Path) {
    outln!(
        "{} runs ({} faulty, {} fault-free, {} failed) in {:.1} s on {} threads",
        s.runs,
        s.faulty_runs,
        s.fault_free_runs,
        s.failed_runs,
        summary.wall_time_s,
        summary.jobs
    );
    outln!(
        "detected within {:.0} ms: {}/{} ({:.1} %), late {}, missed {}",
        s.deadline_s * 1e3,
        s.detected,
        s.faulty_runs,
        100.0 * s.detection_rate,
        s.late,
        s.missed
    );
    outln!(
        "  of the {} faults whose effect exceeded the threshold: {} detected ({:.1} %)",
        s.effective_faulty_runs,
        s.detected_effective,
        100.0 * s.detection_rate_effective
    );
    outln!(
        "delay: median {}, 95th percentile {}, max {}",
        ms(s.delay.median_s),
        ms(s.delay.p95_s),
        ms(s.delay.max_s)
    );
    outln!(
        "false alarms: {} in {:.3} h of fault-free operation ({:.1} per hour, 95 % upper bound {:.1})",
        s.false_alarms,
        s.fault_free_hours,
        s.false_alarms_per_hour,
        s.false_alarms_per_hour_upper95
    );
    outln!(
        "isolation: {}/{} correct ({:.1} %)",
        s.isolated,
        s.detected,
        100.0 * s.isolation_accuracy
    );
    for (k, g) in &s.by_kind {
        outln!(
            "  {k}: detected {}/{} ({:.1} %; {}/{} with an effect above threshold), isolated {:.1} %, median delay {}",
            g.detected,
            g.runs,
            100.0 * g.detection_rate,
            g.detected_effective,
            g.effective,
            100.0 * g.isolation_accuracy,
            ms(g.delay.median_s)
        );
    }
    outln!("summary: {}", path.display());
}
