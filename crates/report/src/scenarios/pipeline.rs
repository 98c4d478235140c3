//! Scenario `pipeline`: FMEA → simulation → detection → accommodation, chained.
//!
//! 1. The FMEA file is ranked (fmea crate); every failure mode linked to an actuator fault model
//!    is taken, most critical first.
//! 2. Each is injected into the paper's task — the closed-loop move θ0 → θe, then the hold —
//!    at `pipeline.onset_s` (dynamics and control crates) and watched by the detection stage
//!    (fdi crate) until `duration_s`.
//! 3. When the alarm isolates an actuator fault on joint k, the brake locks joint k (at its
//!    initial angle, or where it was at the alarm, per the accommodation policy) and the
//!    locked-joint IK (accommodation crate) gives the alternative configuration for the same
//!    target, with the position and orientation errors it cannot close.
//!
//! Sensor faults are detected too but not accommodated by a lock (the joint still works; its
//! encoder does not), and failure modes whose link cannot be simulated are listed with the
//! reason.

use crate::RunOptions;
use crate::error::{Context, Result};
use crate::faults::to_dynamics;
use crate::output::{Outputs, round, round_all};
use crate::plot::{self, Bar, Mark};
use crate::scenarios::accommodation::target;
use crate::scenarios::detection::detection_options;
use crate::scenarios::fmea::load_report;
use crate::spec::{LockAt, Priority as SpecPriority, Scenario};
use ftarm_accommodation::{Lock, LockedIk, LockedIkOptions, LockedIkRequest, Priority, Target};
use ftarm_control::Arm;
use ftarm_fdi::{Component, DetectionOptions, DetectionRun, detection_scenario};
use plotters::style::RGBColor;
use rayon::prelude::*;
use serde_json::{Value, json};

fn priority(p: SpecPriority) -> Priority {
    match p {
        SpecPriority::Pose => Priority::Pose,
        SpecPriority::Position => Priority::PositionFirst,
        SpecPriority::Orientation => Priority::OrientationFirst,
    }
}

/// What every row's run shares: the arm, the detection options (the fault replaced per row),
/// the locked-joint IK, the target and the lock policy.
struct Chain<'a> {
    scn: &'a Scenario,
    onset_s: f64,
    lock_at: LockAt,
    priority: Priority,
    arm: Arm,
    base: DetectionOptions,
    ik: LockedIk,
    goal: Target,
    q0: Vec<f64>,
}

/// Runs the scenario: the FMEA ranked, each linked row simulated, detected and accommodated
/// (in parallel), then the summary, the table and the plot.
pub fn run(scn: &Scenario, ro: &RunOptions) -> Result<Outputs> {
    let path = scn.fmea_paths.first();
    let (chain, report) = prepare(scn)?;
    let linked: Vec<_> = report
        .rows
        .iter()
        .filter_map(|r| r.row.fault.map(|f| (r, f)))
        .collect();
    let results: Vec<Value> = linked
        .par_iter()
        .map(|(r, link)| row(&chain, r, link))
        .collect::<Result<_>>()?;
    let mut out = Outputs::new(&scn.file.name, scn.file.kind.as_str(), ro.render);
    if let Some(path) = path {
        out.summary
            .put("fmea", crate::scenarios::fmea::stem(path), "");
    }
    put_summary(&results, chain.onset_s, &mut out);
    for v in &results {
        out.say(headline(v));
    }
    let table = table(&results);
    out.text("pipeline.md", || table);
    plot(&results, &mut out)?;
    Ok(out)
}

