//! The uncertainty sweep of the report: detection against false alarms for the fixed and the
//! adaptive threshold, at each uncertainty level, on each arm ([`ftarm_fdi::sweep`]).
//!
//! A sweep file (`fixtures/sweeps/uncertainty.json`) names the arms (robot file and campaign
//! spec each) and the [`SweepSpec`]. [`run`] simulates it, [`files`] gives what `ftarm sweep`
//! writes (`summary.json`: every point of every curve; one ROC-like SVG per arm; `table.md`),
//! and [`section`] is the reproduction report's section, rendered from a written
//! `summary.json`. The full sweep is hours of simulated operation, so `reproduce` renders the
//! committed result (`docs/reproduction/sweep/`) rather than running it again.

use crate::error::{Context, ReportError, Result};
use crate::output::progress;
use crate::plot::{Mark, Panel, Series, joint_color, time_series};
use ftarm_control::Arm;
use ftarm_fdi::CampaignSpec;
use ftarm_fdi::sweep::{LevelSweep, SweepPoint, SweepSpec, sweep_arm};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// The sweep of the report, relative to the repository root.
pub const SWEEP_FILE: &str = "fixtures/sweeps/uncertainty.json";

/// Where `reproduce` finds the committed sweep, relative to the repository root.
pub const COMMITTED: &str = "docs/reproduction/sweep";

/// A folder's files, each a name and its bytes.
pub type Files = Vec<(String, Vec<u8>)>;

/// The false-alarm rate a user reads the curves at [1/h].
const FA_PER_HOUR: f64 = 1.0;

/// One arm of a sweep file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepArm {
    /// Short name (file names: `roc-<name>.svg`, lower-cased).
    pub name: String,
    /// Robot file (.json or .urdf), relative to the sweep file's root.
    pub robot: String,
    /// Campaign spec: the faults, timing, operating point and noise.
    pub campaign: String,
}

/// A sweep file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    /// The arms.
    pub arms: Vec<SweepArm>,
    /// What to sweep on each.
    pub sweep: SweepSpec,
}

/// The sweep of one arm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmResult {
    /// The arm's entry in the sweep file.
    pub arm: SweepArm,
    /// Joints.
    pub dof: usize,
    /// Wall time of its runs [s] (a one-shot measurement: the machine's load enters it).
    pub wall_time_s: f64,
    /// Worker threads.
    pub jobs: usize,
    /// One entry per level.
    pub levels: Vec<LevelSweep>,
}

/// A whole sweep's result: what `summary.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepResult {
    /// The sweep file it ran.
    pub file: SweepFile,
    /// One entry per arm.
    pub arms: Vec<ArmResult>,
}

/// Reads and checks a sweep file (arms present, the spec valid).
pub fn load(path: &Path) -> Result<SweepFile> {
    let text = std::fs::read_to_string(path).with_context(|| format!("{}", path.display()))?;
    let f: SweepFile =
        serde_json::from_str(&text).with_context(|| format!("{}", path.display()))?;
    if f.arms.is_empty() {
        return Err(ReportError::Invalid(format!(
            "{}: arms is empty",
            path.display()
        )));
    }
    f.sweep
        .validate()
        .with_context(|| format!("{}: sweep", path.display()))?;
    Ok(f)
}

/// Runs the sweep of every arm (paths relative to `root`), one after the other, each arm's runs
/// in parallel on rayon's threads.
pub fn run(file: &SweepFile, root: &Path, quiet: bool) -> Result<SweepResult> {
    let mut arms = Vec::new();
    for a in &file.arms {
        let arm = Arm::from_file(root.join(&a.robot)).with_context(|| a.robot.clone())?;
        let text =
            std::fs::read_to_string(root.join(&a.campaign)).with_context(|| a.campaign.clone())?;
        let base = CampaignSpec::from_json_str(&text).with_context(|| a.campaign.clone())?;
        let s = &file.sweep;
        let runs: usize = (0..s.levels.len())
            .map(|i| s.faulty_runs + s.fault_free_runs(i))
            .sum();
        let pb = progress(runs as u64, &format!("sweep {}", a.name), quiet);
        let t0 = Instant::now();
        let levels = sweep_arm(&arm, &base, s, &|| pb.inc(1)).with_context(|| a.name.clone())?;
        pb.finish_and_clear();
        arms.push(ArmResult {
            arm: a.clone(),
            dof: arm.dof(),
            wall_time_s: t0.elapsed().as_secs_f64(),
            jobs: rayon::current_num_threads(),
            levels,
        });
    }
    Ok(SweepResult {
        file: file.clone(),
        arms,
    })
}

/// The files of a sweep's folder: `summary.json`, `table.md`, `roc-<arm>.svg`.
pub fn files(r: &SweepResult) -> Result<Files> {
    let mut v = vec![
        ("summary.json".to_string(), serde_json::to_vec_pretty(r)?),
        ("table.md".to_string(), table(r).into_bytes()),
    ];
    for a in &r.arms {
        v.push((svg_name(&a.arm), roc_svg(a)?.into_bytes()));
    }
    Ok(v)
}

