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
//! The end-to-end run ([`end_to_end`], on the accommodation crate's fault-tolerant supervisor)
//! then simulates
//! what the paper only draws: the move to θe, the fault, its detection by the fdi monitor, the
//! power cut that engages the failed joint's brake, the lock (where braked, or brought back
//! during maintenance, as the file's `lock_at` says), the controller redesigned for the reduced
//! arm and the planned move to the alternative configuration. It writes `timeseries.csv`, its
//! figures under `end_to_end` in the summary, and plots of the angles, voltages and tool error.

mod end_to_end;

pub use end_to_end::{ScenarioOptions, ScenarioRun};

use super::RunOptions;
use super::arm;
use super::output::{Outputs, round, round_all};
use super::plot::{self, Mark, Stroke, Target as Cross};
use super::series::{self, Curve, DEG, Quantity};
use super::spec::{self, LockAt, Scenario};
use anyhow::{Context, Result, bail};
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

/// Runs the scenario.
pub fn run(scn: &Scenario, ro: &RunOptions) -> Result<Outputs> {
    let chain = scn.robot.chain();
    let target = target(scn)?;
    let joint = failed_joint(scn)?;
    let lock = Lock {
        joint,
        angle: static_lock_angle(scn, joint)?,
    };
    lock.check_in(chain).context("the static lock")?;
    let ik = LockedIk::new(chain, LockedIkOptions::default()).context("locked-joint IK")?;
    let mut out = Outputs::new(&scn.file.name, scn.file.kind.as_str(), ro.render);
    out.summary.put("locked_joint", joint + 1, "1");
    out.summary
        .put("lock_angle", round(lock.angle.to_degrees(), 4), "deg");
    out.summary.put(
        "target_position",
        round_all(target.position.as_slice(), 5),
        "m",
    );
    let mut sols = Vec::new();
    for (key, priority) in [
        ("orientation_first", Priority::OrientationFirst),
        ("position_first", Priority::PositionFirst),
    ] {
        let s = ik
            .solve(&LockedIkRequest::new(target, lock, priority))
            .with_context(|| format!("locked-joint IK, {}", priority.name()))?;
        out.say(format!(
            "{:>18}: θ = {}, position error {:.1} mm, orientation error {:.2}°, met: {:?}",
            key.replace('_', " "),
            arm::angles_text(&s.q),
            s.position_error * 1e3,
            s.orientation_error.to_degrees(),
            s.met
        ));
        out.summary.put(key, solution_json(&s), "see field names");
        sols.push((key, s));
    }
    // The exact pose: reachable or a typed error with the best errors.
    let pose = ik.solve(&LockedIkRequest {
        start: healthy_q(scn).map(|mut q| {
            q[joint] = lock.angle;
            q
        }),
        ..LockedIkRequest::new(target, lock, Priority::Pose)
    });
    // The file's own priority, when it asks for the exact pose: kept, or the fallback's, and
    // why.
    if let Some(policy) = scn.file.accommodation.as_ref()
        && policy.priority == spec::Priority::Pose
    {
        let fallback = ik_priority(policy.fallback.unwrap_or(spec::Priority::Position));
        let req = LockedIkRequest {
            start: healthy_q(scn).map(|mut q| {
                q[joint] = lock.angle;
                q
            }),
            ..LockedIkRequest::new(target, lock, Priority::Pose)
        };
        let acc = ik
            .solve_or_fall_back(&req, fallback)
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
    }
    // Where the healthy arm spans the pose (n ≥ 6): which single locks keep every pose
    // direction at the operating point (σ₆ of the Jacobian without that joint's column).
    if chain.dof() >= 6
        && let Some(qe) = healthy_q(scn)
    {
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
    }
    out.summary.put(
        "pose",
        match &pose {
            Ok(s) => json!({"reachable": true, "solution": solution_json(s)}),
            Err(e) => json!({"reachable": false, "reason": e.to_string()}),
        },
        "",
    );
    // The closed form of eq. 8, when the chain is the paper's 5R arm.
    if let Ok(a) = Arm5R::from_chain(chain) {
        let mut cf = serde_json::Map::new();
        for (key, priority) in [
            ("orientation_first", Priority::OrientationFirst),
            ("position_first", Priority::PositionFirst),
        ] {
            let c = a.solve_locked(&target, lock, priority)?;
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
    }

    // The postures drawn: the healthy arm at θe, then each priority's solution.
    let healthy = healthy_q(scn);
    let mut drawn: Vec<arm::Drawn> = Vec::new();
    if let Some(qe) = &healthy {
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
    let fig_title = format!(
        "Joint {} locked at {:.0}° (§5.1, Fig. 9): alternative configurations",
        joint + 1,
        lock.angle.to_degrees()
    );
    let p = target.position;
    let target_label = format!("target P = ({:.3}, {:.3}, {:.3}) m", p.x, p.y, p.z);
    let qs: Vec<&[f64]> = drawn.iter().map(|d| d.q).collect();
    match arm::leaves_plane(chain, &qs)? {
        None => out.svg(
            "configurations.svg",
            "§5.1 / Fig. 9: joint 3 locked, the alternative configurations for the operating point",
            || {
                let postures = drawn
                    .iter()
                    .map(|d| arm::posture(chain, d.q, d.label.clone(), d.color, d.stroke))
                    .collect::<Result<Vec<_>>>()?;
                let (s1, c1) = ftarm_accommodation::arm_plane_azimuth(&p).sin_cos();
                plot::stick_figures(
                    &fig_title,
                    &postures,
                    &[Cross {
                        label: target_label.clone(),
                        at: (p.x * c1 + p.y * s1, p.z),
                        color: plot::COLORS[3],
                    }],
                )
            },
        )?,
        Some(off) => {
            // A 6R/7R arm's joints leave the vertical plane of joint 1, where the paper's
            // figure draws: top and side views of the joint origins (FK) instead.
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
                    joint + 1
                ),
                || {
                    arm::views_svg(
                        chain,
                        &fig_title,
                        &drawn,
                        &[arm::Mark {
                            label: target_label.clone(),
                            at: p,
                            color: plot::COLORS[3],
                        }],
                    )
                },
            )?
        }
    }
    let missing: Vec<String> = (0..chain.dof())
        .filter(|&j| scn.robot.actuator(j).is_none())
        .map(|j| (j + 1).to_string())
        .collect();
    if missing.is_empty() {
        end_to_end(scn, &mut out)?;
    } else {
        // No motor data, no simulation: the kinematic accommodation above is all there is.
        let why = format!(
            "the robot file has no actuator data for joint(s) {}: the end-to-end run (detection, brake, reduced controller) needs the motors",
            missing.join(", ")
        );
        out.say(format!("end to end: skipped, {why}"));
        out.summary.put("end_to_end", json!({ "skipped": why }), "");
    }
    Ok(out)
}

