//! What a scenario produces — a JSON summary of the figures that matter (each with its unit),
//! CSV time series and SVG plots — held in memory until the run has succeeded, then written
//! whole or not at all.

use crate::error::{Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::Serialize;
use serde_json::{Map, Value};

/// The summary of one scenario: named figures, each with its unit in `units`.
#[derive(Debug, Clone, Default)]
pub struct Summary {
    figures: Map<String, Value>,
    units: Map<String, Value>,
}

impl Summary {
    /// Records `key = value` with its `unit` (`"deg"`, `"s"`, `"m"`, `"1"` for counts and
    /// ratios, `""` for text).
    pub fn put(&mut self, key: &str, value: impl Serialize, unit: &str) {
        let v = serde_json::to_value(value).unwrap_or(Value::Null);
        self.figures.insert(key.to_string(), v);
        if !unit.is_empty() {
            self.units
                .insert(key.to_string(), Value::String(unit.to_string()));
        }
    }

    /// The summary as one JSON object: `{"scenario", "kind", figures…, "units": {…}}`.
    pub fn to_json(&self, name: &str, kind: &str) -> Value {
        let mut m = Map::new();
        m.insert("scenario".into(), Value::String(name.into()));
        m.insert("kind".into(), Value::String(kind.into()));
        for (k, v) in &self.figures {
            m.insert(k.clone(), v.clone());
        }
        m.insert("units".into(), Value::Object(self.units.clone()));
        Value::Object(m)
    }
}

/// A numeric table, one header per column, written as CSV; text columns (a phase, a list of
/// active faults) follow the numeric ones. Every CSV the scenarios write goes through here, so
/// quoting is the `csv` crate's and numbers print one way (Rust's shortest round-trip form).
#[derive(Debug, Clone, Default)]
pub struct Table {
    /// Column names, with units in brackets: `t [s]`, `theta1 [deg]`.
    pub header: Vec<String>,
    /// Rows, each as long as `header`.
    pub rows: Vec<Vec<f64>>,
    /// Text columns after the numeric ones: name and one cell per row.
    pub text: Vec<(String, Vec<String>)>,
}

impl Table {
    /// An empty table with these columns.
    pub fn new(header: Vec<String>) -> Self {
        Self {
            header,
            ..Self::default()
        }
    }

    /// Appends a text column, one cell per row pushed so far. Panics when the cell count
    /// differs from the row count (a bug here, not data).
    #[track_caller]
    pub fn push_text_column(&mut self, name: &str, cells: Vec<String>) {
        assert_eq!(cells.len(), self.rows.len(), "text column length");
        self.text.push((name.to_string(), cells));
    }

    /// Appends one row. Panics when its length differs from the header's (a bug here, not data).
    #[track_caller]
    pub fn push(&mut self, row: Vec<f64>) {
        assert_eq!(row.len(), self.header.len(), "row length");
        self.rows.push(row);
    }

    /// The table as CSV text.
    pub fn to_csv(&self) -> Result<Vec<u8>> {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(self.header.iter().chain(self.text.iter().map(|(h, _)| h)))?;
        for (k, r) in self.rows.iter().enumerate() {
            let numbers = r.iter().map(|x| format!("{x}"));
            w.write_record(numbers.chain(self.text.iter().map(|(_, c)| c[k].clone())))?;
        }
        w.into_inner()
            .map_err(|e| crate::error::ReportError::Io(e.into_error()))
            .context("finishing CSV")
    }
}

/// Everything one scenario writes.
#[derive(Debug, Clone)]
pub struct Outputs {
    /// Scenario name.
    pub name: String,
    /// Scenario kind (as in files).
    pub kind: String,
    /// The figures.
    pub summary: Summary,
    /// Files other than `summary.json`: relative path and content.
    pub files: Vec<(String, Vec<u8>)>,
    /// Plots, in the order the report shows them: relative path and caption.
    pub plots: Vec<(String, String)>,
    /// A few lines for the terminal: the headline figures.
    pub headline: Vec<String>,
    /// Whether plots and CSVs are rendered (off for a figures-only run).
    pub render: bool,
}

impl Outputs {
    /// Empty outputs for a scenario; `render` off skips the plots and CSVs.
    pub fn new(name: &str, kind: &str, render: bool) -> Self {
        Self {
            name: name.to_string(),
            kind: kind.to_string(),
            summary: Summary::default(),
            files: Vec::new(),
            plots: Vec::new(),
            headline: Vec::new(),
            render,
        }
    }

    /// Adds a headline line for the terminal.
    pub fn say(&mut self, line: impl Into<String>) {
        self.headline.push(line.into());
    }

    /// Adds a CSV table built by `table` (not called when not rendering).
    pub fn csv(&mut self, file: &str, table: impl FnOnce() -> Table) -> Result<()> {
        if self.render {
            self.files.push((file.to_string(), table().to_csv()?));
        }
        Ok(())
    }

    /// Adds a text file built by `text` (not called when not rendering).
    pub fn text(&mut self, file: &str, text: impl FnOnce() -> String) {
        if self.render {
            self.files.push((file.to_string(), text().into_bytes()));
        }
    }

    /// Adds an SVG plot drawn by `svg`, with its caption (not drawn when not rendering).
    pub fn svg(
        &mut self,
        file: &str,
        caption: &str,
        svg: impl FnOnce() -> Result<String>,
    ) -> Result<()> {
        if self.render {
            self.files.push((file.to_string(), svg()?.into_bytes()));
        }
        self.plots.push((file.to_string(), caption.to_string()));
        Ok(())
    }

    /// The summary as JSON.
    pub fn summary_json(&self) -> Value {
        self.summary.to_json(&self.name, &self.kind)
    }

    /// Every file, `summary.json` first, with `prefix/` before each path.
    pub fn all_files(&self, prefix: &str) -> Result<Vec<(String, Vec<u8>)>> {
        let join = |f: &str| {
            if prefix.is_empty() {
                f.to_string()
            } else {
                format!("{prefix}/{f}")
            }
        };
        let mut v = vec![(
            join("summary.json"),
            serde_json::to_vec_pretty(&self.summary_json())?,
        )];
        v.extend(self.files.iter().map(|(f, b)| (join(f), b.clone())));
        Ok(v)
    }
}

/// A progress bar on stderr (hidden with `quiet`, or when stderr is not a terminal).
pub fn progress(len: u64, message: &str, quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    if let Ok(style) =
        ProgressStyle::with_template("{msg:>18} [{bar:32}] {pos}/{len} {elapsed_precise}")
    {
        pb.set_style(style.progress_chars("=> "));
    }
    pb.set_message(message.to_string());
    pb
}

/// Rounds for summaries (keeps JSON readable; the CSVs keep full precision).
pub fn round(x: f64, digits: i32) -> f64 {
    let s = 10f64.powi(digits);
    (x * s).round() / s
}

/// `x` with `digits` decimals, never "-0.0": a value that rounds to zero prints as zero, so
/// round-off noise of either sign gives the same text.
pub fn fixed(x: f64, digits: usize) -> String {
    let r = round(x, digits as i32) + 0.0; // −0.0 + 0.0 = +0.0
    format!("{r:.digits$}")
}

/// [`round`] over a slice.
pub fn round_all(v: &[f64], digits: i32) -> Vec<f64> {
    v.iter().map(|x| round(*x, digits)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_table_is_quoted_by_the_csv_crate_and_reads_back() {
        let mut t = Table::new(vec!["t [s]".into(), "x1 [m]".into()]);
        t.push(vec![0.0, 1e-7]);
        t.push(vec![0.5, f64::NAN]);
        t.push_text_column("faults", vec![String::new(), "a, \"b\"; c".into()]);
        let text = String::from_utf8(t.to_csv().unwrap()).unwrap();
        let mut r = csv::Reader::from_reader(text.as_bytes());
        assert_eq!(r.headers().unwrap(), vec!["t [s]", "x1 [m]", "faults"]);
        let rows: Vec<csv::StringRecord> = r.records().map(Result::unwrap).collect();
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0][1].parse::<f64>().unwrap(), 1e-7);
        assert_eq!(&rows[0][2], "");
        assert!(rows[1][1].parse::<f64>().unwrap().is_nan());
        assert_eq!(&rows[1][2], "a, \"b\"; c");
    }

    #[test]
    fn round_off_noise_prints_the_same_whatever_its_sign() {
        // ±1e-17 both print as 0.0; real values keep their sign.
        assert_eq!(fixed(-1e-17, 1), "0.0");
        assert_eq!(fixed(1e-17, 1), "0.0");
        assert_eq!(fixed(-0.04, 1), "0.0");
        assert_eq!(fixed(-0.06, 1), "-0.1");
        assert_eq!(fixed(18.37, 1), "18.4");
    }
}
