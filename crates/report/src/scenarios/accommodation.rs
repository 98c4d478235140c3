//! Scenario `accommodation` (§5.1, Fig. 9): the failed joint locked, the alternative
//! configuration for the same target by the accommodation crate's locked-joint IK under each
//! task priority (and the closed form derived from eq. 8 as a cross-check), drawn as stick
//! figures in the arm's plane — or, for an arm whose joints leave that plane (6R, 7R), in top
//! and side views of the joint origins from FK, which the summary's `configurations_figure`
//! says.
//!
//! The static analysis locks the faulty joint at its initial angle, the paper's assumption that
//! the arm is brought back there during the maintenance stop.
//!
//! The end-to-end run ([`crate::end_to_end`], on the accommodation crate's fault-tolerant supervisor)
//! then simulates
//! what the paper only draws: the move to θe, the fault, its detection by the fdi monitor, the
//! power cut that engages the failed joint's brake, the lock (where braked, or brought back
//! during maintenance, as the file's `lock_at` says), the controller redesigned for the reduced
//! arm and the planned move to the alternative configuration. It writes `timeseries.csv`, its
//! figures under `end_to_end` in the summary, and plots of the angles, voltages and tool error.

pub use crate::end_to_end::{ScenarioOptions, ScenarioReport, ScenarioRun};

use crate::RunOptions;
use crate::arm;
use crate::error::{Context, Result, bail};
use crate::output::{Outputs, round, round_all};
use crate::plot::{self, Mark, Stroke, Target as Cross};
use crate::series::{self, Curve, DEG, Quantity};
use crate::spec::{self, LockAt, Scenario};
use ftarm_accommodation::{
    Arm5R, LimitSide, Lock, LockMode, LockedIk, LockedIkOptions, LockedIkRequest, LockedIkSolution,
    Priority, Target, TaskSpace, fault_tolerance,
};
use ftarm_kinematics::Sirts5r;
use nalgebra::Vector3;
use plotters::style::RGBColor;
use serde_json::{Value, json};

/// The tool target of the scenario file: a position with pitch and yaw (§4.1), or the pose of
/// the given joint angles.
pub fn target(scn: &Scenario) -> Result<Target> {
    let t = scn.file.target.as_ref().context("target missing")?;
    match (&t.position_m, &t.q_deg) {
        (Some(p), _) => Ok(Target::pitch_yaw(
            Vector3::from(*p),
            t.pitch_deg.unwrap_or(0.0).to_radians(),
            t.yaw_deg.unwrap_or(0.0).to_radians(),
        )),
        (None, Some(q)) => {
            let q: Vec<f64> = q.iter().map(|d| d.to_radians()).collect();
            Ok(Target::from_pose(&scn.robot.chain().forward(&q)?))
        }
        (None, None) => bail!("target: give q_deg or position_m"),
    }
}

/// The healthy arm's configuration for the target: the given joint angles, or the paper's
/// branch of the closed-form IK of §4.1 (kinematics crate) for a Cartesian target.
pub fn healthy_q(scn: &Scenario) -> Option<Vec<f64>> {
    if let Some(q) = scn.target_q() {
        return Some(q);
    }
    let t = scn.file.target.as_ref()?;
    let p = Vector3::from(t.position_m?);
    let ik = Sirts5r::from_robot(&scn.robot).ok()?;
    let sols = ik
        .ik(&p, t.pitch_deg?.to_radians(), t.yaw_deg?.to_radians())
        .ok()?;
    sols.paper_choice().map(|s| s.q.to_vec())
}

/// The joint that fails (0-based): the first fault's.
pub fn failed_joint(scn: &Scenario) -> Result<usize> {
    Ok(scn
        .file
        .faults
        .first()
        .context("accommodation needs a fault")?
        .model
        .joint())
}

fn solution_json(s: &LockedIkSolution) -> Value {
    json!({
        "q_deg": round_all(&s.q.iter().map(|q| q.to_degrees()).collect::<Vec<_>>(), 3),
        "position_error_m": round(s.position_error, 6),
        "orientation_error_deg": round(s.orientation_error.to_degrees(), 4),
        "met": s.met,
        "active_limits": s.active_limits.iter().map(|l| json!({
            "joint": l.joint + 1,
            "side": match l.side { LimitSide::Min => "min", LimitSide::Max => "max" },
            "value_deg": round(l.value.to_degrees(), 3),
        })).collect::<Vec<_>>(),
    })
}

