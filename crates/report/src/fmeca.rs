//! The FMECA outputs (MIL-STD-1629A task 102, computed by [`ftarm_fta::fmeca`]): the mode
//! criticality table (Cm = β·α·λp·t), the item criticality per severity class (Cr), as
//! Markdown, CSV and JSON, and the criticality matrix as SVG. `ftarm fmeca` writes them.

use crate::error::{Context, Result};
use ftarm_fta::fmeca::{Fmeca, Report, criticality_matrix_svg};
use std::fmt::Write as _;
use std::path::Path;

/// A loaded FMECA and its task-102 report.
pub struct Criticality {
    /// The analysis as read.
    pub fmeca: Fmeca,
    /// Cm per mode and Cr per item and class.
    pub report: Report,
}

/// Loads an FMECA file and checks it; with `fmea`, every mode's `fmea_row` must be a row id of
/// that FMEA file.
pub fn load(path: &Path, fmea: Option<&Path>) -> Result<Criticality> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {name}"))?;
    let fmeca = Fmeca::from_json_str(&name, &text)?;
    if let Some(f) = fmea {
        let rows = ftarm_fmea::Analysis::from_path(f)
            .with_context(|| format!("FMEA file {}", f.display()))?;
        let ids: Vec<&str> = rows.rows.iter().map(|r| r.id.as_str()).collect();
        fmeca.validate(Some(&ids)).with_context(|| name.clone())?;
    }
    let report = fmeca.report().with_context(|| name.clone())?;
    Ok(Criticality { fmeca, report })
}

const CLASSES: [&str; 4] = ["I", "II", "III", "IV"];

impl Criticality {
    /// λp, α and β of a mode, found by its item and row.
    fn figures(&self, item: &str, row: &str) -> (f64, f64, f64) {
        self.fmeca
            .items
            .iter()
            .find(|i| i.item == item)
            .and_then(|i| {
                i.modes
                    .iter()
                    .find(|m| m.fmea_row == row)
                    .map(|m| (i.failure_rate, m.alpha, m.beta))
            })
            .unwrap_or((f64::NAN, f64::NAN, f64::NAN))
    }

    /// The Markdown tables: modes ranked by decreasing Cm, then items by class.
    pub fn markdown(&self) -> String {
        let mut s = format!(
            "# FMECA criticality: {}\n\nMIL-STD-1629A task 102: Cm = β·α·λp·t, t = {} h; \
             Cr = Σ Cm per item and severity class. Rates marked * are ILLUSTRATIVE (no cited source).\n\n",
            self.fmeca.system, self.fmeca.operating_time
        );
        if let Some(n) = &self.fmeca.note {
            let _ = writeln!(s, "{n}\n");
        }
        s.push_str("## Failure modes, by decreasing Cm\n\n| FMEA row | item | class | λp [1/h] | α | β | Cm |\n|---|---|---|---|---|---|---|\n");
        let mut modes: Vec<_> = self.report.modes.iter().collect();
        modes.sort_by(|a, b| b.cm.total_cmp(&a.cm).then(a.fmea_row.cmp(&b.fmea_row)));
        for m in modes {
            let (l, a, b) = self.figures(&m.item, &m.fmea_row);
            let star = if m.illustrative { "*" } else { "" };
            let _ = writeln!(
                s,
                "| {} | {} | {} | {l:e}{star} | {a} | {b} | {:.3e} |",
                m.fmea_row,
                m.item,
                CLASSES[m.severity.index()],
                m.cm
            );
        }
        s.push_str("\n## Item criticality Cr per severity class\n\n| item | I | II | III | IV |\n|---|---|---|---|---|\n");
        for it in &self.report.items {
            let cr: Vec<String> = it.cr.iter().map(|c| format!("{c:.3e}")).collect();
            let star = if it.illustrative { "*" } else { "" };
            let _ = writeln!(s, "| {}{star} | {} |", it.item, cr.join(" | "));
        }
        s
    }

    /// The mode table as CSV.
    pub fn csv(&self) -> Result<Vec<u8>> {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record([
            "fmea_row",
            "item",
            "class",
            "lambda_p_per_h",
            "alpha",
            "beta",
            "cm",
            "illustrative",
        ])?;
        for m in &self.report.modes {
            let (l, a, b) = self.figures(&m.item, &m.fmea_row);
            w.write_record([
                m.fmea_row.clone(),
                m.item.clone(),
                CLASSES[m.severity.index()].to_string(),
                l.to_string(),
                a.to_string(),
                b.to_string(),
                m.cm.to_string(),
                m.illustrative.to_string(),
            ])?;
        }
        w.into_inner()
            .map_err(|e| crate::ReportError::Invalid(e.to_string()))
    }

    /// Every output: `criticality.{md,csv,json}` and `criticality_matrix.svg`.
    pub fn files(&self) -> Result<Vec<(String, Vec<u8>)>> {
        let title = format!("Criticality matrix: {}", self.fmeca.system);
        let json = serde_json::json!({
            "system": self.fmeca.system,
            "operating_time_h": self.fmeca.operating_time,
            "modes": self.report.modes,
            "items": self.report.items,
        });
        Ok(vec![
            ("criticality.md".into(), self.markdown().into_bytes()),
            ("criticality.csv".into(), self.csv()?),
            ("criticality.json".into(), serde_json::to_vec_pretty(&json)?),
            (
                "criticality_matrix.svg".into(),
                criticality_matrix_svg(&self.report, &title)?.into_bytes(),
            ),
        ])
    }
}
