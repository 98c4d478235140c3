//! `cargo xtask fmea-check FILE --out DIR`: the detection index D of each FMEA row backed by
//! simulation.
//!
//! Every row whose failure mode names a fault model (its [`FaultLink`]) is simulated in seeded
//! runs of the task — the closed-loop move from the zero posture θ0 = 0 to the operating point
//! θe and the hold — with the fault striking at a random time, and watched by the fdi crate's
//! detection stage. θe is `--operating-point-deg`, or else the middle of each joint's limits
//! (on the paper's arm too; its θe is `--operating-point-deg 60,-4,45,-31,0`, see
//! [`crate::paper`]). A run counts as a
//! detection when an alarm comes within the window after the onset with no false alarm
//! before it; it counts as isolated when the diagnosis names the row's joint and component.
//! The measured rate gives an implied D on the analysis's scale (bands below), set beside the
//! stated D; rows whose stated D is clearly better than measured are flagged.
//!
//! The bands and verdicts are the fmea crate's ([`ftarm_fmea::detectability`]): on the 1–4
//! scale rate ≥ 95 % → 1, ≥ 80 % → 2, ≥ 50 % → 3, below → 4; on 1–10 D = 1 + ⌈9·(1 − rate)⌉. A
//! row is flagged *optimistic* when the implied D exceeds the stated one by 2 or more, or when a
//! stated D ≤ 2 meets a rate below 50 %; *pessimistic* when it is 2 or more below.

use crate::error::{Context, ReportError, Result, bail};
use crate::faults::to_dynamics;
use crate::output::{Table, progress, round};
use crate::plot::{self, Bar, Mark};
use crate::scenarios::fmea::{load_report, stem};
use ftarm_control::Arm;
use ftarm_fdi::{Component, DetectionOptions, NoiseOptions, detection_scenario};
use ftarm_fmea::{FaultLink, RankedRow, Scale};
use plotters::style::RGBColor;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;
use std::path::Path;

/// Tunables of the check.
#[derive(Debug, Clone)]
pub struct CheckOptions {
    /// Seeded runs per row.
    pub runs: usize,
    /// Seed of the first run.
    pub seed: u64,
    /// Onsets are drawn uniformly in this range [s] (default 0.2–2.0 s: during the move and
    /// the hold).
    pub onset_s: [f64; 2],
    /// An alarm later than this after the onset is a missed detection [s] (default 0.5 s).
    pub window_s: f64,
    /// Gaussian encoder noise [rad] on top of the quantisation (default 0).
    pub noise_std_rad: f64,
    /// The task's operating point θe [rad]; `None` (default): the arm's default
    /// ([`ftarm_fdi::campaign_sim::default_operating_point`]).
    pub operating_point: Option<Vec<f64>>,
}

impl Default for CheckOptions {
    fn default() -> Self {
        Self {
            runs: 8,
            seed: 1,
            onset_s: [0.2, 2.0],
            window_s: 0.5,
            noise_std_rad: 0.0,
            operating_point: None,
        }
    }
}

/// One simulated run of one row.
#[derive(Debug, Clone, Serialize)]
pub struct RunOutcome {
    /// Row id.
    pub row: String,
    /// Run number within the row.
    pub run: usize,
    /// Fault onset [s].
    pub onset_s: f64,
    /// Alarm within the window and no false alarm before it.
    pub detected: bool,
    /// Alarm time − onset [s].
    pub delay_s: Option<f64>,
    /// The diagnosis names the row's joint and component.
    pub isolated: bool,
    /// Alarms before the onset.
    pub false_alarms: usize,
    /// Why the run failed, if it did.
    pub error: Option<String>,
}