/// The file's priority as the IK's.
fn ik_priority(p: spec::Priority) -> Priority {
    match p {
        spec::Priority::Pose => Priority::Pose,
        spec::Priority::Position => Priority::PositionFirst,
        spec::Priority::Orientation => Priority::OrientationFirst,
    }
}

/// Characteristic length scaling the angular rows of the pose Jacobian [m]: the pose
/// fault-tolerance measure is in m/rad throughout.
const POSE_LENGTH_M: f64 = 0.5;

/// The angle the static analysis locks the failed joint at [rad]: its initial angle when the
/// file brings it back there (the paper), else the file's `braked_deg`, else its angle at the
/// operating point (where the fault finds it).
fn static_lock_angle(scn: &Scenario, joint: usize) -> Result<f64> {
    let policy = scn.file.accommodation.as_ref();
    Ok(match policy.map(|p| (p.lock_at, p.braked_deg)) {
        None | Some((LockAt::Initial, _)) => scn.q0()[joint],
        Some((LockAt::WhereBraked, Some(d))) => d.to_radians(),
        Some((LockAt::WhereBraked, None)) => healthy_q(scn)
            .context("lock_at where-braked needs the operating point (target q_deg)")?[joint],
    })
}

/// The static lock of the analysis: the failed joint at [`static_lock_angle`].
struct Setup<'a> {
    chain: &'a ftarm_kinematics::Chain,
    target: Target,
    joint: usize,
    lock: Lock,
    ik: LockedIk,
}

/// Runs the scenario: the static lock, each priority's locked-joint IK, the exact pose, the
/// file's priority, the pose fault tolerance, the closed form, the figure, then the end-to-end
/// run.
pub fn run(scn: &Scenario, ro: &RunOptions) -> Result<Outputs> {
    let setup = setup(scn)?;
    let mut out = Outputs::new(&scn.file.name, scn.file.kind.as_str(), ro.render);
    put_setup(&setup, &mut out);
    let sols = solve_each_priority(&setup, &mut out)?;
    let pose = setup.ik.solve(&pose_request(scn, &setup));
    file_priority(scn, &setup, &mut out)?;
    pose_fault_tolerance(scn, setup.chain, &mut out)?;
    out.summary.put(
        "pose",
        match &pose {
            Ok(s) => json!({"reachable": true, "solution": solution_json(s)}),
            Err(e) => json!({"reachable": false, "reason": e.to_string()}),
        },
        "",
    );
    closed_form(&setup, &mut out)?;
    configurations_figure(scn, &setup, &sols, &mut out)?;
    end_to_end_or_why_not(scn, &mut out)?;
    Ok(out)
}

/// The static analysis alone (no figure, no end-to-end run): the locked-joint IK of the
/// scenario's target under orientation-first and then position-first priority, as
/// (position error [m], orientation error [rad]) each. For [`crate::sensitivity`].
pub(crate) fn static_errors(scn: &Scenario) -> Result<[(f64, f64); 2]> {
    let s = setup(scn)?;
    let solve = |priority| {
        s.ik.solve(&LockedIkRequest::new(s.target, s.lock, priority))
            .map(|sol| (sol.position_error, sol.orientation_error))
            .with_context(|| format!("locked-joint IK, {}", priority.name()))
    };
    Ok([
        solve(Priority::OrientationFirst)?,
        solve(Priority::PositionFirst)?,
    ])
}

/// The target, the failed joint, its static lock (checked against its limits) and the IK.
fn setup(scn: &Scenario) -> Result<Setup<'_>> {
    let chain = scn.robot.chain();
    let target = target(scn)?;
    let joint = failed_joint(scn)?;
    let lock = Lock {
        joint,
        angle: static_lock_angle(scn, joint)?,
    };
    lock.check_in(chain).context("the static lock")?;
    let ik = LockedIk::new(chain, LockedIkOptions::default()).context("locked-joint IK")?;
    Ok(Setup {
        chain,
        target,
        joint,
        lock,
        ik,
    })
}

