//! `cargo xtask fmea FILE [--format md|csv|json] [--threshold N]`: rank an FMEA file.
//!
//! Loads a JSON or CSV analysis (format in `docs/fmea.md`), ranks it by decreasing
//! RPN = O·S·D, flags the rows above the critical threshold, and prints the ranked table on
//! stdout: Markdown (default, with the per-subsystem summary and the S × O matrix), CSV, or
//! one JSON object on one line. A file that fails validation is an error naming the row and
//! the field (main prints it on one line and exits with code 2).

use crate::cli_util;
use anyhow::{Context, Result};
use ftarm_fmea::{Analysis, FmeaError, Format, ReportOptions};
use std::path::PathBuf;

/// Output formats of `fmea`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum OutFormat {
    /// Markdown tables: ranked failure modes, summary by subsystem, criticality matrix.
    Md,
    /// CSV with `# key: value` header comments (loads back as an analysis).
    Csv,
    /// One JSON object on one line (loads back as an analysis).
    Json,
}

impl From<OutFormat> for Format {
    fn from(f: OutFormat) -> Self {
        match f {
            OutFormat::Md => Format::Markdown,
            OutFormat::Csv => Format::Csv,
            OutFormat::Json => Format::Json,
        }
    }
}

/// Subcommands of this module.
#[derive(clap::Subcommand)]
pub enum Cmd {
    /// Rank an FMEA file (JSON or CSV) by decreasing RPN = O·S·D and print the table.
    Fmea {
        /// The analysis, `.json` or `.csv` (e.g. fixtures/fmea/sirts.json).
        file: PathBuf,
        /// Output format.
        #[arg(long, value_enum, default_value_t = OutFormat::Md)]
        format: OutFormat,
        /// Same as `--format json`.
        #[arg(long, conflicts_with = "format")]
        json: bool,
        /// Critical threshold: rows with RPN > N are flagged. Default: the file's
        /// `critical_threshold`, else (max/2)³ of its scale (8 on 1–4, 125 on 1–10).
        #[arg(long, value_name = "N")]
        threshold: Option<u32>,
    },
}

/// Runs one subcommand.
pub fn run(cmd: Cmd) -> Result<()> {
    match cmd {
        Cmd::Fmea {
            file,
            format,
            json,
            threshold,
        } => {
            let format = if json { OutFormat::Json } else { format };
            rank_file(&file, format, threshold)
        }
    }
}

/// Loads, ranks and prints one file.
fn rank_file(file: &std::path::Path, format: OutFormat, threshold: Option<u32>) -> Result<()> {
    // Errors about the file itself already name it; the others get the file as context.
    let analysis = Analysis::from_path(file).map_err(|e| match e {
        FmeaError::Io { .. } | FmeaError::UnknownFormat { .. } => anyhow::Error::new(e),
        e => anyhow::Error::new(e).context(file.display().to_string()),
    })?;
    let report = analysis
        .report(&ReportOptions { threshold })
        .with_context(|| format!("{}", file.display()))?;
    match format {
        OutFormat::Json => cli_util::print_json(&report.to_json())?,
        other => outp!("{}", report.render(other.into())),
    }
    Ok(())
}
