//! Runs one named scenario in memory and prints its headline and JSON summary, without writing
//! anything: what `ftarm scenario NAME --json` does, from a program of your own.
//!
//! ```sh
//! cargo run -p ftarm-report --example scenario -- fmea
//! ```

use ftarm_report::{RunOptions, load_named, run_scenario, scenario_names};

fn main() -> Result<(), ftarm_report::ReportError> {
    let name = std::env::args().nth(1).unwrap_or_else(|| "fmea".into());
    println!("named scenarios: {}", scenario_names()?.join(", "));
    let scn = load_named(&name)?;
    // No plots and no CSVs: the figures only (what the golden test of the reproduction runs).
    let out = run_scenario(
        &scn,
        &RunOptions {
            quiet: true,
            render: false,
        },
    )?;
    println!("scenario {} ({}):", out.name, out.kind);
    for line in &out.headline {
        println!("  {line}");
    }
    println!("{}", out.summary_json());
    Ok(())
}
