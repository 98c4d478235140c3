//! Scenario `fmea` (§2, Table 1): rank each FMEA file with the fmea crate, export it in its three
//! formats, and chart the RPNs against the critical threshold.

use crate::RunOptions;
use crate::error::{Context, Result};
use crate::output::Outputs;
use crate::plot::{self, Bar, Mark};
use crate::spec::Scenario;
use ftarm_fmea::{Analysis, Format, Report, ReportOptions};
use plotters::style::RGBColor;
use serde_json::json;
use std::path::Path;

/// Colour of a subsystem path in the RPN chart.
fn subsystem_color(path: &str) -> RGBColor {
    match path.split('/').next_back().unwrap_or("") {
        "controller" => plot::COLORS[0],
        "mechanical" => plot::COLORS[2],
        "actuators" => plot::COLORS[1],
        "sensors" => plot::COLORS[4],
        _ => plot::COLORS[7],
    }
}

/// Loads and ranks an FMEA file; the robot's joint count bounds the fault links.
pub fn load_report(path: &Path, dof: usize) -> Result<(Analysis, Report)> {
    let analysis =
        Analysis::from_path(path).with_context(|| format!("FMEA file {}", path.display()))?;
    analysis
        .check_fault_joints(dof)
        .with_context(|| format!("FMEA file {}", path.display()))?;
    let report = analysis
        .report(&ReportOptions::default())
        .with_context(|| format!("FMEA file {}", path.display()))?;
    Ok((analysis, report))
}

/// The file stem used to name outputs (`actuators` for `fixtures/fmea/actuators.json`).
pub fn stem(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "fmea".into())
}

/// The RPN chart of a report.
pub fn rpn_chart(report: &Report, title: &str) -> Result<String> {
    let bars: Vec<Bar> = report
        .rows
        .iter()
        .map(|r| Bar {
            label: format!(
                "{}{} — O·S·D = {}·{}·{} = {}{}",
                r.row.id,
                if r.row.assumed { " (assumed)" } else { "" },
                r.row.occurrence,
                r.row.severity,
                r.row.detection,
                r.rpn,
                if r.critical { " — CRITICAL" } else { "" }
            ),
            value: r.rpn as f64,
            color: subsystem_color(&r.row.subsystem),
        })
        .collect();
    let mut legend: Vec<(String, RGBColor)> = Vec::new();
    for r in &report.rows {
        let s = r.row.subsystem.clone();
        if !legend.iter().any(|(l, _)| *l == s) {
            legend.push((s.clone(), subsystem_color(&s)));
        }
    }
    plot::bars(
        title,
        "Risk Priority Number RPN = O·S·D [1]",
        &bars,
        Some(Mark::new(
            format!(
                "critical threshold {} (RPN above it is critical)",
                report.threshold
            ),
            report.threshold as f64,
            RGBColor(200, 0, 0),
        )),
        &legend,
    )
}

/// Runs the scenario.
pub fn run(scn: &Scenario, ro: &RunOptions) -> Result<Outputs> {
    let mut out = Outputs::new(&scn.file.name, scn.file.kind.as_str(), ro.render);
    let mut files = Vec::new();
    for path in &scn.fmea_paths {
        let (analysis, report) = load_report(path, scn.robot.dof())?;
        let stem = stem(path);
        out.text(&format!("{stem}.md"), || report.render(Format::Markdown));
        out.text(&format!("{stem}.csv"), || report.render(Format::Csv));
        out.text(&format!("{stem}.json"), || report.render(Format::Json));
        let title = format!(
            "FMEA {} — {} rows ranked by RPN (scale {})",
            stem,
            report.rows.len(),
            report.scale.label()
        );
        out.svg(
            &format!("{stem}_rpn.svg"),
            &format!("FMEA `{stem}`: RPN per failure mode, ranked, with the critical threshold"),
            || rpn_chart(&report, &title),
        )?;
        out.say(format!(
            "{stem}: {} rows, threshold {}, critical: {}",
            report.rows.len(),
            report.threshold,
            report
                .critical_rows()
                .map(|r| format!("{} ({})", r.row.id, r.rpn))
                .collect::<Vec<_>>()
                .join(", ")
        ));
        let rpn: serde_json::Map<String, serde_json::Value> = report
            .rows
            .iter()
            .map(|r| (r.row.id.clone(), json!(r.rpn)))
            .collect();
        files.push(json!({
            "file": stem,
            "system": report.system,
            "scale": report.scale.label(),
            "rows": report.rows.len(),
            "assumed_rows": analysis.rows.iter().filter(|r| r.assumed).count(),
            "linked_rows": analysis.linked_rows().count(),
            "critical_threshold": report.threshold,
            "critical": report.critical_rows().map(|r| r.row.id.clone()).collect::<Vec<_>>(),
            "ranking": report.rows.iter().map(|r| r.row.id.clone()).collect::<Vec<_>>(),
            "rpn": rpn,
        }));
    }
    out.summary.put("analyses", files, "1");
    Ok(out)
}