/// The file's sections read, the FMEA ranked, the arm, the detection options and the IK built.
fn prepare(scn: &Scenario) -> Result<(Chain<'_>, ftarm_fmea::Report)> {
    let spec = scn
        .file
        .pipeline
        .as_ref()
        .context("pipeline section missing")?;
    let policy = scn
        .file
        .accommodation
        .as_ref()
        .context("accommodation section missing")?;
    let path = scn.fmea_paths.first().context("fmea file missing")?;
    let (_analysis, report) = load_report(path, scn.robot.dof())?;
    let arm = Arm::new(scn.robot.clone()).context("building the controlled arm")?;
    // The options of every run; the fault is replaced per row.
    let placeholder = to_dynamics(
        &ftarm_fmea::FaultLink::TorqueLoss { joint: 0 },
        spec.onset_s,
    )?;
    let base = detection_options(scn, &arm, placeholder)?;
    let ik = LockedIk::new(scn.robot.chain(), LockedIkOptions::default())?;
    let goal = target(scn)?;
    let chain = Chain {
        scn,
        onset_s: spec.onset_s,
        lock_at: policy.lock_at,
        priority: priority(policy.priority),
        arm,
        base,
        ik,
        goal,
        q0: scn.q0(),
    };
    Ok((chain, report))
}

/// One linked row through the chain: simulated with its fault, detected, isolated, and (an
/// actuator fault isolated) accommodated by locking the joint.
fn row(c: &Chain, r: &ftarm_fmea::RankedRow, link: &ftarm_fmea::FaultLink) -> Result<Value> {
    let head = json!({
        "rank": r.rank, "id": r.row.id, "rpn": r.rpn, "detection_index": r.row.detection,
        "fault": link.to_string(),
    });
    let fault = match to_dynamics(link, c.onset_s) {
        Ok(f) => f,
        Err(e) => {
            return Ok(merge(
                head,
                json!({"stage": "not simulated", "reason": e.line()}),
            ));
        }
    };
    let mut o = c.base.clone();
    o.fault = fault;
    let run = detection_scenario(&c.arm, &o).with_context(|| format!("FMEA row {}", r.row.id))?;
    let d = &run.report;
    let v = merge(
        head,
        json!({
            "detection_time_s": d.detection_time,
            "detection_delay_s": d.detection_delay.map(|x| round(x, 6)),
            "isolated_joint": d.isolated_joint,
            "isolated_component": d.isolated_component,
            "false_alarms": d.false_alarms,
        }),
    );
    let (Some(t_alarm), Some(joint), Some(Component::Actuator)) =
        (d.detection_time, d.isolated_joint, d.isolated_component)
    else {
        let stage = if d.detection_time.is_none() {
            "not detected"
        } else if d.isolated_component == Some(Component::Sensor) {
            "sensor fault: detected, no joint to lock"
        } else {
            "detected, not isolated"
        };
        return Ok(merge(v, json!({"stage": stage})));
    };
    Ok(merge(v, accommodate(c, &run, t_alarm, joint - 1)))
}

/// Locks joint `k` — at its initial angle (the paper), or where the arm was at the alarm (the
/// brake engaging then) — and solves the locked-joint IK for the target.
fn accommodate(c: &Chain, run: &DetectionRun, t_alarm: f64, k: usize) -> Value {
    let angle = match c.lock_at {
        LockAt::Initial => c.q0[k],
        LockAt::WhereBraked => {
            let i = run.series.t.iter().position(|t| *t >= t_alarm).unwrap_or(0);
            run.series.theta.get(i).map_or(c.q0[k], |q| q[k])
        }
    };
    let lim = c.scn.robot.chain().joints()[k].limits;
    let lock = Lock {
        joint: k,
        angle: lim.clamp(angle),
    };
    match c.ik.solve(&LockedIkRequest::new(c.goal, lock, c.priority)) {
        Ok(s) => json!({
            "stage": "accommodated",
            "lock_angle_deg": round(lock.angle.to_degrees(), 3),
            "q_deg": round_all(&s.q.iter().map(|x| x.to_degrees()).collect::<Vec<_>>(), 3),
            "position_error_m": round(s.position_error, 6),
            "orientation_error_deg": round(s.orientation_error.to_degrees(), 4),
            "met": s.met,
        }),
        Err(e) => json!({"stage": "accommodation failed", "reason": e.to_string()}),
    }
}