/// The measured detectability of one row.
#[derive(Debug, Clone, Serialize)]
pub struct RowCheck {
    /// Rank in the FMEA (1 = most critical).
    pub rank: usize,
    /// Row id.
    pub id: String,
    /// Component.
    pub component: String,
    /// Failure mode.
    pub failure_mode: String,
    /// The fault model simulated (joints from 1).
    pub fault: String,
    /// O, S, D and RPN as stated.
    pub occurrence: u8,
    /// Severity.
    pub severity: u8,
    /// Stated detection index.
    pub detection: u8,
    /// O·S·D.
    pub rpn: u32,
    /// Runs simulated (0 when the link cannot be simulated).
    pub runs: usize,
    /// Fraction of runs detected [1].
    pub detection_rate: Option<f64>,
    /// Median detection delay [s].
    pub median_delay_s: Option<f64>,
    /// Largest detection delay [s].
    pub max_delay_s: Option<f64>,
    /// Fraction of detected runs correctly isolated [1].
    pub isolation_rate: Option<f64>,
    /// False alarms over all runs.
    pub false_alarms: usize,
    /// D implied by the detection rate.
    pub implied_detection: Option<u8>,
    /// `consistent`, `optimistic`, `pessimistic`, or `not simulated: …`.
    pub verdict: String,
}

/// D implied by a detection rate on `scale`: the fmea crate's bands
/// ([`ftarm_fmea::detectability`]).
pub use ftarm_fmea::detectability::implied_detection as implied_d;
/// The verdict on a stated D against the measured rate ([`ftarm_fmea::detectability`]).
pub use ftarm_fmea::detectability::verdict;

fn simulate_run(
    arm: &Arm,
    link: &FaultLink,
    row: &str,
    run: usize,
    onset: f64,
    opts: &CheckOptions,
) -> RunOutcome {
    let attempt = || -> Result<RunOutcome> {
        let fault = to_dynamics(link, onset)?;
        let noise = NoiseOptions {
            quantise: true,
            gaussian_std_rad: opts.noise_std_rad,
        };
        let q_e = match &opts.operating_point {
            Some(q) => q.clone(),
            None => ftarm_fdi::campaign_sim::default_operating_point(arm),
        };
        // The task: from the zero posture to θe, the fault at its onset, watched until the
        // end of the window.
        let mut o = DetectionOptions::new(
            vec![0.0; arm.dof()],
            ftarm_control::scenario::Target::Joints(q_e),
            fault,
            onset + opts.window_s,
        );
        o.noise = noise;
        o.noise_seed = opts.seed.wrapping_add(run as u64);
        let r = detection_scenario(arm, &o)?.report;
        let delay = r.detection_delay.filter(|d| *d <= opts.window_s);
        let detected = delay.is_some() && r.false_alarms == 0;
        let want = if link.is_sensor_fault() {
            Component::Sensor
        } else {
            Component::Actuator
        };
        let isolated = detected
            && r.isolated_joint == Some(link.joint() + 1)
            && r.isolated_component == Some(want);
        Ok(RunOutcome {
            row: row.to_string(),
            run,
            onset_s: onset,
            detected,
            delay_s: delay,
            isolated,
            false_alarms: r.false_alarms,
            error: None,
        })
    };
    attempt().unwrap_or_else(|e| RunOutcome {
        row: row.to_string(),
        run,
        onset_s: onset,
        detected: false,
        delay_s: None,
        isolated: false,
        false_alarms: 0,
        error: Some(e.line()),
    })
}