/// The lock and the target in the summary.
fn put_setup(s: &Setup, out: &mut Outputs) {
    out.summary.put("locked_joint", s.joint + 1, "1");
    out.summary
        .put("lock_angle", round(s.lock.angle.to_degrees(), 4), "deg");
    out.summary.put(
        "target_position",
        round_all(s.target.position.as_slice(), 5),
        "m",
    );
}

/// The locked-joint IK under orientation-first and position-first priority, said and put.
fn solve_each_priority(
    s: &Setup,
    out: &mut Outputs,
) -> Result<Vec<(&'static str, LockedIkSolution)>> {
    let mut sols = Vec::new();
    for (key, priority) in [
        ("orientation_first", Priority::OrientationFirst),
        ("position_first", Priority::PositionFirst),
    ] {
        let sol =
            s.ik.solve(&LockedIkRequest::new(s.target, s.lock, priority))
                .with_context(|| format!("locked-joint IK, {}", priority.name()))?;
        out.say(format!(
            "{:>18}: θ = {}, position error {:.1} mm, orientation error {:.2}°, met: {:?}",
            key.replace('_', " "),
            arm::angles_text(&sol.q),
            sol.position_error * 1e3,
            sol.orientation_error.to_degrees(),
            sol.met
        ));
        out.summary.put(key, solution_json(&sol), "see field names");
        sols.push((key, sol));
    }
    Ok(sols)
}

/// The exact pose's request, started from the healthy configuration with the joint locked.
fn pose_request(scn: &Scenario, s: &Setup) -> LockedIkRequest {
    LockedIkRequest {
        start: healthy_q(scn).map(|mut q| {
            q[s.joint] = s.lock.angle;
            q
        }),
        ..LockedIkRequest::new(s.target, s.lock, Priority::Pose)
    }
}

/// The file's own priority, when it asks for the exact pose: kept, or the fallback's, and why.
fn file_priority(scn: &Scenario, s: &Setup, out: &mut Outputs) -> Result<()> {
    let Some(policy) = scn.file.accommodation.as_ref() else {
        return Ok(());
    };
    if policy.priority != spec::Priority::Pose {
        return Ok(());
    }
    let fallback = ik_priority(policy.fallback.unwrap_or(spec::Priority::Position));
    let acc =
        s.ik.solve_or_fall_back(&pose_request(scn, s), fallback)
            .context("locked-joint IK, the file's priority")?;
    out.say(if acc.pose_reached {
        "    the file's priority: the exact pose, kept".to_string()
    } else {
        format!(
            "    the file's priority: the exact pose is out of reach, fell back to {} ({:.1} mm, {:.2}° left)",
            acc.priority.name(),
            acc.solution.position_error * 1e3,
            acc.solution.orientation_error.to_degrees()
        )
    });
    out.summary.put(
        "accommodated",
        json!({
            "pose_reached": acc.pose_reached,
            "priority": acc.priority.name(),
            "solution": solution_json(&acc.solution),
            "pose_refused": acc.pose_refused.map(|e| e.to_string()),
        }),
        "",
    );
    Ok(())
}

/// Where the healthy arm spans the pose (n ≥ 6): which single locks keep every pose direction
/// at the operating point (σ₆ of the Jacobian without that joint's column).
fn pose_fault_tolerance(
    scn: &Scenario,
    chain: &ftarm_kinematics::Chain,
    out: &mut Outputs,
) -> Result<()> {
    if chain.dof() < 6 {
        return Ok(());
    }
    let Some(qe) = healthy_q(scn) else {
        return Ok(());
    };
    let ft = fault_tolerance(
        chain,
        &qe,
        TaskSpace::Pose {
            length: POSE_LENGTH_M,
        },
    )?;
    out.summary.put(
        "pose_fault_tolerance",
        json!({
            "length_m": POSE_LENGTH_M,
            "sigma6_per_joint": round_all(&ft.per_joint, 5),
            "keeps_pose_per_joint": ft.keeps_task(1e-6),
            "sigma6_healthy": round(ft.sigma_min_healthy, 5),
        }),
        "m/rad; joint k's entry: the arm with joint k locked",
    );
    Ok(())
}

