//! Reproduction: every scenario under `fixtures/scenarios/`, then the report.
//!
//! The scenarios run in parallel (rayon); their outputs go to `DIR/<scenario>/`, the report to
//! `DIR/report.md` and every summary to `DIR/summary.json` (the file the golden test compares
//! with the committed copy in `docs/reproduction/`). Nothing is written unless every scenario
//! succeeded, and then everything is written whole.

use crate::error::{Context, Result};
use crate::output::{Outputs, progress};
use crate::report;
use crate::writer::write_set;
use crate::{RunOptions, load_named, run_scenario, scenario_names};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;

/// What one reproduction produced, by scenario name.
pub struct Reproduction {
    /// Outputs by scenario name.
    pub outputs: BTreeMap<String, Outputs>,
    /// What the fault tolerance buys ([`crate::reliability`]), computed from the scenarios'
    /// summaries once they have all run.
    pub reliability: Outputs,
    /// How the paper's results move with the assumed robot figures ([`crate::sensitivity`]).
    pub sensitivity: Outputs,
    /// The committed uncertainty sweep ([`crate::sweep`]) and its files, if there is one: it
    /// is rendered, not run again (hours of simulated operation).
    pub sweep: Option<(crate::sweep::SweepResult, crate::sweep::Files)>,
}

impl Reproduction {
    /// Every scenario's summary, by name: the content of `summary.json`.
    pub fn summaries(&self) -> serde_json::Value {
        let mut all = scenario_summaries(&self.outputs);
        if let serde_json::Value::Object(m) = &mut all {
            m.insert("reliability".into(), self.reliability.summary_json());
            m.insert("sensitivity".into(), self.sensitivity.summary_json());
        }
        all
    }
}

/// Every scenario's summary, by name.
fn scenario_summaries(outputs: &BTreeMap<String, Outputs>) -> serde_json::Value {
    serde_json::Value::Object(
        outputs
            .iter()
            .map(|(k, o)| (k.clone(), o.summary_json()))
            .collect(),
    )
}

/// Runs every named scenario.
pub fn run_all(ro: &RunOptions) -> Result<Reproduction> {
    let names = scenario_names()?;
    let scenarios = names
        .iter()
        .map(|n| load_named(n))
        .collect::<Result<Vec<_>>>()?;
    let pb = progress(scenarios.len() as u64, "scenarios", ro.quiet);
    let inner = RunOptions { quiet: true, ..*ro };
    let (results, sensitivity): (Vec<Result<Outputs>>, _) = rayon::join(
        || {
            scenarios
                .par_iter()
                .map(|s| {
                    let r = run_scenario(s, &inner);
                    pb.inc(1);
                    pb.set_message(s.file.name.clone());
                    r
                })
                .collect()
        },
        || crate::sensitivity::run(ro.render),
    );
    pb.finish_and_clear();
    let mut outputs = BTreeMap::new();
    for (name, r) in names.iter().zip(results) {
        outputs.insert(name.clone(), r?);
    }
    let reliability = crate::reliability::run(
        &scenario_summaries(&outputs),
        &crate::repo_root(),
        ro.render,
    )
    .context("what the fault tolerance buys")?;
    Ok(Reproduction {
        outputs,
        reliability,
        sensitivity: sensitivity.context("sensitivity to the assumed robot figures")?,
        sweep: crate::sweep::committed(&crate::repo_root()).context("the committed sweep")?,
    })
}

/// Runs everything and writes `dir` (CSV files left out with `no_csv`). Returns the lines for
/// the terminal: the verdict table and where the report is.
pub fn reproduce(dir: &Path, ro: &RunOptions, no_csv: bool) -> Result<Vec<String>> {
    let rep = run_all(ro)?;
    let rows = report::rows(&rep.summaries());
    let mut files = Vec::new();
    let reliability = ("reliability".to_string(), &rep.reliability);
    let sensitivity = ("sensitivity".to_string(), &rep.sensitivity);
    let all = rep.outputs.iter().chain([
        (&reliability.0, reliability.1),
        (&sensitivity.0, sensitivity.1),
    ]);
    for (name, o) in all {
        for (path, bytes) in o.all_files(name)? {
            if !(no_csv && path.ends_with(".csv")) {
                files.push((path, bytes));
            }
        }
    }
    if let Some((_, sweep)) = &rep.sweep {
        files.extend(sweep.iter().map(|(f, b)| (format!("sweep/{f}"), b.clone())));
    }
    files.push((
        "summary.json".to_string(),
        serde_json::to_vec_pretty(&rep.summaries())?,
    ));
    files.push((
        "report.md".to_string(),
        report::markdown(&rep, &rows).into_bytes(),
    ));
    write_set(dir, &files).with_context(|| format!("writing the report into {}", dir.display()))?;
    Ok(vec![
        report::terminal_table(&rows),
        format!("report: {}", dir.join("report.md").display()),
    ])
}
