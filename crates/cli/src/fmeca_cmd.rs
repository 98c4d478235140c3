//! `ftarm fmeca FILE --out DIR [--fmea FMEA]`: the FMECA criticality analysis
//! (MIL-STD-1629A task 102) of an FMEA extended with failure rates (docs/fta.md, "FMECA").
//!
//! Writes `criticality.md` (modes by decreasing Cm = β·α·λp·t, items' Cr per severity class),
//! `criticality.csv`, `criticality.json` and `criticality_matrix.svg` into DIR, whole or not
//! at all, and prints the five most critical modes. With `--fmea`, every mode must extend a row
//! of that FMEA file. Bad input is one line naming the item or field, exit 2.

use crate::cli_util;
use anyhow::Result;
use std::path::PathBuf;

/// Subcommands of this module.
#[derive(clap::Subcommand)]
pub enum Cmd {
    /// FMECA criticality (MIL-STD-1629A task 102): table and criticality matrix SVG.
    Fmeca {
        /// The FMECA file (JSON, e.g. fixtures/fmeca/sirts.json).
        file: PathBuf,
        /// The FMEA file whose rows the modes extend (checked when given).
        #[arg(long, value_name = "FMEA")]
        fmea: Option<PathBuf>,
        /// The output folder.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
}

/// Runs one subcommand.
pub fn run(cmd: Cmd) -> Result<()> {
    let Cmd::Fmeca { file, fmea, out } = cmd;
    let c = ftarm_report::fmeca::load(&file, fmea.as_deref())?;
    let written = cli_util::write_set(&out, &c.files()?)?;
    let mut modes: Vec<_> = c.report.modes.iter().collect();
    modes.sort_by(|a, b| b.cm.total_cmp(&a.cm));
    for m in modes.iter().take(5) {
        cli_util::out(format_args!(
            "{:<24} {:<20} class {:<3} Cm = {:.3e}{}\n",
            m.fmea_row,
            m.item,
            ["I", "II", "III", "IV"][m.severity.index()],
            m.cm,
            if m.illustrative {
                " (illustrative rate)"
            } else {
                ""
            }
        ));
    }
    for p in written {
        cli_util::out(format_args!("wrote {}\n", p.display()));
    }
    Ok(())
}