/// The closed form of eq. 8, when the chain is the paper's 5R arm.
fn closed_form(s: &Setup, out: &mut Outputs) -> Result<()> {
    let Ok(a) = Arm5R::from_chain(s.chain) else {
        return Ok(());
    };
    let mut cf = serde_json::Map::new();
    for (key, priority) in [
        ("orientation_first", Priority::OrientationFirst),
        ("position_first", Priority::PositionFirst),
    ] {
        let c = a.solve_locked(&s.target, s.lock, priority)?;
        cf.insert(
            key.into(),
            json!({
                "q_deg": round_all(&c.q.map(f64::to_degrees), 3),
                "position_error_m": round(c.position_error, 6),
                "orientation_error_deg": round(c.orientation_error.to_degrees(), 4),
                "optimal": c.optimal,
            }),
        );
    }
    out.summary
        .put("closed_form", Value::Object(cf), "see field names");
    Ok(())
}

/// The postures drawn: the healthy arm at θe, then each priority's solution.
fn drawn_postures<'a>(
    healthy: &'a Option<Vec<f64>>,
    sols: &'a [(&'static str, LockedIkSolution)],
) -> Vec<arm::Drawn<'a>> {
    let mut drawn: Vec<arm::Drawn> = Vec::new();
    if let Some(qe) = healthy {
        drawn.push(arm::Drawn {
            q: qe,
            label: format!("healthy arm at θe = {}", arm::angles_text(qe)),
            color: plot::COLORS[7],
            stroke: Stroke::Dashed,
        });
    }
    for ((key, s), (color, stroke)) in sols.iter().zip([
        (plot::COLORS[0], Stroke::Solid),
        (plot::COLORS[1], Stroke::Dashed),
    ]) {
        drawn.push(arm::Drawn {
            q: &s.q,
            label: format!(
                "{}: {} ({:.0} mm off)",
                key.replace('_', " "),
                arm::angles_text(&s.q),
                s.position_error * 1e3
            ),
            color,
            stroke,
        });
    }
    drawn
}

