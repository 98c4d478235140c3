//! `cargo xtask campaign`: a fault-detection campaign over many seeded runs.
//!
//! `cargo xtask campaign --runs N --seed S --out DIR [--jobs J] [--quiet] [--resume]
//! [--spec FILE] [--robot FILE] [--shard K/N] [--json]`, and
//! `cargo xtask campaign merge --out DIR SHARD_DIR…`
//!
//! The campaign (a JSON spec file, or without `--spec` the paper arm's reference campaign,
//! `fixtures/campaigns/reference.json`, built in: see [`ftarm_report::paper`]; with
//! `--runs`/`--seed` overriding it) is validated first: a bad spec (negative
//! magnitude, a joint the arm lacks, an onset past the end, …) is an error and nothing runs.
//! The monitor's thresholds are then calibrated on fault-free runs seeded apart from the
//! campaign's (`DIR/calibration.json`), and the runs go to rayon's workers with a progress bar:
//! each finished run is appended to `DIR/runs.jsonl` at once, so an interrupted campaign keeps
//! what it did and `--resume` continues it. At the end `DIR/summary.json` (written whole) holds
//! the statistics: detection rate, false alarms per hour of fault-free operation, missed
//! detections within the deadline, delay median and 95th percentile, confusion matrix.
//!
//! `--shard K/N` runs only the K-th of N disjoint slices of the same campaign (same spec and
//! seed: the same runs and thresholds whatever N is; see [`ftarm_fdi::shard`]), so the slices
//! can run on different machines. `campaign merge` checks that its folders are exactly the
//! shards of one campaign and writes, into a new folder, what one unsharded run would have
//! written (the runs, the calibration, the summary). docs/fdi.md gives the Slurm and
//! Kubernetes recipes.

use crate::cli_util;
use anyhow::{Context, Result};
use ftarm_control::Arm;
use ftarm_fdi::{
    CampaignSetup, CampaignSpec, CampaignStats, MonitorCalibration, RunnerOptions, Shard,
};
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
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct CampaignArgs {
    /// `campaign merge`: join the shards of one campaign.
    #[command(subcommand)]
    pub sub: Option<CampaignSub>,
    /// Number of runs (overrides the spec file's).
    #[arg(long)]
    pub runs: Option<usize>,
    /// Seed of every random draw (overrides the spec file's; default 1).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output directory.
    #[arg(long, required = true)]
    pub out: Option<PathBuf>,
    /// Run only the K-th of N disjoint slices of the campaign (K from 1); merge the N folders
    /// with `campaign merge`.
    #[arg(long, value_name = "K/N", value_parser = parse_shard)]
    pub shard: Option<Shard>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Continue the campaign already in DIR (skips the run ids in DIR/runs.jsonl).
    #[arg(long)]
    pub resume: bool,
    /// Campaign spec (JSON); default the reference campaign of the paper's arm
    /// (fixtures/campaigns/reference.json: its five joints at θe, 1000 runs, seed 1).
    #[arg(long)]
    pub spec: Option<PathBuf>,
    /// Robot file (.json) or URDF (.urdf); every chain joint needs an actuator.
    #[arg(long, default_value = ftarm_report::paper::ROBOT)]
    pub robot: PathBuf,
    /// The chain in a URDF tree (kept in DIR/robot_chain.json: a resumed or merged campaign
    /// must use the same).
    #[command(flatten)]
    pub chain: cli_util::ChainArgs,
    /// Print the summary as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Subcommands of `campaign`.
#[derive(clap::Subcommand, Debug)]
pub enum CampaignSub {
    /// Check that the folders are exactly the shards of one campaign (same spec, robot and
    /// calibration; every run once) and write into a new folder what one unsharded run writes.
    Merge(MergeArgs),
}

/// Arguments of `campaign merge`.
#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// Output directory (must not exist yet, or be empty).
    #[arg(long)]
    pub out: PathBuf,
    /// The shard folders, in any order.
    #[arg(required = true, value_name = "SHARD_DIR")]
    pub shards: Vec<PathBuf>,
    /// Print the summary as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

fn parse_shard(s: &str) -> std::result::Result<Shard, String> {
    s.parse::<Shard>().map_err(|e| e.to_string())
}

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
    /// `K/N` for one shard's summary (its own runs only); absent for a whole campaign.
    #[serde(skip_serializing_if = "Option::is_none")]
    shard: Option<String>,
    /// For a merged campaign, how many shards it was joined from.
    #[serde(skip_serializing_if = "Option::is_none")]
    merged_shards: Option<usize>,
    #[serde(flatten)]
    stats: &'a CampaignStats,
}