fn row_check(
    r: &RankedRow,
    runs: &[RunOutcome],
    scale: Scale,
    not_simulated: Option<String>,
) -> RowCheck {
    let base = |verdict: String| RowCheck {
        rank: r.rank,
        id: r.row.id.clone(),
        component: r.row.component.clone(),
        failure_mode: r.row.failure_mode.clone(),
        fault: r.row.fault.map(|f| f.to_string()).unwrap_or_default(),
        occurrence: r.row.occurrence,
        severity: r.row.severity,
        detection: r.row.detection,
        rpn: r.rpn,
        runs: 0,
        detection_rate: None,
        median_delay_s: None,
        max_delay_s: None,
        isolation_rate: None,
        false_alarms: 0,
        implied_detection: None,
        verdict,
    };
    if let Some(reason) = not_simulated {
        return base(format!("not simulated: {reason}"));
    }
    let ok: Vec<&RunOutcome> = runs.iter().filter(|o| o.error.is_none()).collect();
    if ok.is_empty() {
        let why = runs
            .iter()
            .find_map(|o| o.error.clone())
            .unwrap_or_else(|| "no runs".into());
        return base(format!("not simulated: {why}"));
    }
    let n = ok.len();
    let detected = ok.iter().filter(|o| o.detected).count();
    let rate = detected as f64 / n as f64;
    let delays: Vec<f64> = ok
        .iter()
        .filter_map(|o| o.delay_s.filter(|_| o.detected))
        .collect();
    let max_delay = delays
        .iter()
        .copied()
        .fold(None, |m: Option<f64>, d| Some(m.map_or(d, |m| m.max(d))));
    let implied = implied_d(rate, scale);
    let mut c = base(verdict(r.row.detection, implied, rate).to_string());
    c.runs = n;
    c.detection_rate = Some(rate);
    c.median_delay_s = ftarm_fdi::stats::quantile(&delays, 0.5);
    c.max_delay_s = max_delay;
    c.isolation_rate =
        (detected > 0).then(|| ok.iter().filter(|o| o.isolated).count() as f64 / detected as f64);
    c.false_alarms = ok.iter().map(|o| o.false_alarms).sum();
    c.implied_detection = Some(implied);
    c
}

fn pct(v: Option<f64>) -> String {
    v.map_or("—".into(), |x| format!("{:.0} %", 100.0 * x))
}

fn ms(v: Option<f64>) -> String {
    v.map_or("—".into(), |x| format!("{:.0}", 1e3 * x))
}

fn markdown(system: &str, file: &str, checks: &[RowCheck], opts: &CheckOptions) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(s, "# FMEA detectability check: {system}\n");
    let _ = writeln!(
        s,
        "`cargo xtask fmea-check {file}`: every failure mode linked to a fault model is simulated in {} seeded runs of the task (move θ0 = 0 → θe, then hold; θe in the JSON report), the fault starting uniformly in {}–{} s, watched by the fdi crate's detection stage; an alarm within {} ms of the onset with no false alarm counts as a detection. The implied D uses the bands of the 1–4 scale (≥ 95 % → 1, ≥ 80 % → 2, ≥ 50 % → 3, else 4); *optimistic* means the stated D promises better detection than measured.\n",
        opts.runs,
        opts.onset_s[0],
        opts.onset_s[1],
        opts.window_s * 1e3
    );
    let _ = writeln!(
        s,
        "| rank | id | component | failure mode | fault simulated | O | S | D | RPN | runs | detected | median delay [ms] | max delay [ms] | isolated | false alarms | implied D | verdict |"
    );
    let _ = writeln!(
        s,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for c in checks {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            c.rank,
            c.id,
            c.component,
            c.failure_mode,
            c.fault,
            c.occurrence,
            c.severity,
            c.detection,
            c.rpn,
            c.runs,
            pct(c.detection_rate),
            ms(c.median_delay_s),
            ms(c.max_delay_s),
            pct(c.isolation_rate),
            c.false_alarms,
            c.implied_detection.map_or("—".into(), |d| d.to_string()),
            c.verdict.replace('|', "/")
        );
    }
    s
}

fn chart(checks: &[RowCheck], title: &str) -> Result<String> {
    let bars: Vec<Bar> = checks
        .iter()
        .filter(|c| c.detection_rate.is_some())
        .map(|c| Bar {
            label: format!(
                "{} — stated D = {}, measured {} → D ≈ {} ({})",
                c.id,
                c.detection,
                pct(c.detection_rate),
                c.implied_detection.unwrap_or(0),
                c.verdict
            ),
            value: 100.0 * c.detection_rate.unwrap_or(0.0),
            color: match c.verdict.as_str() {
                "optimistic" => plot::COLORS[3],
                "pessimistic" => plot::COLORS[1],
                _ => plot::COLORS[2],
            },
        })
        .collect();
    plot::bars(
        title,
        "runs detected within the window [%]",
        &bars,
        Some(Mark::new("50 % of runs", 50.0, RGBColor(90, 90, 90))),
        &[
            ("consistent with the stated D".into(), plot::COLORS[2]),
            (
                "optimistic: stated D better than measured".into(),
                plot::COLORS[3],
            ),
            (
                "pessimistic: stated D worse than measured".into(),
                plot::COLORS[1],
            ),
        ],
    )
}