/// `configurations.svg` (Fig. 9): stick figures in the arm's plane, or top and side views for
/// an arm whose joints leave it.
fn configurations_figure(
    scn: &Scenario,
    s: &Setup,
    sols: &[(&'static str, LockedIkSolution)],
    out: &mut Outputs,
) -> Result<()> {
    let healthy = healthy_q(scn);
    let drawn = drawn_postures(&healthy, sols);
    let fig_title = format!(
        "Joint {} locked at {:.0}° (§5.1, Fig. 9): alternative configurations",
        s.joint + 1,
        s.lock.angle.to_degrees()
    );
    let qs: Vec<&[f64]> = drawn.iter().map(|d| d.q).collect();
    match arm::leaves_plane(s.chain, &qs)? {
        None => in_plane_figure(s, &fig_title, &drawn, out),
        Some(off) => views_figure(s, &fig_title, &drawn, off, out),
    }
}

/// The target's legend entry.
fn target_label(p: &Vector3<f64>) -> String {
    format!("target P = ({:.3}, {:.3}, {:.3}) m", p.x, p.y, p.z)
}

/// The paper's figure: stick figures in the vertical plane of joint 1.
fn in_plane_figure(
    s: &Setup,
    fig_title: &str,
    drawn: &[arm::Drawn],
    out: &mut Outputs,
) -> Result<()> {
    let p = s.target.position;
    out.svg(
        "configurations.svg",
        "§5.1 / Fig. 9: joint 3 locked, the alternative configurations for the operating point",
        || {
            let postures = drawn
                .iter()
                .map(|d| arm::posture(s.chain, d.q, d.label.clone(), d.color, d.stroke))
                .collect::<Result<Vec<_>>>()?;
            let (s1, c1) = ftarm_accommodation::arm_plane_azimuth(&p).sin_cos();
            plot::stick_figures(
                fig_title,
                &postures,
                &[Cross {
                    label: target_label(&p),
                    at: (p.x * c1 + p.y * s1, p.z),
                    color: plot::COLORS[3],
                }],
            )
        },
    )
}

/// A 6R/7R arm's joints leave the vertical plane of joint 1, where the paper's figure draws:
/// top and side views of the joint origins (FK) instead, and the summary says so.
fn views_figure(
    s: &Setup,
    fig_title: &str,
    drawn: &[arm::Drawn],
    off: f64,
    out: &mut Outputs,
) -> Result<()> {
    let p = s.target.position;
    let how = format!(
        "top (x, y) and side (x, z) views of the joint origins from FK: the joints leave the vertical plane of joint 1 by up to {:.0} mm, so the paper's in-plane stick figure would misdraw this arm",
        off * 1e3
    );
    out.say(format!("configurations figure: {how}"));
    out.summary.put("configurations_figure", &how, "");
    out.svg(
        "configurations.svg",
        &format!(
            "§5.1 / Fig. 9 for this arm: joint {} locked, the alternative configurations, top and side views",
            s.joint + 1
        ),
        || {
            arm::views_svg(
                s.chain,
                fig_title,
                drawn,
                &[arm::Mark {
                    label: target_label(&p),
                    at: p,
                    color: plot::COLORS[3],
                }],
            )
        },
    )
}

/// The end-to-end run when every joint has motor data; else the summary says why not.
fn end_to_end_or_why_not(scn: &Scenario, out: &mut Outputs) -> Result<()> {
    let missing: Vec<String> = (0..scn.robot.dof())
        .filter(|&j| scn.robot.actuator(j).is_none())
        .map(|j| (j + 1).to_string())
        .collect();
    if missing.is_empty() {
        return end_to_end(scn, out);
    }
    // No motor data, no simulation: the kinematic accommodation above is all there is.
    let why = format!(
        "the robot file has no actuator data for joint(s) {}: the end-to-end run (detection, brake, reduced controller) needs the motors",
        missing.join(", ")
    );
    out.say(format!("end to end: skipped, {why}"));
    out.summary.put("end_to_end", json!({ "skipped": why }), "");
    Ok(())
}

/// The end-to-end run's options from the file: its fault, lock policy and priorities.
fn end_to_end_options(scn: &Scenario) -> Result<ScenarioOptions> {
    let f = scn
        .file
        .faults
        .first()
        .context("accommodation needs a fault")?;
    let policy = scn
        .file
        .accommodation
        .as_ref()
        .context("accommodation policy missing")?;
    let joint = f.model.joint();
    let q0 = scn.q0();
    let mut opts = ScenarioOptions {
        q0: Some(q0.clone()),
        q_e: healthy_q(scn),
        fault: crate::faults::to_dynamics(&f.model, f.onset_s)?,
        lock_mode: match policy.lock_at {
            LockAt::Initial => LockMode::Original { angle: q0[joint] },
            LockAt::WhereBraked => LockMode::WhereBraked,
        },
        fallback: ik_priority(policy.fallback.unwrap_or(spec::Priority::Position)),
        priority: ik_priority(policy.priority),
        act_on_isolation: policy.act_on == Some(spec::ActOn::Isolation),
        ..ScenarioOptions::default()
    };
    opts.brake_capacity = policy.brake_capacity_nm;
    if let Some(h) = scn.file.step_s {
        opts.design.dt = h;
    }
    Ok(opts)
}

/// The end-to-end run, run again with the settling time that makes it last the file's
/// `duration_s`: the run's phases fix when the reconfigured move ends, the file's duration sets
/// how long it settles after that (the phases before do not depend on it).
fn end_to_end_run(scn: &Scenario) -> Result<ScenarioRun> {
    let mut opts = end_to_end_options(scn)?;
    let mut run = crate::end_to_end::run(&scn.robot, &opts).context("end-to-end accommodation")?;
    if let Some(d) = scn.file.duration_s {
        let move_end = run.report.trajectory_start_s + run.report.trajectory_duration_s;
        if d <= move_end {
            bail!("duration_s = {d} s ends before the reconfigured move does (at {move_end:.3} s)");
        }
        if (run.report.duration_s - d).abs() > 0.5 * opts.design.dt {
            opts.settle_time = d - move_end;
            run = crate::end_to_end::run(&scn.robot, &opts).context("end-to-end accommodation")?;
        }
    }
    Ok(run)
}

/// The end-to-end run of §5 (see the module docs), its summary figures and plots.
fn end_to_end(scn: &Scenario, out: &mut Outputs) -> Result<()> {
    let run = end_to_end_run(scn)?;
    let lock_at = scn.file.accommodation.as_ref().map(|p| p.lock_at);
    say_end_to_end(&run.report, lock_at, out);
    put_end_to_end(&run.report, out)?;
    out.csv("timeseries.csv", || run.series.table())?;
    let marks = marks(&run);
    angles_plot(scn, &run, &marks, out)?;
    voltages_plot(scn, &run, &marks, out)?;
    tool_error_plot(&run, &marks, out)
}

/// The run's two headline lines: the chain of events, then the reconfigured arm.
fn say_end_to_end(r: &ScenarioReport, lock_at: Option<LockAt>, out: &mut Outputs) {
    out.say(format!(
        "end to end: {} at {} s, alarm at {:.3} s ({} channel, joint {}), power cut, joint {} braked to {:.2}° by {:.3} s, locked at {:.2}°{}",
        r.fault,
        r.fault_onset_s,
        r.detection.time_s,
        r.detection.channel,
        r.detection.joint,
        r.locked_joint,
        r.braking_angle_deg,
        r.stopped_s,
        r.lock_angle_deg,
        match lock_at {
            Some(LockAt::WhereBraked) => " (where the brake stopped it)",
            _ =>
                " (brought back during the maintenance stop, which the simulation makes instantaneous)",
        }
    ));
    out.say(format!(
        "reconfigured: reduced controller ({} states), move from {:.2} s for {:.2} s, task resumed {}, final tool error {:.1} mm and {:.2}°, limits {}",
        r.reduced_states,
        r.trajectory_start_s,
        r.trajectory_duration_s,
        r.task_resumed_s
            .map_or("never".into(), |t| format!("at {t:.2} s")),
        r.final_position_error_m * 1e3,
        r.final_orientation_error_rad.to_degrees(),
        if r.limits_respected {
            "respected"
        } else {
            "VIOLATED"
        }
    ));
}

/// Flat figures for the report (Fig. 9), then the whole report.
fn put_end_to_end(r: &ScenarioReport, out: &mut Outputs) -> Result<()> {
    out.summary
        .put("detection_time", round(r.detection.time_s, 4), "s");
    out.summary
        .put("braking_angle", round(r.braking_angle_deg, 3), "deg");
    out.summary
        .put("end_lock_angle", round(r.lock_angle_deg, 3), "deg");
    out.summary.put(
        "task_resumed_time",
        r.task_resumed_s.map(|t| round(t, 3)),
        "s",
    );
    out.summary
        .put("final_q_deg", round_all(&r.final_q_deg, 3), "deg");
    out.summary.put(
        "final_position_error_m",
        round(r.final_position_error_m, 6),
        "m",
    );
    out.summary.put(
        "final_orientation_error_deg",
        round(r.final_orientation_error_rad.to_degrees(), 4),
        "deg",
    );
    out.summary.put("limits_respected", r.limits_respected, "");
    out.summary.put(
        "end_to_end",
        serde_json::to_value(r).context("end-to-end report")?,
        "degrees and seconds as the field names say",
    );
    Ok(())
}

/// `end_to_end_angles.svg`: the joint angles and the reference through the run.
fn angles_plot(scn: &Scenario, run: &ScenarioRun, marks: &[Mark], out: &mut Outputs) -> Result<()> {
    let (s, r, n) = (&run.series, &run.report, scn.robot.dof());
    out.svg(
        "end_to_end_angles.svg",
        "Fig. 9 end to end: joint angles θ and the reference through the fault, the braking, the hold and the move to the alternative configuration",
        || {
            let curves = [
                Curve {
                    quantity: Quantity { name: "theta", unit: "deg", rows: &s.q, scale: DEG },
                    label: "θ{j}".into(),
                    color: None,
                    stroke: Stroke::Solid,
                },
                Curve {
                    quantity: Quantity { name: "theta_ref", unit: "deg", rows: &s.q_ref, scale: DEG },
                    label: "reference".into(),
                    color: Some(RGBColor(0, 0, 0)),
                    stroke: Stroke::Thin,
                },
            ];
            let mut panels = series::joint_panels(&s.t, &curves, n, "θ", "deg");
            for p in panels.iter_mut() {
                p.vlines = marks.to_vec();
                p.y_min_span = 2.0;
            }
            plot::time_series(
                &format!("{} → joint {} braked and locked → reconfigured arm", r.fault, r.locked_joint),
                "time t [s]",
                &panels,
            )
        },
    )
}

/// `end_to_end_voltages.svg`: the commanded motor voltages.
fn voltages_plot(
    scn: &Scenario,
    run: &ScenarioRun,
    marks: &[Mark],
    out: &mut Outputs,
) -> Result<()> {
    let s = &run.series;
    out.svg(
        "end_to_end_voltages.svg",
        "Commanded motor voltages: the failed joint's power is cut at the alarm; the reduced controller drives the others",
        || {
            let panel = series::voltage_panel(
                &s.t,
                &s.v_command,
                scn.robot.dof(),
                "commanded to each amplifier",
                " commanded",
                None,
                marks.to_vec(),
            );
            plot::time_series("Commanded voltages", "time t [s]", &[panel])
        },
    )
}

/// `tool_error.svg`: the tool's distance from the target pose, position and orientation.
fn tool_error_plot(run: &ScenarioRun, marks: &[Mark], out: &mut Outputs) -> Result<()> {
    let s = &run.series;
    let pos_err: Vec<Vec<f64>> = s.position_error.iter().map(|e| vec![e * 1e3]).collect();
    let ori_err: Vec<Vec<f64>> = s
        .orientation_error
        .iter()
        .map(|e| vec![e.to_degrees()])
        .collect();
    out.svg(
        "tool_error.svg",
        "The tool's distance from the target pose through the run: the task resumes when the arm reaches the alternative configuration",
        || {
            let panel = |title: &str, y: &str, rows: &[Vec<f64>], label: &str| plot::Panel {
                title: title.into(),
                y_label: y.into(),
                series: vec![plot::Series::solid(
                    label,
                    series::decimate(
                        s.t.iter().zip(rows).map(|(&t, r)| (t, r[0])).collect(),
                        2000,
                    ),
                    plot::COLORS[0],
                )],
                vlines: marks.to_vec(),
                ..Default::default()
            };
            plot::time_series(
                "Tool error with respect to the operating point's pose",
                "time t [s]",
                &[
                    panel("position", "position error [mm]", &pos_err, "‖p − p*‖"),
                    panel("orientation", "orientation error [deg]", &ori_err, "rotation angle to R*"),
                ],
            )
        },
    )
}

/// Vertical marks of the run's events: fault, alarm, brake, trajectory start, task resumed.
fn marks(run: &ScenarioRun) -> Vec<Mark> {
    let r = &run.report;
    let mut m = vec![
        Mark::new(
            format!("fault at {} s", r.fault_onset_s),
            r.fault_onset_s,
            RGBColor(0, 0, 0),
        ),
        Mark::new(
            format!("alarm, power cut at {:.3} s", r.detection.time_s),
            r.detection.time_s,
            plot::COLORS[3],
        ),
        Mark::new(
            format!("joint {} stopped at {:.2} s", r.locked_joint, r.stopped_s),
            r.stopped_s,
            plot::COLORS[7],
        ),
        Mark::new(
            format!("move starts at {:.2} s", r.trajectory_start_s),
            r.trajectory_start_s,
            plot::COLORS[2],
        ),
    ];
    if let Some(t) = r.task_resumed_s {
        m.push(Mark::new(
            format!("task resumed at {t:.2} s"),
            t,
            plot::COLORS[1],
        ));
    }
    m
}