/// The rows and the count of each stage.
fn put_summary(results: &[Value], onset_s: f64, out: &mut Outputs) {
    out.summary.put("onset", onset_s, "s");
    out.summary.put("rows", results, "see field names");
    let count = |stage: &str| results.iter().filter(|v| v["stage"] == stage).count();
    out.summary.put("linked_rows", results.len(), "1");
    out.summary.put("accommodated", count("accommodated"), "1");
    out.summary.put("not_detected", count("not detected"), "1");
    out.summary
        .put("not_simulated", count("not simulated"), "1");
}

/// One row's headline: its rank, stage, and the alarm and lock when there were.
fn headline(v: &Value) -> String {
    format!(
        "#{} {} (RPN {}): {} — {}{}",
        v["rank"],
        v["id"].as_str().unwrap_or("?"),
        v["rpn"],
        v["fault"].as_str().unwrap_or("?"),
        v["stage"].as_str().unwrap_or("?"),
        match (
            v["detection_delay_s"].as_f64(),
            v["position_error_m"].as_f64()
        ) {
            (Some(d), Some(e)) => format!(
                " (alarm after {:.0} ms, joint {} locked at {}°, {:.1} mm from the target)",
                d * 1e3,
                v["isolated_joint"],
                v["lock_angle_deg"],
                e * 1e3
            ),
            (Some(d), None) => format!(" (alarm after {:.0} ms)", d * 1e3),
            _ => String::new(),
        }
    )
}

/// `pipeline.md`: one table row per linked FMEA row.
fn table(results: &[Value]) -> String {
    use std::fmt::Write as _;
    let mut s = String::from(
        "| rank | id | RPN | D | fault | stage | alarm delay [ms] | isolated | lock [deg] | alternative θ [deg] | position error [mm] | orientation error [deg] |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for v in results {
        let f = |k: &str, scale: f64, digits: usize| {
            v[k].as_f64()
                .map_or("—".into(), |x| format!("{:.digits$}", x * scale))
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            v["rank"],
            v["id"].as_str().unwrap_or(""),
            v["rpn"],
            v["detection_index"],
            v["fault"].as_str().unwrap_or(""),
            v["stage"].as_str().unwrap_or(""),
            f("detection_delay_s", 1e3, 0),
            v["isolated_joint"]
                .as_u64()
                .map_or("—".into(), |j| format!("joint {j}")),
            f("lock_angle_deg", 1.0, 1),
            v["q_deg"].as_array().map_or("—".into(), |a| a
                .iter()
                .map(|x| format!("{:.1}", x.as_f64().unwrap_or(f64::NAN)))
                .collect::<Vec<_>>()
                .join(", ")),
            f("position_error_m", 1e3, 1),
            f("orientation_error_deg", 1.0, 2),
        );
    }
    s
}

/// `pipeline.svg`: the position error left after locking the isolated joint, per row.
fn plot(results: &[Value], out: &mut Outputs) -> Result<()> {
    out.svg(
        "pipeline.svg",
        "FMEA → simulation → detection → accommodation: the position error left after locking the isolated joint, per failure mode",
        || {
            let bars: Vec<Bar> = results
                .iter()
                .map(|v| {
                    let e = v["position_error_m"].as_f64();
                    Bar {
                        label: format!(
                            "#{} {} — {}{}",
                            v["rank"],
                            v["id"].as_str().unwrap_or("?"),
                            v["stage"].as_str().unwrap_or("?"),
                            e.map_or(String::new(), |e| format!(": {:.1} mm", e * 1e3))
                        ),
                        value: e.map_or(0.0, |e| e * 1e3),
                        color: if e.is_some() { plot::COLORS[0] } else { plot::COLORS[7] },
                    }
                })
                .collect();
            plot::bars(
                "FMEA → detection → accommodation: position error after locking the failed joint",
                "distance from the target with the joint locked [mm]",
                &bars,
                Some(Mark::new("1 cm", 10.0, RGBColor(200, 0, 0))),
                &[
                    ("accommodated (joint locked, IK re-solved)".into(), plot::COLORS[0]),
                    ("not accommodated (see label)".into(), plot::COLORS[7]),
                ],
            )
        },
    )
}

fn merge(mut a: Value, b: Value) -> Value {
    if let (Some(a), Value::Object(b)) = (a.as_object_mut(), b) {
        a.extend(b);
    }
    a
}
