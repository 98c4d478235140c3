//! What `ftarm identify` writes: the identified robot file, the report (parameters with their
//! standard deviations, per-joint RMS torque errors on the identification and validation
//! logs, whether least squares was physically consistent and what the constraint cost) and
//! SVG plots of predicted against measured torque. The identification itself is
//! [`ftarm_ident::identify`]; this module only lays out its results.

use crate::error::{Context, Result};
use crate::plot::{Panel, Series, joint_color, time_series};
use ftarm_ident::fit::{self, Samples};
use ftarm_ident::identify::{self, Identified, Options};
use ftarm_kinematics::Robot;
use serde_json::{Value, json};

/// A named, prepared log.
#[derive(Debug, Clone)]
pub struct NamedLog {
    /// Its name in the report (the file name).
    pub name: String,
    /// Its samples.
    pub samples: Samples,
}

/// The files of one identification, and the lines for the terminal.
#[derive(Debug, Clone)]
pub struct IdentifyOutputs {
    /// Relative path and content: `robot.json`, `report.json`, `report.md`, `torque_*.svg`.
    pub files: Vec<(String, Vec<u8>)>,
    /// Headline lines.
    pub headline: Vec<String>,
}

/// Per joint RMS [N·m] and as % of the measured torque's range on the log.
fn errors(samples: &Samples, predicted: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let rms = fit::rms(samples, predicted);
    let n = samples.n;
    let pct = (0..n)
        .map(|j| {
            let (lo, hi) = (0..samples.len())
                .map(|k| samples.tau[k * n + j])
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(v), b.max(v))
                });
            let range = hi - lo;
            if range > 0.0 {
                100.0 * rms[j] / range
            } else {
                f64::NAN
            }
        })
        .collect();
    (rms, pct)
}

/// One log's errors under the least-squares and the consistent parameters, and its plot.
fn log_result(id: &Identified, log: &NamedLog, role: &str) -> Result<(Value, String)> {
    let ls = fit::predict(&id.reg, &id.base, &id.estimate.beta, &log.samples)?;
    let con = fit::predict(&id.reg, &id.base, &id.consistent.beta, &log.samples)?;
    let (ls_rms, ls_pct) = errors(&log.samples, &ls);
    let (rms, pct) = errors(&log.samples, &con);
    let v = json!({
        "log": log.name, "role": role, "samples": log.samples.len(),
        "rms_Nm": rms, "rms_percent_of_range": pct,
        "least_squares_rms_Nm": ls_rms, "least_squares_rms_percent_of_range": ls_pct,
    });
    let svg = torque_plot(&log.samples, &con, &format!("{role}: {}", log.name))?;
    Ok((v, svg))
}

/// Measured against predicted torque, one panel per joint.
fn torque_plot(samples: &Samples, predicted: &[f64], title: &str) -> Result<String> {
    let n = samples.n;
    // At most ~2000 points per curve: an SVG of every sample of a long log is megabytes.
    let step = (samples.len() / 2000).max(1);
    let panels: Vec<Panel> = (0..n)
        .map(|j| {
            let pts = |v: &[f64]| {
                (0..samples.len())
                    .step_by(step)
                    .map(|k| (samples.time[k], v[k * n + j]))
                    .collect::<Vec<_>>()
            };
            Panel {
                title: format!("joint {}", j + 1),
                y_label: "torque [N·m]".to_owned(),
                series: vec![
                    Series::solid("measured", pts(&samples.tau), joint_color(j)),
                    Series::dashed("predicted", pts(predicted), crate::plot::joint_color(j + 3)),
                ],
                ..Panel::default()
            }
        })
        .collect();
    time_series(title, "time [s]", &panels)
}

/// The parameter table: each base parameter's composition, least-squares value, σ and
/// consistent value.
fn parameter_table(id: &Identified) -> Vec<Value> {
    let names = id.reg.names();
    (0..id.base.rank())
        .map(|k| {
            json!({
                "base_parameter": id.base.describe(k, names),
                "least_squares": id.estimate.beta[k],
                "std": id.estimate.std[k],
                "consistent": id.consistent.beta[k],
            })
        })
        .collect()
}

/// Identifies `robot` from `fit_logs`, checks on `validate`, and lays out every output file.
/// The identified robot file is loaded back before anything is returned.
pub fn identify_outputs(
    robot: &Robot,
    fit_logs: &[NamedLog],
    validate: &[NamedLog],
    opts: &Options,
) -> Result<IdentifyOutputs> {
    let all: Vec<Samples> = fit_logs.iter().map(|l| l.samples.clone()).collect();
    let id = identify::identify(robot, &identify::concat(&all), opts)?;
    let note = format!(
        "Identified by ftarm identify from {} ({} base parameters; physically consistent fit, \
         Wensing et al. 2017). Joint offsets and friction of joints without an actuator are in \
         report.json only.",
        fit_logs
            .iter()
            .map(|l| l.name.as_str())
            .collect::<Vec<_>>()
            .join(", "),
        id.base.rank()
    );
    let file = identify::identified_robot(robot, &id.reg, &id.consistent.pi, &note)?;
    let text = serde_json::to_string_pretty(&file)?;
    Robot::from_json_str(&text).context("the identified robot file does not load back")?;
    let mut files = vec![("robot.json".to_owned(), text.into_bytes())];
    let mut logs = Vec::new();
    for (role, set) in [("identification", fit_logs), ("validation", validate)] {
        for (i, log) in set.iter().enumerate() {
            let (v, svg) = log_result(&id, log, role)?;
            files.push((format!("torque_{role}_{}.svg", i + 1), svg.into_bytes()));
            logs.push(v);
        }
    }
    let report = report_json(&id, &logs);
    let headline = headline(&id, &logs);
    files.push((
        "report.md".to_owned(),
        report_md(&report, &headline).into_bytes(),
    ));
    files.push((
        "report.json".to_owned(),
        serde_json::to_vec_pretty(&report)?,
    ));
    Ok(IdentifyOutputs { files, headline })
}

