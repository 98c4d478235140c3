//! Scenarios, plots and the reproduction report.
//!
//! - `cargo xtask scenario NAME --out DIR` runs `fixtures/scenarios/NAME.json`;
//!   `cargo xtask scenario --file F --out DIR` runs any scenario file. Each writes a JSON summary
//!   (the figures that matter, with units), CSV time series and SVG plots, whole or not at all.
//! - `cargo xtask reproduce [--out DIR]` runs every scenario and writes `DIR/report.md`: the
//!   paper's figures and numbers next to ours, with a verdict for each.
//! - `cargo xtask fmea-check FILE --out DIR` simulates every FMEA failure mode that names a
//!   fault model and sets the measured detectability beside the stated D index.
//!
//! A scenario is data (a file, [`spec`]) plus one function that runs it (one module per kind).
//! No physics lives here: the runners call the library crates and format their results.

mod accommodation;
mod arm;
mod detection;
mod faults;
mod fmea;
mod fmea_check;
mod free_fall;
mod operating_point;
mod output;
pub mod paper;
mod pipeline;
mod plot;
mod report;
mod reproduce;
mod series;
mod spec;
mod workspace;

use crate::cli_util::write_set;
use anyhow::{Context, Result, bail};
use output::Outputs;
use spec::{Kind, Scenario};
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

/// How a scenario is run.
#[derive(Debug, Clone, Copy)]
pub struct RunOptions {
    /// No progress bars.
    pub quiet: bool,
    /// Draw the plots and build the CSVs.
    pub render: bool,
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
    #[arg(long, default_value = paper::ROBOT)]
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

/// The repository root (the folder holding `fixtures/`), fixed at build time.
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

/// The folder of named scenarios.
pub fn scenarios_dir() -> PathBuf {
    repo_root().join("fixtures").join("scenarios")
}

/// The named scenarios (file stems under `fixtures/scenarios/`), sorted.
pub fn scenario_names() -> Result<Vec<String>> {
    let dir = scenarios_dir();
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .with_context(|| format!("listing {}", dir.display()))?
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .filter_map(|p| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
        .collect();
    names.sort();
    Ok(names)
}

/// Loads the named scenario.
pub fn load_named(name: &str) -> Result<Scenario> {
    let path = scenarios_dir().join(format!("{name}.json"));
    if !path.is_file() {
        let known = scenario_names().unwrap_or_default().join(", ");
        bail!("no scenario '{name}' (known: {known})");
    }
    spec::load(&path, &repo_root())
}

/// Runs a loaded scenario: everything is computed in memory, nothing is written.
pub fn run_scenario(scn: &Scenario, ro: &RunOptions) -> Result<Outputs> {
    match scn.file.kind {
        Kind::Fmea => fmea::run(scn, ro),
        Kind::Workspace => workspace::run(scn, ro),
        Kind::FreeFall => free_fall::run(scn, ro),
        Kind::Accommodation => accommodation::run(scn, ro),
        Kind::Detection => detection::run(scn, ro),
        Kind::Pipeline => pipeline::run(scn, ro),
        Kind::OperatingPoint => operating_point::run(scn, ro),
    }
    .map(|mut out| {
        let robot = scn
            .robot_path
            .strip_prefix(repo_root())
            .unwrap_or(&scn.robot_path);
        out.summary.put("robot", robot.display().to_string(), "");
        out
    })
    .with_context(|| format!("scenario {}", scn.file.name))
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
        for n in scenario_names()? {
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
        crate::cli_util::print_json(&out.summary_json())?;
    } else {
        print_summary(&out, &dir, files.len());
    }
    Ok(())
}

/// Runs one subcommand.
pub fn run(cmd: Cmd) -> Result<()> {
    match cmd {
        Cmd::Scenario(a) => scenario(a),
        Cmd::Reproduce(a) => reproduce::reproduce(
            &a.out,
            &RunOptions {
                quiet: a.quiet,
                render: !a.figures_only,
            },
            a.no_csv,
        ),
        Cmd::FmeaCheck(a) => fmea_check::run_args(&a),
    }
}