fn svg_name(a: &SweepArm) -> String {
    format!("roc-{}.svg", a.name.to_lowercase())
}

/// The committed sweep (`root/COMMITTED/summary.json`), if there is one, with its files.
pub fn committed(root: &Path) -> Result<Option<(SweepResult, Files)>> {
    let path = root.join(COMMITTED).join("summary.json");
    if !path.is_file() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&path).with_context(|| format!("{}", path.display()))?;
    let r: SweepResult =
        serde_json::from_str(&text).with_context(|| format!("{}", path.display()))?;
    let f = files(&r)?;
    Ok(Some((r, f)))
}

/// x of a point on the ROC-like plot: log₁₀ of the false alarms' 95 % upper bound [1/h].
fn fa_x(p: &SweepPoint) -> f64 {
    p.false_alarms_upper95_per_hour.max(1e-3).log10()
}

/// Detection rate of the effective faults against the false-alarm bound, one curve per level,
/// the fixed threshold above and the adaptive below.
fn roc_svg(a: &ArmResult) -> Result<String> {
    let panel = |title: &str, curve: fn(&LevelSweep) -> &[SweepPoint]| Panel {
        title: title.to_string(),
        y_label: "effective faults detected [%]".to_string(),
        series: a
            .levels
            .iter()
            .enumerate()
            .map(|(i, l)| {
                let mut pts: Vec<(f64, f64)> = curve(l)
                    .iter()
                    .map(|p| (fa_x(p), 100.0 * p.detection_rate()))
                    .collect();
                pts.sort_by(|x, y| x.0.total_cmp(&y.0));
                Series::solid(format!("{:.0} %", 100.0 * l.level), pts, joint_color(i))
            })
            .collect(),
        hlines: vec![Mark::new("95 %", 95.0, joint_color(7))],
        vlines: vec![
            Mark::new("1 per hour", 0.0, joint_color(8)),
            Mark::new("1 per day", (1.0f64 / 24.0).log10(), joint_color(9)),
        ],
        y_min_span: 10.0,
    };
    time_series(
        &format!(
            "{}: detection against false alarms, by uncertainty level",
            a.arm.name
        ),
        "log10 of the false alarms' 95 % upper bound [per fault-free hour]",
        &[
            panel("fixed threshold (default scales × m)", |l| &l.fixed),
            panel(
                "adaptive threshold (the same + the bound of the stated uncertainty)",
                |l| &l.adaptive,
            ),
        ],
    )
}

fn ms(v: Option<f64>) -> String {
    v.map_or("–".to_string(), |d| format!("{:.1}", 1e3 * d))
}

/// Every point of every curve, as a markdown table.
pub fn table(r: &SweepResult) -> String {
    let mut s = String::from(
        "| arm | level | threshold | m | effective detected | all detected | delay median / p95 [ms] | false alarms | fault-free h | FA/h (95 % bound) |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
    );
    for a in &r.arms {
        for l in &a.levels {
            for (rule, curve) in [("fixed", &l.fixed), ("adaptive", &l.adaptive)] {
                for p in curve {
                    let _ = writeln!(
                        s,
                        "| {} | {:.0} % | {rule} | {} | {}/{} | {}/{} | {} / {} | {} | {:.2} | {:.2} ({:.2}) |",
                        a.arm.name,
                        100.0 * l.level,
                        p.multiplier,
                        p.detected_effective,
                        p.effective,
                        p.detected,
                        p.faulty,
                        ms(p.delay_median_s),
                        ms(p.delay_p95_s),
                        p.false_alarms,
                        l.fault_free_hours,
                        p.false_alarms_per_hour,
                        p.false_alarms_upper95_per_hour,
                    );
                }
            }
        }
    }
    s
}

/// The false-alarm rate a level can show: [`FA_PER_HOUR`], or where its fault-free hours are
/// too few for that, the 95 % bound of seeing none (2.97 alarms over its hours).
fn resolvable(l: &LevelSweep) -> f64 {
    FA_PER_HOUR.max(ftarm_fdi::stats::poisson_upper95(0) / l.fault_free_hours)
}

/// The best point of a curve within the level's resolvable rate, as a table cell.
fn best_cell(l: &LevelSweep, curve: &[SweepPoint]) -> String {
    match LevelSweep::best_within(curve, resolvable(l)) {
        None => "none".to_string(),
        Some(p) => format!(
            "{:.1} % (m = {}; {} / {} ms; {} FA, ≤ {:.2}/h)",
            100.0 * p.detection_rate(),
            p.multiplier,
            ms(p.delay_median_s),
            ms(p.delay_p95_s),
            p.false_alarms,
            p.false_alarms_upper95_per_hour
        ),
    }
}

