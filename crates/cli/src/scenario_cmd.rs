//! Scenarios, plots and the reproduction report: the command line over ftarm-report.
//!
//! - `scenario NAME --out DIR` runs `fixtures/scenarios/NAME.json`; `scenario --file F --out
//!   DIR` runs any scenario file. Each writes a JSON summary (the figures that matter, with
//!   units), CSV time series and SVG plots, whole or not at all.
//! - `reproduce [--out DIR]` runs every scenario and writes `DIR/report.md`: the paper's figures
//!   and numbers next to ours, with a verdict for each.
//! - `fmea-check FILE --out DIR` simulates every FMEA failure mode that names a fault model and
//!   sets the measured detectability beside the stated D index.

use crate::cli_util::{load_robot_in, print_json, write_set};
use anyhow::{Result, bail};
use ftarm_report::{Outputs, RunOptions, fmea_check, load_named, repo_root, run_scenario, spec};
use std::path::{Path, PathBuf};

/// Subcommands of this module.
#[derive(clap::Subcommand)]
pub enum Cmd {
    /// Run one scenario and write its JSON summary, CSV time series and SVG plots.
    Scenario(ScenarioArgs),
    /// Run every scenario and write the reproduction report (report.md, plots, summary.json).
    Reproduce(ReproduceArgs),
    /// Simulate each FMEA failure mode that names a fault model; compare detectability with D.
    FmeaCheck(FmeaCheckArgs),
}

/// Arguments of `scenario`.
#[derive(clap::Args)]
pub struct ScenarioArgs {
    /// Scenario name: the file fixtures/scenarios/NAME.json (see --list).
    #[arg(conflicts_with = "file", required_unless_present_any = ["file", "list"])]
    name: Option<String>,
    /// Run this scenario file instead of a named one.
    #[arg(long)]
    file: Option<PathBuf>,
    /// Output folder [default: target/scenario/NAME].
    #[arg(long)]
    out: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Print the summary as one JSON object on stdout.
    #[arg(long)]
    json: bool,
    /// List the named scenarios and exit.
    #[arg(long)]
    list: bool,
}

/// Arguments of `reproduce`.
#[derive(clap::Args)]
pub struct ReproduceArgs {
    /// Output folder.
    #[arg(long, default_value = "target/reproduce")]
    out: PathBuf,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Leave the CSV time series out (for the committed copy in docs/reproduction/).
    #[arg(long)]
    no_csv: bool,
    /// Compute the figures only: no plots, no CSVs (what the golden test runs).
    #[arg(long)]
    figures_only: bool,
}

/// Arguments of `fmea-check`.
#[derive(clap::Args)]
pub struct FmeaCheckArgs {
    /// FMEA file (JSON or CSV).
    pub(crate) file: PathBuf,
    /// Output folder.
    #[arg(long)]
    pub(crate) out: PathBuf,
    /// Robot file (.json) or URDF (.urdf); every chain joint needs an actuator.
    #[arg(long, default_value = ftarm_report::paper::ROBOT)]
    pub(crate) robot: PathBuf,
    /// The chain in a URDF tree.
    #[command(flatten)]
    pub(crate) chain: crate::cli_util::ChainArgs,
    /// Seeded runs per failure mode.
    #[arg(long, default_value_t = 8)]
    pub(crate) runs: usize,
    /// Seed of the first run.
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// Alarms later than this after the onset are missed detections [s].
    #[arg(long, default_value_t = 0.5)]
    pub(crate) window: f64,
    /// Gaussian encoder noise on top of the quantisation [deg].
    #[arg(long, default_value_t = 0.0)]
    pub(crate) noise_deg: f64,
    /// The operating point θe of the task, one angle per joint [deg], comma-separated; default
    /// the middle of each joint's limits (0 for a continuous joint), on the paper's arm too:
    /// its θe is 60,-4,45,-31,0.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        value_name = "DEG,…"
    )]
    pub(crate) operating_point_deg: Option<Vec<f64>>,
    /// No progress bar.
    #[arg(long)]
    pub(crate) quiet: bool,
}

/// The headline figures of a run, for the terminal.
fn print_summary(out: &Outputs, dir: &Path, n_files: usize) {
    outln!(
        "scenario {} ({}): {} files in {}",
        out.name,
        out.kind,
        n_files,
        dir.display()
    );
    for line in &out.headline {
        outln!("  {line}");
    }
}

fn scenario(args: ScenarioArgs) -> Result<()> {
    if args.list {
        for n in ftarm_report::scenario_names()? {
            outln!("{n}");
        }
        return Ok(());
    }
    let scn = match (&args.name, &args.file) {
        (_, Some(f)) => spec::load(f, &repo_root())?,
        (Some(n), None) => load_named(n)?,
        (None, None) => bail!("give a scenario NAME or --file FILE"),
    };
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("target/scenario").join(&scn.file.name));
    let ro = RunOptions {
        quiet: args.quiet,
        render: true,
    };
    let out = run_scenario(&scn, &ro)?;
    let files = out.all_files("")?;
    write_set(&dir, &files)?;
    if args.json {
        print_json(&out.summary_json())?;
    } else {
        print_summary(&out, &dir, files.len());
    }
    Ok(())
}

/// `fmea-check`: the options checked, the robot loaded, the check run and written.
fn fmea_check(a: &FmeaCheckArgs) -> Result<()> {
    let opts = fmea_check::options(
        a.runs,
        a.seed,
        a.window,
        a.noise_deg,
        a.operating_point_deg.as_deref(),
    )?;
    let robot = load_robot_in(&a.robot, &a.chain)?;
    let c = fmea_check::check(&a.file, robot, &opts, a.quiet)?;
    write_set(&a.out, &c.files)?;
    for line in c.lines(&a.file, &a.out) {
        outln!("{line}");
    }
    Ok(())
}

/// Runs one subcommand.
pub fn run(cmd: Cmd) -> Result<()> {
    match cmd {
        Cmd::Scenario(a) => scenario(a),
        Cmd::Reproduce(a) => {
            let ro = RunOptions {
                quiet: a.quiet,
                render: !a.figures_only,
            };
            for line in ftarm_report::reproduce::reproduce(&a.out, &ro, a.no_csv)? {
                outln!("{line}");
            }
            Ok(())
        }
        Cmd::FmeaCheck(a) => fmea_check(&a),
    }
}