/// The check of one FMEA file: the per-row results, the runs, and the files to write.
pub struct Check {
    /// Per-row results, in rank order.
    pub rows: Vec<RowCheck>,
    /// Every run.
    pub runs: Vec<RunOutcome>,
    /// Files (relative path, content).
    pub files: Vec<(String, Vec<u8>)>,
}

/// One seeded run to do: (row index, fault, run number, onset [s]).
type Job = (usize, FaultLink, usize, f64);

/// Runs the check (everything in memory): the FMEA ranked, the runs of each linked row
/// simulated in parallel, each row's figures, then the files.
pub fn check(
    file: &Path,
    robot: ftarm_kinematics::Robot,
    opts: &CheckOptions,
    quiet: bool,
) -> Result<Check> {
    let (_analysis, report) = load_report(file, robot.dof())?;
    let arm = Arm::new(robot).context("building the controlled arm")?;
    check_run_budget(&report.rows, opts.runs)?;
    let (jobs, skipped) = jobs(&report, opts);
    let runs = simulate_all(&arm, &report, &jobs, opts, quiet);
    let rows = row_checks(&report, &runs, &skipped);
    let all_runs: Vec<RunOutcome> = runs.into_iter().map(|(_, o)| o).collect();
    let files = files(file, &report, &arm, &rows, &all_runs, opts)?;
    Ok(Check {
        rows,
        runs: all_runs,
        files,
    })
}