/// Runs one subcommand.
pub fn run(cmd: Cmd) -> Result<()> {
    match cmd {
        Cmd::Campaign(a) => match &a.sub {
            Some(CampaignSub::Merge(m)) => merge(m),
            None => campaign(&a),
        },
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
        None => ftarm_report::paper::reference_campaign()?,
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
/// The chain chosen in it (`--base`, `--tip`), kept beside the copy.
const CHAIN_FILE: &str = "robot_chain.json";

fn chain_json(chain: &cli_util::ChainArgs) -> Vec<u8> {
    let v = serde_json::json!({ "base": chain.base, "tip": chain.tip });
    serde_json::to_vec_pretty(&v).unwrap_or_default()
}

/// With `--resume`, before anything is recomputed or written: the folder's spec and robot must
/// be this campaign's, or its runs would be mixed with another campaign's (and its
/// calibration.json overwritten).
fn check_resume(a: &CampaignArgs, out: &Path, spec: &ftarm_fdi::CampaignSpec) -> Result<()> {
    if !a.resume {
        return Ok(());
    }
    let spec_path = out.join(ftarm_fdi::layout::SPEC_FILE);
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
    let robot_copy = out.join(ROBOT_COPY);
    if let Ok(old) = std::fs::read(&robot_copy) {
        let now =
            std::fs::read(&a.robot).with_context(|| format!("robot file {}", a.robot.display()))?;
        if old != now {
            anyhow::bail!(
                "--resume: the campaign in {} was run on another robot file ({} differs from {})",
                out.display(),
                robot_copy.display(),
                a.robot.display()
            );
        }
    }
    let chain_path = out.join(CHAIN_FILE);
    if let Ok(old) = std::fs::read(&chain_path)
        && old != chain_json(&a.chain)
    {
        anyhow::bail!(
            "--resume: the campaign in {} was run on another chain (--base/--tip; see {})",
            out.display(),
            chain_path.display()
        );
    }
    Ok(())
}

fn campaign(a: &CampaignArgs) -> Result<()> {
    let started = Instant::now();
    let out = a.out.as_deref().context("--out is required")?;
    let spec = load_spec(a)?;
    let robot = cli_util::load_robot_in(&a.robot, &a.chain)?;
    let name = robot.name().to_string();
    let arm = Arm::new(robot).with_context(|| format!("robot file {}", a.robot.display()))?;
    let limits = CampaignSetup::limits(&arm);
    // Validate before anything is written or simulated.
    spec.validate(&limits).context("campaign spec")?;
    ftarm_fdi::runner::check_jobs(a.jobs).context("--jobs")?;
    check_campaign_out(a, out, &spec)?;
    let setup = CampaignSetup::new(&arm, &spec, None).context("campaign setup")?;
    let pool = worker_pool(a.jobs)?;
    let jobs = pool
        .as_ref()
        .map_or_else(rayon::current_num_threads, |p| p.current_num_threads());
    let (calibration, setup) = calibrate(a, &spec, setup, pool.as_ref())?;
    write_setup(a, out, calibration.as_ref())?;
    let bar = progress_bar(a.quiet, a.shard.unwrap_or(Shard::WHOLE).len(spec.runs));
    bar.set_prefix("campaign");
    let progress = |done: usize, _total: usize| bar.set_position(done as u64);
    let opts = RunnerOptions {
        jobs: a.jobs,
        resume: a.resume,
        shard: a.shard,
    };
    let outcome =
        ftarm_fdi::run_campaign(&spec, &limits, out, &opts, |r| setup.simulate(r), &progress)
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
        shard: a.shard.map(|s| s.to_string()),
        merged_shards: None,
        stats: &stats,
    };
    let path = out.join("summary.json");
    cli_util::write_file(&path, serde_json::to_string_pretty(&summary)?.as_bytes())?;
    if a.json {
        cli_util::print_json(&summary)?;
    } else {
        print_human(&stats, &summary, &path);
    }
    Ok(())
}

/// `--out` a folder (or new), the same campaign when resumed, and a started campaign refused
/// without `--resume` now, before the calibration would rewrite its calibration.json.
fn check_campaign_out(a: &CampaignArgs, out: &Path, spec: &CampaignSpec) -> Result<()> {
    if std::fs::metadata(out).is_ok_and(|m| !m.is_dir()) {
        anyhow::bail!("--out {} exists and is not a folder", out.display());
    }
    check_resume(a, out, spec)?;
    if !a.resume {
        let done = ftarm_fdi::runner::count_runs(out).context("campaign")?;
        if done > 0 {
            anyhow::bail!(
                "campaign: {} already holds {done} runs; pass --resume to continue it, or use another --out",
                out.join(ftarm_fdi::layout::RUNS_FILE).display()
            );
        }
    }
    Ok(())
}

/// The `--jobs` worker threads, or none (rayon's global pool).
fn worker_pool(jobs: Option<usize>) -> Result<Option<rayon::ThreadPool>> {
    jobs.map(|j| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(j)
            .build()
            .context("starting the worker threads")
    })
    .transpose()
}

