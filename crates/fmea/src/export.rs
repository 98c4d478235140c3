//! Writing a [`Report`] as Markdown, CSV or JSON.
//!
//! - **Markdown**: a header (system, scale, threshold, ranking rule), the ranked table, the
//!   per-subsystem summary and the S × O criticality matrix — for a design review.
//! - **CSV**: `# key: value` header comments (system, scale, critical threshold) and the ranked
//!   table with `rank`, `rpn`, `critical` (and `action_priority` on 1–10) beside the row's
//!   fields — for a spreadsheet. It loads back with [`Analysis::from_csv_str`](crate::Analysis::from_csv_str).
//! - **JSON**: one object with the analysis's fields, the ranked rows (with `rank`, `rpn`,
//!   `critical`, `action_priority`), `summaries` and `criticality_matrix` — for programs. It
//!   loads back with [`Analysis::from_json_str`](crate::Analysis::from_json_str): the
//!   output-only keys are recomputed, `rpn` is checked.
//!
//! Joints in fault links are numbered from 1 in every format.

use crate::rank::{Report, ThresholdSource};
use crate::scale::Scale;
use serde::Serialize;
use std::fmt::Write as _;

/// An output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Format {
    /// GitHub-flavoured Markdown tables.
    Markdown,
    /// Comma-separated values with `#` header comments.
    Csv,
    /// One JSON object.
    Json,
}

impl Report {
    /// The report in `format`.
    pub fn render(&self, format: Format) -> String {
        match format {
            Format::Markdown => self.to_markdown(),
            Format::Csv => self.to_csv(),
            Format::Json => self.to_json_string(),
        }
    }

