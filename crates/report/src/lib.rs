//! ftarm-report: the scenarios, their plots and the reproduction report, as a library.
//!
//! A scenario is data — a file under `fixtures/scenarios/` or anywhere ([`spec`]) — and one
//! module that runs it ([`scenarios`], one file per kind): a short sequence of calls into the
//! library crates (kinematics, dynamics, control, fdi, fmea, accommodation) whose results become
//! [`Outputs`]: a JSON summary with units, CSV time series and SVG plots ([`plot`]), all in
//! memory. [`writer::write_set`] then writes them whole or not at all. On top:
//!
//! - [`reproduce`]: every named scenario in parallel, then `report.md` — the paper's figures and
//!   numbers next to ours, with a verdict for each ([`report`]) — and `summary.json`;
//! - [`fmea_check`]: every FMEA failure mode that names a fault model simulated, the measured
//!   detectability set beside the stated D index;
//! - [`paper`]: the paper's few defaults (its arm, its operating point, the reference campaign).
//!
//! The `ftarm` command (crate ftarm-cli) and `cargo xtask` are thin runners over this crate. No
//! physics lives here: it calls the library crates and formats their results.
//!
//! ```
//! use ftarm_report::{RunOptions, load_named, run_scenario, scenario_names};
//!
//! assert!(scenario_names()?.iter().any(|n| n == "fmea"));
//! // The FMEA of the paper's arm ranked by RPN, in memory (no plots, nothing written).
//! let scn = load_named("fmea")?;
//! let out = run_scenario(&scn, &RunOptions { quiet: true, render: false })?;
//! assert_eq!(out.name, "fmea");
//! assert!(out.summary_json()["robot"] == "fixtures/sirts.json");
//! # Ok::<(), ftarm_report::ReportError>(())
//! ```

pub mod end_to_end;
pub mod error;
pub mod fmea_check;
pub mod fmeca;
pub mod identify;
pub mod monitor;
pub mod output;
pub mod paper;
pub mod plot;
pub mod reliability;
pub mod report;
pub mod reproduce;
pub mod scenarios;
pub mod sensitivity;
pub mod series;
pub mod spec;
pub mod sweep;
pub mod writer;

mod arm;
mod faults;

pub use error::{ReportError, Result};
pub use output::Outputs;
pub use spec::{Kind, Scenario};

use error::{Context, bail};
use scenarios::{accommodation, detection, fmea, free_fall, operating_point, pipeline, workspace};
use std::path::{Path, PathBuf};

/// How a scenario is run.
#[derive(Debug, Clone, Copy)]
pub struct RunOptions {
    /// No progress bars.
    pub quiet: bool,
    /// Draw the plots and build the CSVs.
    pub render: bool,
}

/// The repository root (the folder holding `fixtures/`), fixed at build time.
pub fn repo_root() -> PathBuf {
    // crates/report → the repository root.
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .nth(2)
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