/// The runs to do, seeded per row so a row's runs do not depend on the others, and the rows
/// whose fault cannot be simulated, with why.
fn jobs(report: &ftarm_fmea::Report, opts: &CheckOptions) -> (Vec<Job>, Vec<(usize, String)>) {
    let mut jobs = Vec::new();
    let mut skipped = Vec::new();
    for (i, r) in report.rows.iter().enumerate() {
        let Some(link) = r.row.fault else { continue };
        if let Err(e) = to_dynamics(&link, 0.0) {
            skipped.push((i, e.line()));
            continue;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
        rng.set_stream(i as u64);
        for k in 0..opts.runs {
            let onset = rng.random_range(opts.onset_s[0]..=opts.onset_s[1]);
            jobs.push((i, link, k, onset));
        }
    }
    (jobs, skipped)
}

/// Every job simulated, in parallel, with a progress bar.
fn simulate_all(
    arm: &Arm,
    report: &ftarm_fmea::Report,
    jobs: &[Job],
    opts: &CheckOptions,
    quiet: bool,
) -> Vec<(usize, RunOutcome)> {
    let pb = progress(jobs.len() as u64, "fmea-check runs", quiet);
    let runs: Vec<(usize, RunOutcome)> = jobs
        .par_iter()
        .map(|&(i, link, k, onset)| {
            let o = simulate_run(arm, &link, &report.rows[i].row.id, k, onset, opts);
            pb.inc(1);
            (i, o)
        })
        .collect();
    pb.finish_and_clear();
    runs
}

/// Each linked row's figures from its runs (or why it was not simulated).
fn row_checks(
    report: &ftarm_fmea::Report,
    runs: &[(usize, RunOutcome)],
    skipped: &[(usize, String)],
) -> Vec<RowCheck> {
    let mut rows = Vec::new();
    for (i, r) in report.rows.iter().enumerate() {
        if r.row.fault.is_none() {
            continue;
        }
        let mine: Vec<RunOutcome> = runs
            .iter()
            .filter(|(j, _)| *j == i)
            .map(|(_, o)| o.clone())
            .collect();
        let reason = skipped
            .iter()
            .find(|(j, _)| *j == i)
            .map(|(_, e)| e.clone());
        rows.push(row_check(r, &mine, report.scale, reason));
    }
    rows
}

/// `fmea_check.csv`: the figures of each row.
fn rates_table(rows: &[RowCheck]) -> Table {
    let mut table = Table::new(vec![
        "rank".into(),
        "stated D".into(),
        "RPN".into(),
        "runs".into(),
        "detection rate [1]".into(),
        "median delay [s]".into(),
        "max delay [s]".into(),
        "isolation rate [1]".into(),
        "false alarms".into(),
        "implied D".into(),
    ]);
    for c in rows {
        let f = |v: Option<f64>| v.unwrap_or(f64::NAN);
        table.push(vec![
            c.rank as f64,
            c.detection as f64,
            c.rpn as f64,
            c.runs as f64,
            f(c.detection_rate),
            f(c.median_delay_s),
            f(c.max_delay_s),
            f(c.isolation_rate),
            c.false_alarms as f64,
            c.implied_detection.map_or(f64::NAN, f64::from),
        ]);
    }
    table
}

/// `fmea_check_ids.csv`: each row's text columns.
fn ids_csv(rows: &[RowCheck]) -> Result<Vec<u8>> {
    let mut ids = csv::Writer::from_writer(Vec::new());
    ids.write_record(["rank", "id", "fault", "verdict"])?;
    for c in rows {
        ids.write_record([
            c.rank.to_string(),
            c.id.clone(),
            c.fault.clone(),
            c.verdict.clone(),
        ])?;
    }
    ids.into_inner()
        .map_err(|e| ReportError::Io(e.into_error()))
        .context("finishing CSV")
}

/// `fmea_check.json`: the options and every row's figures, and the rows flagged.
fn summary(
    name: &str,
    report: &ftarm_fmea::Report,
    arm: &Arm,
    rows: &[RowCheck],
    opts: &CheckOptions,
) -> serde_json::Value {
    serde_json::json!({
        "file": name,
        "system": report.system,
        "scale": report.scale.label(),
        "runs_per_row": opts.runs,
        "seed": opts.seed,
        "onset_s": opts.onset_s,
        "window_s": opts.window_s,
        "noise_std_rad": opts.noise_std_rad,
        "operating_point_deg": opts.operating_point.as_ref().map_or_else(
            || ftarm_fdi::campaign_sim::default_operating_point(arm),
            Clone::clone,
        ).iter().map(|q| q.to_degrees()).collect::<Vec<_>>(),
        "rows": rows.iter().map(|c| {
            let mut v = serde_json::to_value(c).unwrap_or_default();
            for k in ["detection_rate", "median_delay_s", "max_delay_s", "isolation_rate"] {
                if let Some(x) = v[k].as_f64() {
                    v[k] = round(x, 6).into();
                }
            }
            v
        }).collect::<Vec<_>>(),
        "flagged": rows.iter().filter(|c| c.verdict == "optimistic" || c.verdict == "pessimistic").map(|c| c.id.clone()).collect::<Vec<_>>(),
    })
}

/// The files of the check: the report, the summary, the tables, the runs and the chart.
fn files(
    file: &Path,
    report: &ftarm_fmea::Report,
    arm: &Arm,
    rows: &[RowCheck],
    all_runs: &[RunOutcome],
    opts: &CheckOptions,
) -> Result<Vec<(String, Vec<u8>)>> {
    let name = stem(file);
    let mut runs_jsonl = String::new();
    for o in all_runs {
        runs_jsonl.push_str(&serde_json::to_string(o)?);
        runs_jsonl.push('\n');
    }
    let summary = summary(&name, report, arm, rows, opts);
    Ok(vec![
        (
            "fmea_check.md".to_string(),
            markdown(&report.system, &file.display().to_string(), rows, opts).into_bytes(),
        ),
        (
            "fmea_check.json".to_string(),
            serde_json::to_vec_pretty(&summary)?,
        ),
        ("fmea_check.csv".to_string(), rates_table(rows).to_csv()?),
        ("fmea_check_ids.csv".to_string(), ids_csv(rows)?),
        ("runs.jsonl".to_string(), runs_jsonl.into_bytes()),
        (
            "detection_rates.svg".to_string(),
            chart(
                rows,
                &format!("FMEA {name}: detection index D against the simulated detection rate"),
            )?
            .into_bytes(),
        ),
    ])
}

/// Most seeded runs per failure mode: each is a simulation of the whole task, listed before
/// the runs start, so a larger `--runs` is refused with the number and this limit.
pub const MAX_RUNS_PER_ROW: usize = 10_000;

/// Most simulations in one check, rows × runs: the campaign's own limit
/// ([`ftarm_fdi::campaign::MAX_RUNS`]), as each is a whole task simulated.
pub const MAX_TOTAL_RUNS: usize = ftarm_fdi::campaign::MAX_RUNS;

/// Refuses, before the first simulation, a check of more than [`MAX_TOTAL_RUNS`] runs, with
/// the count and the limit.
fn check_run_budget(rows: &[ftarm_fmea::RankedRow], runs: usize) -> Result<()> {
    let linked = rows.iter().filter(|r| r.row.fault.is_some()).count();
    let total = linked.saturating_mul(runs);
    if total > MAX_TOTAL_RUNS {
        bail!(
            "{linked} linked rows × --runs {runs} = {total} simulations, over the limit of \
             {MAX_TOTAL_RUNS} per check"
        );
    }
    Ok(())
}

/// The check's options from the command line's units (--runs, --seed, --window [s],
/// --noise-deg [deg], --operating-point-deg [deg]), each refused with its flag named.
pub fn options(
    runs: usize,
    seed: u64,
    window_s: f64,
    noise_deg: f64,
    operating_point_deg: Option<&[f64]>,
) -> Result<CheckOptions> {
    if runs == 0 {
        bail!("--runs must be at least 1");
    }
    if runs > MAX_RUNS_PER_ROW {
        bail!("--runs {runs} is over the limit of {MAX_RUNS_PER_ROW} runs per failure mode");
    }
    if !(window_s.is_finite() && window_s > 0.0) {
        bail!("--window {window_s} s: must be positive");
    }
    if !(noise_deg.is_finite() && noise_deg >= 0.0) {
        bail!("--noise-deg {noise_deg}: must be ≥ 0");
    }
    Ok(CheckOptions {
        runs,
        seed,
        window_s,
        noise_std_rad: noise_deg.to_radians(),
        operating_point: operating_point_deg.map(|q| q.iter().map(|d| d.to_radians()).collect()),
        ..CheckOptions::default()
    })
}

impl Check {
    /// The terminal lines of a check of `file` written to `out`: one headline, one per row.
    pub fn lines(&self, file: &Path, out: &Path) -> Vec<String> {
        let mut lines = vec![format!(
            "fmea-check {}: {} linked rows, {} runs, written to {}",
            file.display(),
            self.rows.len(),
            self.runs.len(),
            out.display()
        )];
        for r in &self.rows {
            lines.push(format!(
                "  {:<24} D = {}  detected {:>5}  delay {:>4} ms  isolated {:>5}  → {}",
                r.id,
                r.detection,
                pct(r.detection_rate),
                ms(r.median_delay_s),
                pct(r.isolation_rate),
                r.verdict
            ));
        }
        lines
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bands_of_the_1_to_4_scale() {
        // ≥ 95 % → 1, ≥ 80 % → 2, ≥ 50 % → 3, else 4.
        assert_eq!(implied_d(1.0, Scale::OneToFour), 1);
        assert_eq!(implied_d(0.9, Scale::OneToFour), 2);
        assert_eq!(implied_d(0.5, Scale::OneToFour), 3);
        assert_eq!(implied_d(0.49, Scale::OneToFour), 4);
        assert_eq!(implied_d(1.0, Scale::OneToTen), 1);
        assert_eq!(implied_d(0.0, Scale::OneToTen), 10);
    }

    #[test]
    fn high_detectability_detected_rarely_is_optimistic() {
        // The example: D = 2 but detected in under half the runs.
        assert_eq!(verdict(2, 4, 0.25), "optimistic");
        assert_eq!(verdict(2, 3, 0.49), "optimistic");
        assert_eq!(verdict(2, 2, 0.85), "consistent");
        assert_eq!(verdict(4, 1, 1.0), "pessimistic");
        assert_eq!(verdict(3, 2, 0.9), "consistent");
    }
}