    /// The report as one JSON value (layout in the [module docs](self)).
    pub fn to_json(&self) -> serde_json::Value {
        #[derive(Serialize)]
        struct Out<'a> {
            system: &'a str,
            scale: Scale,
            critical_threshold: u32,
            threshold_source: ThresholdSource,
            rows: &'a [crate::rank::RankedRow],
            summaries: &'a [crate::summary::SubsystemSummary],
            criticality_matrix: &'a crate::summary::CriticalityMatrix,
        }
        serde_json::to_value(Out {
            system: &self.system,
            scale: self.scale,
            critical_threshold: self.threshold,
            threshold_source: self.threshold_source,
            rows: &self.rows,
            summaries: &self.summaries,
            criticality_matrix: &self.matrix,
        })
        .expect("a report always serializes: string keys, finite numbers")
    }

    /// The report as compact JSON text (one line).
    pub fn to_json_string(&self) -> String {
        self.to_json().to_string()
    }

    /// The ranked table as CSV (layout in the [module docs](self)).
    pub fn to_csv(&self) -> String {
        let mut out = String::new();
        let one_line = |s: &str| s.replace(['\r', '\n'], " ");
        let _ = writeln!(out, "# system: {}", one_line(&self.system));
        let _ = writeln!(out, "# scale: {}", self.scale.label());
        let _ = writeln!(out, "# critical_threshold: {}", self.threshold);
        let with_ap = self.scale == Scale::OneToTen;
        let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
        let mut header = vec![
            "rank",
            "id",
            "subsystem",
            "component",
            "function",
            "characteristics",
            "failure_mode",
            "causes",
            "local_effect",
            "global_effect",
            "occurrence",
            "severity",
            "detection",
            "rpn",
            "critical",
        ];
        if with_ap {
            header.push("action_priority");
        }
        header.extend(["assumed", "fault"]);
        w.write_record(&header)
            .expect("writing to memory cannot fail");
        for r in &self.rows {
            let row = &r.row;
            let mut rec = vec![
                r.rank.to_string(),
                row.id.clone(),
                row.subsystem.clone(),
                row.component.clone(),
                row.function.clone(),
                row.characteristics.clone(),
                row.failure_mode.clone(),
                row.causes.clone(),
                row.local_effect.clone(),
                row.global_effect.clone(),
                row.occurrence.to_string(),
                row.severity.to_string(),
                row.detection.to_string(),
                r.rpn.to_string(),
                r.critical.to_string(),
            ];
            if with_ap {
                rec.push(r.action_priority.map(|a| a.to_string()).unwrap_or_default());
            }
            rec.push(row.assumed.to_string());
            rec.push(
                row.fault
                    .map(|f| serde_json::to_string(&f).expect("fault links serialize"))
                    .unwrap_or_default(),
            );
            w.write_record(&rec).expect("writing to memory cannot fail");
        }
        let bytes = w.into_inner().expect("flushing memory cannot fail");
        out.push_str(&String::from_utf8(bytes).expect("CSV of UTF-8 strings is UTF-8"));
        out
    }

    /// The report as Markdown (layout in the [module docs](self)).
    pub fn to_markdown(&self) -> String {
        let mut o = String::new();
        let with_ap = self.scale == Scale::OneToTen;
        self.markdown_preamble(&mut o, with_ap);
        self.markdown_ranked(&mut o, with_ap);
        self.markdown_summaries(&mut o, with_ap);
        self.markdown_matrix(&mut o);
        o
    }

    /// The title and the bullet list of how to read the report.
    fn markdown_preamble(&self, o: &mut String, with_ap: bool) {
        let _ = writeln!(o, "# FMEA — {}\n", cell(&self.system));
        let _ = writeln!(
            o,
            "- Scale {}: {}.",
            self.scale.label().replace('-', "–"),
            self.scale.legend()
        );
        let source = match self.threshold_source {
            ThresholdSource::Override => "given on the command line".to_string(),
            ThresholdSource::Analysis => "set by the analysis".to_string(),
            ThresholdSource::Default => format!(
                "default: (max/2)³, the RPN of mid-scale indices on the {} scale",
                self.scale.label().replace('-', "–")
            ),
        };
        let _ = writeln!(
            o,
            "- RPN = O·S·D; a row is critical when RPN > {} ({source}).",
            self.threshold
        );
        let _ = writeln!(
            o,
            "- Ranked by decreasing RPN; ties by higher S, then higher O, then file order."
        );
        if with_ap {
            let _ = writeln!(
                o,
                "- AP: Action Priority, AIAG & VDA FMEA Handbook (2019), DFMEA/PFMEA table."
            );
        }
        let critical = self.critical_rows().count();
        let assumed = self.rows.iter().filter(|r| r.row.assumed).count();
        let _ = writeln!(
            o,
            "- {} rows, {critical} critical, {assumed} assumed (not in the paper).\n",
            self.rows.len()
        );
    }

    /// The ranked failure modes.
    fn markdown_ranked(&self, o: &mut String, with_ap: bool) {
        o.push_str("## Ranked failure modes\n\n");
        let mut head = vec![
            "Rank",
            "ID",
            "Subsystem",
            "Component",
            "Function",
            "Characteristics",
            "Failure mode",
            "Causes",
            "Local effect",
            "Global effect",
            "O",
            "S",
            "D",
            "RPN",
            "Critical",
        ];
        if with_ap {
            head.push("AP");
        }
        head.extend(["Assumed", "Fault link"]);
        table_head(o, &head);
        for r in &self.rows {
            let row = &r.row;
            let mut cells = vec![
                r.rank.to_string(),
                cell(&row.id),
                cell(&row.subsystem),
                cell(&row.component),
                cell(&row.function),
                cell(&row.characteristics),
                cell(&row.failure_mode),
                cell(&row.causes),
                cell(&row.local_effect),
                cell(&row.global_effect),
                row.occurrence.to_string(),
                row.severity.to_string(),
                row.detection.to_string(),
                if r.critical {
                    format!("**{}**", r.rpn)
                } else {
                    r.rpn.to_string()
                },
                if r.critical { "yes" } else { "" }.to_string(),
            ];
            if with_ap {
                cells.push(r.action_priority.map(|a| a.to_string()).unwrap_or_default());
            }
            cells.push(if row.assumed { "yes" } else { "" }.to_string());
            cells.push(row.fault.map(|f| cell(&f.to_string())).unwrap_or_default());
            table_row(o, &cells);
        }
    }

    /// The summary by subsystem.
    fn markdown_summaries(&self, o: &mut String, with_ap: bool) {
        o.push_str("\n## Summary by subsystem\n\n");
        let mut head = vec![
            "Subsystem",
            "Rows",
            "Critical",
            "Assumed",
            "Linked",
            "Max RPN",
            "Mean RPN",
            "Top row",
        ];
        if with_ap {
            head.push("AP H/M/L");
        }
        table_head(o, &head);
        for s in &self.summaries {
            let mut cells = vec![
                format!("{}{}", "&nbsp;&nbsp;".repeat(s.depth), cell(&s.path)),
                s.rows.to_string(),
                s.critical.to_string(),
                s.assumed.to_string(),
                s.linked.to_string(),
                s.max_rpn.to_string(),
                format!("{:.1}", s.mean_rpn),
                cell(&s.top_id),
            ];
            if let Some(ap) = s.action_priority {
                cells.push(format!("{}/{}/{}", ap.high, ap.medium, ap.low));
            }
            table_row(o, &cells);
        }
    }

    /// The criticality matrix, severity by occurrence.
    fn markdown_matrix(&self, o: &mut String) {
        o.push_str("\n## Criticality matrix (severity × occurrence)\n\n");
        o.push_str("Each cell lists the failure modes rated S (row) and O (column).\n\n");
        let n = self.scale.max();
        let mut head = vec!["S \\ O".to_string()];
        head.extend((1..=n).map(|o| o.to_string()));
        table_head(o, &head.iter().map(String::as_str).collect::<Vec<_>>());
        for s in (1..=n).rev() {
            let mut cells = vec![s.to_string()];
            for oc in 1..=n {
                let ids = self.matrix.ids(s, oc);
                cells.push(if ids.is_empty() {
                    String::new()
                } else {
                    format!("{} ({})", ids.len(), cell(&ids.join(", ")))
                });
            }
            table_row(o, &cells);
        }
    }
}

/// Escapes text for a Markdown table cell.
fn cell(text: &str) -> String {
    text.replace('\\', "\\\\")
        .replace('|', "\\|")
        .replace(['\r', '\n'], " ")
}

fn table_head(o: &mut String, head: &[&str]) {
    let _ = writeln!(o, "| {} |", head.join(" | "));
    let _ = writeln!(o, "|{}", head.iter().map(|_| "---|").collect::<String>());
}

fn table_row(o: &mut String, cells: &[String]) {
    let _ = writeln!(o, "| {} |", cells.join(" | "));
}