/// The end-to-end run of §5 (see the module docs), its summary figures and plots.
fn end_to_end(scn: &Scenario, out: &mut Outputs) -> Result<()> {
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
    let opts = ScenarioOptions {
        q0: Some(q0.clone()),
        q_e: healthy_q(scn),
        fault: super::faults::to_dynamics(&f.model, f.onset_s)?,
        lock_mode: match policy.lock_at {
            LockAt::Initial => LockMode::Original { angle: q0[joint] },
            LockAt::WhereBraked => LockMode::WhereBraked,
        },
        fallback: ik_priority(policy.fallback.unwrap_or(spec::Priority::Position)),
        priority: ik_priority(policy.priority),
        act_on_isolation: policy.act_on == Some(spec::ActOn::Isolation),
        ..ScenarioOptions::default()
    };
    let mut opts = opts;
    opts.brake_capacity = policy.brake_capacity_nm;
    if let Some(h) = scn.file.step_s {
        opts.design.dt = h;
    }
    let mut run = end_to_end::run(&scn.robot, &opts).context("end-to-end accommodation")?;
    // The run's phases fix when the reconfigured move ends; the file's duration_s sets how
    // long it settles after that (the phases before do not depend on it).
    if let Some(d) = scn.file.duration_s {
        let move_end = run.report.trajectory_start_s + run.report.trajectory_duration_s;
        if d <= move_end {
            bail!("duration_s = {d} s ends before the reconfigured move does (at {move_end:.3} s)");
        }
        if (run.report.duration_s - d).abs() > 0.5 * opts.design.dt {
            opts.settle_time = d - move_end;
            run = end_to_end::run(&scn.robot, &opts).context("end-to-end accommodation")?;
        }
    }
    let r = &run.report;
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
        match policy.lock_at {
            LockAt::Initial =>
                " (brought back during the maintenance stop, which the simulation makes instantaneous)",
            LockAt::WhereBraked => " (where the brake stopped it)",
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
    // Flat figures for the report (Fig. 9), then the whole report.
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
        .put("final_q", round_all(&r.final_q_deg, 3), "deg");
    out.summary.put(
        "final_position_error",
        round(r.final_position_error_m, 6),
        "m",
    );
    out.summary.put(
        "final_orientation_error",
        round(r.final_orientation_error_rad.to_degrees(), 4),
        "deg",
    );
    out.summary.put("limits_respected", r.limits_respected, "");
    out.summary.put(
        "end_to_end",
        serde_json::to_value(r).context("end-to-end report")?,
        "degrees and seconds as the field names say",
    );
    let s = &run.series;
    out.text("timeseries.csv", || s.to_csv(true));
    let marks = marks(&run);
    let n = scn.robot.dof();
    let pos_err: Vec<Vec<f64>> = s.position_error.iter().map(|e| vec![e * 1e3]).collect();
    let ori_err: Vec<Vec<f64>> = s
        .orientation_error
        .iter()
        .map(|e| vec![e.to_degrees()])
        .collect();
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
                p.vlines = marks.clone();
                p.y_min_span = 2.0;
            }
            plot::time_series(
                &format!("{} → joint {} braked and locked → reconfigured arm", r.fault, r.locked_joint),
                "time t [s]",
                &panels,
            )
        },
    )?;
    out.svg(
        "end_to_end_voltages.svg",
        "Commanded motor voltages: the failed joint's power is cut at the alarm; the reduced controller drives the others",
        || {
            let panel = series::voltage_panel(
                &s.t,
                &s.v_command,
                n,
                "commanded to each amplifier",
                " commanded",
                None,
                marks.clone(),
            );
            plot::time_series("Commanded voltages", "time t [s]", &[panel])
        },
    )?;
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
                vlines: marks.clone(),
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
    )?;
    Ok(())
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