fn report_json(id: &Identified, logs: &[Value]) -> Value {
    let names = id.reg.names();
    let pi: Vec<Value> = names
        .iter()
        .zip(id.consistent.pi.iter())
        .map(|(n, v)| json!({"parameter": n, "value": v}))
        .collect();
    json!({
        "base_parameters": id.base.rank(),
        "standard_parameters": names.len(),
        "condition_number": id.estimate.condition,
        "weighting_sigma_Nm": id.estimate.sigma,
        "least_squares_consistent": id.ls_distance < CONSISTENT_DISTANCE,
        "least_squares_distance_to_consistent_std": id.ls_distance,
        "consistent_link_margins": id.consistent.margins,
        "consistent_newton_steps": id.consistent.newton_steps,
        "parameters": parameter_table(id),
        "consistent_standard_parameters": pi,
        "logs": logs,
        "drive_gains": "not identified: needs a known payload (docs/identification.md)",
    })
}

/// β̂ closer than this to the consistent set, in its σ, counts as consistent (the barrier
/// solver's accuracy is far below it).
pub const CONSISTENT_DISTANCE: f64 = 1e-3;

fn headline(id: &Identified, logs: &[Value]) -> Vec<String> {
    let mut h = vec![
        format!(
            "{} base parameters, condition number {:.3e}",
            id.base.rank(),
            id.estimate.condition
        ),
        if id.ls_distance < CONSISTENT_DISTANCE {
            "least squares was physically consistent".to_owned()
        } else {
            format!(
                "least squares was not physically consistent ({:.3} σ from the nearest \
                 consistent parameters): the robot file holds the constrained fit",
                id.ls_distance
            )
        },
    ];
    for l in logs {
        let f = |k: &str| {
            l[k].as_array()
                .map(|a| {
                    a.iter()
                        .map(|v| format!("{:.3}", v.as_f64().unwrap_or(f64::NAN)))
                })
                .into_iter()
                .flatten()
                .collect::<Vec<_>>()
                .join(" ")
        };
        h.push(format!(
            "{} {}: RMS [N·m] consistent {} | least squares {}",
            l["role"].as_str().unwrap_or(""),
            l["log"].as_str().unwrap_or(""),
            f("rms_Nm"),
            f("least_squares_rms_Nm")
        ));
    }
    h
}

fn report_md(report: &Value, headline: &[String]) -> String {
    let mut s = String::from("# Identification report\n\n");
    for l in headline {
        s.push_str(&format!("- {l}\n"));
    }
    s.push_str("\n| base parameter | least squares | σ | consistent |\n|---|---|---|---|\n");
    for p in report["parameters"].as_array().into_iter().flatten() {
        s.push_str(&format!(
            "| {} | {:.6e} | {:.3e} | {:.6e} |\n",
            p["base_parameter"].as_str().unwrap_or(""),
            p["least_squares"].as_f64().unwrap_or(f64::NAN),
            p["std"].as_f64().unwrap_or(f64::NAN),
            p["consistent"].as_f64().unwrap_or(f64::NAN)
        ));
    }
    for l in report["logs"].as_array().into_iter().flatten() {
        s.push_str(&log_table(l));
    }
    s.push_str(
        "\nPlots: torque_*.svg. Drive gains are not identified: they need a known payload.\n",
    );
    s
}

/// One log's per-joint errors as a Markdown table.
fn log_table(l: &Value) -> String {
    let col = |k: &str| -> Vec<f64> {
        l[k].as_array()
            .into_iter()
            .flatten()
            .map(|v| v.as_f64().unwrap_or(f64::NAN))
            .collect()
    };
    let (rms, pct, ls) = (
        col("rms_Nm"),
        col("rms_percent_of_range"),
        col("least_squares_rms_Nm"),
    );
    let mut s = format!(
        "\n{} log {} ({} samples)\n\n| joint | RMS [N·m] | % of range | least squares RMS [N·m] |\n|---|---|---|---|\n",
        l["role"].as_str().unwrap_or(""),
        l["log"].as_str().unwrap_or(""),
        l["samples"]
    );
    for j in 0..rms.len() {
        s.push_str(&format!(
            "| {} | {:.4} | {:.2} | {:.4} |\n",
            j + 1,
            rms[j],
            pct.get(j).copied().unwrap_or(f64::NAN),
            ls.get(j).copied().unwrap_or(f64::NAN)
        ));
    }
    s
}
