//! `cargo xtask sweep --out DIR [--spec FILE] [--jobs J] [--quiet] [--json]`: the uncertainty
//! sweep (detection against false alarms, fixed and adaptive thresholds, by uncertainty level,
//! per arm; [`ftarm_report::sweep`]).
//!
//! The sweep file (default `fixtures/sweeps/uncertainty.json`, paths in it relative to the
//! current folder) is checked before anything runs. DIR gets `summary.json` (every point),
//! `table.md` and one `roc-<arm>.svg` per arm, written whole at the end. The reproduction report
//! renders the sweep committed in `docs/reproduction/sweep`.

use crate::cli_util;
use anyhow::{Context, Result};
use std::path::PathBuf;

/// Subcommands of this module.
#[derive(clap::Subcommand)]
pub enum Cmd {
    /// The uncertainty sweep: detection rate, delays and false alarms per hour against the
    /// threshold, fixed and adaptive, at each uncertainty level, for each arm of the sweep file.
    Sweep(SweepArgs),
}

/// Arguments of `sweep`.
#[derive(clap::Args, Debug)]
pub struct SweepArgs {
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Sweep file (JSON: arms and the sweep spec).
    #[arg(long, default_value = ftarm_report::sweep::SWEEP_FILE)]
    pub spec: PathBuf,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Print the result (summary.json's content) on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Runs the command.
pub fn run(c: Cmd) -> Result<()> {
    let Cmd::Sweep(a) = c;
    ftarm_fdi::runner::check_jobs(a.jobs).context("--jobs")?;
    let file = ftarm_report::sweep::load(&a.spec)?;
    ftarm_report::writer::check_out_dir(&a.out)?;
    let run = || ftarm_report::sweep::run(&file, std::path::Path::new("."), a.quiet);
    let result = match a.jobs {
        None => run()?,
        Some(j) => rayon::ThreadPoolBuilder::new()
            .num_threads(j)
            .build()
            .context("starting the worker threads")?
            .install(run)?,
    };
    let files = ftarm_report::sweep::files(&result)?;
    cli_util::write_set(&a.out, &files)?;
    if a.json {
        outln!("{}", serde_json::to_string(&result)?);
    } else {
        for arm in &result.arms {
            outln!(
                "{}: {} levels in {:.1} s on {} threads",
                arm.arm.name,
                arm.levels.len(),
                arm.wall_time_s,
                arm.jobs
            );
        }
        outln!("sweep: {}", a.out.join("table.md").display());
    }
    Ok(())
}