/// Calibration on fault-free runs (seeded: a resumed campaign gets the same thresholds), in
/// memory: nothing is written, no folder created, until it has succeeded.
fn calibrate(
    a: &CampaignArgs,
    spec: &CampaignSpec,
    setup: CampaignSetup,
    pool: Option<&rayon::ThreadPool>,
) -> Result<(Option<MonitorCalibration>, CampaignSetup)> {
    if spec.calibration.runs == 0 {
        return Ok((None, setup));
    }
    let cal_bar = progress_bar(a.quiet, 1);
    cal_bar.set_prefix("calibrating");
    let calibrate = || setup.calibrate(&spec.calibration);
    let (cal, monitor) = match pool {
        Some(p) => p.install(calibrate),
        None => calibrate(),
    }
    .context("threshold calibration")?;
    cal_bar.finish_and_clear();
    let setup = setup.with_monitor(monitor);
    Ok((Some(cal), setup))
}

/// The robot the runs are made on (so that `--resume` can refuse another one), its chain and
/// the thresholds, written as one set.
fn write_setup(
    a: &CampaignArgs,
    out: &Path,
    calibration: Option<&MonitorCalibration>,
) -> Result<()> {
    let mut files = Vec::new();
    if !out.join(ROBOT_COPY).exists() {
        let text =
            std::fs::read(&a.robot).with_context(|| format!("robot file {}", a.robot.display()))?;
        files.push((ROBOT_COPY.to_string(), text));
    }
    if !out.join(CHAIN_FILE).exists() {
        files.push((CHAIN_FILE.to_string(), chain_json(&a.chain)));
    }
    if let Some(cal) = calibration {
        files.push((
            "calibration.json".to_string(),
            serde_json::to_string_pretty(cal)?.into_bytes(),
        ));
    }
    if !files.is_empty() {
        cli_util::write_set(out, &files)?;
    }
    Ok(())
}

/// The files that every shard of one campaign must hold byte for byte the same, and that the
/// merged folder keeps: the robot the runs were made on and its chain, and the calibrated
/// thresholds (seeded, so every shard calibrates to the same ones; a difference means another
/// robot or build).
const SHARED_FILES: [&str; 3] = [ROBOT_COPY, "calibration.json", CHAIN_FILE];