/// The report's section from a sweep's result (`None`: not run yet, and how to run it).
pub fn section(r: Option<&SweepResult>) -> String {
    let mut s = String::from("## Detection against false alarms with a wrong model\n\n");
    let Some(r) = r else {
        s.push_str(
            "No sweep has been committed: `cargo xtask sweep --out docs/reproduction/sweep` runs it.\n\n",
        );
        return s;
    };
    let sw = &r.file.sweep;
    let _ = write!(
        s,
        "Each arm's true model is drawn apart from the monitor's by a relative half-range r on \
         every link and drive figure (masses, centres of mass, inertias, friction, Kc, K, N, Ia), \
         the same draws scaled at every level. Per level: {} faulty runs (the arm's campaign: its \
         faults, onsets and deadline) and fault-free runs of {:.0} s that move between waypoints \
         within ±{}° of θe and hold ({:.1}–{:.1} s moves, {:.1}–{:.1} s holds). The monitor has \
         its default scales and no calibration; m multiplies its thresholds (m = 1: as \
         shipped), the fixed threshold on |τ̂_f| and the adaptive one on |τ̂_f| less the bound of \
         the level's stated uncertainty (docs/fdi.md). The best detection rate of the effective \
         faults with the false alarms' 95 % upper bound at most {FA_PER_HOUR} per hour, or, \
         where a level's fault-free hours cannot show that rate, with no false alarm seen (the \
         limit column) (m; median / p95 delay; the false alarms seen and their 95 % bound):\n\n",
        sw.faulty_runs,
        sw.task_duration_s,
        sw.task.amplitude_deg,
        sw.task.move_s[0],
        sw.task.move_s[1],
        sw.task.hold_s[0],
        sw.task.hold_s[1],
    );
    s.push_str(
        "| arm | level | fault-free h | FA/h limit | fixed | adaptive |\n|---|---|---|---|---|---|\n",
    );
    for a in &r.arms {
        for l in &a.levels {
            let _ = writeln!(
                s,
                "| {} | {:.0} % | {:.2} | {:.2} | {} | {} |",
                a.arm.name,
                100.0 * l.level,
                l.fault_free_hours,
                resolvable(l),
                best_cell(l, &l.fixed),
                best_cell(l, &l.adaptive)
            );
        }
    }
    s.push('\n');
    for a in &r.arms {
        let _ = writeln!(
            s,
            "![{}](sweep/{})\n\n{}: {:.0} s of wall time on {} threads for {:.2} fault-free hours \
             and {} faulty runs.\n",
            a.arm.name,
            svg_name(&a.arm),
            a.arm.name,
            a.wall_time_s,
            a.jobs,
            a.levels.iter().map(|l| l.fault_free_hours).sum::<f64>(),
            a.levels.iter().map(|l| l.faulty_runs).sum::<usize>(),
        );
    }
    s.push_str(
        "Every point: `sweep/table.md`. Run again with `cargo xtask sweep --out DIR` (the \
         committed one is `docs/reproduction/sweep`).\n\n",
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The committed sweep renders back to the committed files byte for byte (its SVGs and
    /// table are those of its summary), and its section names the 95 % bound of every best cell.
    #[test]
    fn the_committed_sweep_is_its_own_summary_rendered() {
        let root = crate::repo_root();
        let (r, files) = committed(&root).unwrap().expect("docs/reproduction/sweep");
        for (name, bytes) in &files {
            let on_disk = std::fs::read(root.join(COMMITTED).join(name)).unwrap();
            assert!(on_disk == *bytes, "{name} differs from its rendering");
        }
        let rows: usize = r
            .arms
            .iter()
            .flat_map(|a| &a.levels)
            .map(|l| l.fixed.len() + l.adaptive.len())
            .sum();
        assert_eq!(table(&r).lines().count(), rows + 2);
        let s = section(Some(&r));
        let cells = r.arms.iter().map(|a| a.levels.len()).sum::<usize>();
        assert!(s.matches("/h)").count() >= cells, "{s}");
        assert!(section(None).contains("cargo xtask sweep"));
    }

    /// A best cell is the highest detection rate within the limit; none when nothing is.
    #[test]
    fn the_best_point_is_within_the_limit() {
        let p = |m: f64, det: usize, ub: f64| SweepPoint {
            multiplier: m,
            detected_effective: det,
            effective: 10,
            detected: det,
            faulty: 10,
            delay_median_s: Some(0.002),
            delay_p95_s: Some(0.004),
            false_alarms: usize::from(ub > 1.0),
            false_alarms_per_hour: ub / 2.0,
            false_alarms_upper95_per_hour: ub,
        };
        let curve = [p(0.5, 10, 50.0), p(1.0, 9, 0.9), p(2.0, 7, 0.9)];
        assert_eq!(
            LevelSweep::best_within(&curve, 1.0).unwrap().multiplier,
            1.0
        );
        assert!(LevelSweep::best_within(&curve[..1], 1.0).is_none());
    }
}