/// The shared files' contents, the same in every shard (or missing in all).
type Shared = Vec<(&'static str, Option<Vec<u8>>)>;

fn merge(m: &MergeArgs) -> Result<()> {
    let started = Instant::now();
    check_merge_out(&m.out)?;
    let merged = ftarm_fdi::merge_shards(&m.shards).context("campaign merge")?;
    let first = &merged.dirs[0];
    let shared = shared_files(&merged)?;
    let (robot, jobs, wall_time_s) = shard_summaries(&merged)?;
    let calibration: Option<MonitorCalibration> = match &shared[1].1 {
        Some(bytes) => Some(serde_json::from_slice(bytes).with_context(|| {
            format!("campaign merge: {}", first.join(SHARED_FILES[1]).display())
        })?),
        None => None,
    };
    let stats = ftarm_fdi::summarise(&merged.records, merged.spec.deadline_s);
    let path = m.out.join("summary.json");
    let summary = Summary {
        robot: robot.unwrap_or_default(),
        runs_file: m
            .out
            .join(ftarm_fdi::layout::RUNS_FILE)
            .display()
            .to_string(),
        executed_runs: merged.records.len(),
        resumed_runs: 0,
        jobs,
        wall_time_s: wall_time_s + started.elapsed().as_secs_f64(),
        calibration: calibration.as_ref(),
        shard: None,
        merged_shards: Some(merged.dirs.len()),
        stats: &stats,
    };
    // Whole or not at all, into the new (or empty) folder.
    cli_util::write_set(&m.out, &merged_files(&merged, shared, &summary)?)?;
    if m.json {
        cli_util::print_json(&summary)?;
    } else {
        print_human(&stats, &summary, &path);
    }
    Ok(())
}

/// The merged folder is new, or an empty folder.
fn check_merge_out(out: &Path) -> Result<()> {
    if let Ok(mut entries) = std::fs::read_dir(out) {
        if entries.next().is_some() {
            anyhow::bail!(
                "--out {} already exists and is not empty; merge into a new folder",
                out.display()
            );
        }
    } else if out.exists() {
        anyhow::bail!("--out {} exists and is not a folder", out.display());
    }
    Ok(())
}

/// Each of [`SHARED_FILES`], checked the same in every shard.
fn shared_files(merged: &ftarm_fdi::MergedCampaign) -> Result<Shared> {
    let first = &merged.dirs[0];
    let mut shared: Shared = Vec::new();
    for name in SHARED_FILES {
        let read = |dir: &Path| std::fs::read(dir.join(name)).ok();
        let bytes = read(first);
        for dir in &merged.dirs[1..] {
            if read(dir) != bytes {
                anyhow::bail!(
                    "campaign merge: {} differs from {} (or is missing in one of them): the shards were not run on the same robot and thresholds",
                    dir.join(name).display(),
                    first.join(name).display()
                );
            }
        }
        shared.push((name, bytes));
    }
    Ok(shared)
}

/// The robot's name, as each shard's summary gives it (the same in all); the threads and the
/// wall time of the shards (their total threads and the longest shard's time).
fn shard_summaries(merged: &ftarm_fdi::MergedCampaign) -> Result<(Option<String>, usize, f64)> {
    let first = &merged.dirs[0];
    let mut robot = None;
    let (mut jobs, mut wall_time_s) = (0usize, 0.0f64);
    for dir in &merged.dirs {
        let path = dir.join("summary.json");
        let text = std::fs::read_to_string(&path).with_context(|| {
            format!(
                "campaign merge: {} (a shard writes it when it finishes)",
                path.display()
            )
        })?;
        let v: serde_json::Value = serde_json::from_str(&text)
            .with_context(|| format!("campaign merge: {}", path.display()))?;
        let name = v["robot"].as_str().map(str::to_string);
        jobs += v["jobs"].as_u64().unwrap_or(0) as usize;
        wall_time_s = wall_time_s.max(v["wall_time_s"].as_f64().unwrap_or(0.0));
        if robot.is_some() && name != robot {
            anyhow::bail!(
                "campaign merge: {} names another robot than {}",
                path.display(),
                first.join("summary.json").display()
            );
        }
        robot = name;
    }
    Ok((robot, jobs, wall_time_s))
}

/// The merged folder's files: the shared ones, the spec, the whole shard, the runs and the
/// summary.
fn merged_files(
    merged: &ftarm_fdi::MergedCampaign,
    shared: Shared,
    summary: &Summary,
) -> Result<Vec<(String, Vec<u8>)>> {
    let mut runs = String::new();
    for r in &merged.records {
        runs.push_str(&serde_json::to_string(r)?);
        runs.push('\n');
    }
    let mut files: Vec<(String, Vec<u8>)> = shared
        .into_iter()
        .filter_map(|(name, bytes)| bytes.map(|b| (name.to_string(), b)))
        .collect();
    files.push((
        ftarm_fdi::layout::SPEC_FILE.to_string(),
        serde_json::to_string_pretty(&merged.spec)?.into_bytes(),
    ));
    files.push((
        ftarm_fdi::layout::SHARD_FILE.to_string(),
        serde_json::to_string_pretty(&Shard::WHOLE)?.into_bytes(),
    ));
    files.push((ftarm_fdi::layout::RUNS_FILE.to_string(), runs.into_bytes()));
    files.push((
        "summary.json".to_string(),
        serde_json::to_string_pretty(summary)?.into_bytes(),
    ));
    Ok(files)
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
