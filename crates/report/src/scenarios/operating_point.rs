//! Scenario `operating-point` (§4.1–4.2, Fig. 5): the operating point θe from the IK of §4.1
//! (or given in joints), the linearised model, pole placement and observer, and the closed-loop
//! move of the nonlinear arm from θ0 to θe — all by the control crate.

use crate::RunOptions;
use crate::arm;
use crate::error::{Context, Result, bail};
use crate::output::{Outputs, round, round_all};
use crate::plot::{self, Mark, Stroke, Target as Cross};
use crate::series::{self, Curve, DEG, Quantity};
use crate::spec::{Method as SpecMethod, ObserverMethod, Scenario};
use ftarm_control::scenario::{ScenarioOptions, ScenarioRun, Target};
use ftarm_control::{
    Arm, IntegralChoice, IntegralOptions, KalmanWeights, LqrWeights, Method, Series,
    operating_point_scenario,
};
use nalgebra::Complex;
use serde_json::json;

/// The target of the scenario file: joint angles, a tool pose (numeric IK, any arm) or a
/// position with pitch and yaw (the closed-form IK of the paper's 5R arm). Every kind that moves
/// the arm requires one (spec validation), so there is no default target.
pub fn target(scn: &Scenario) -> Result<Target> {
    let t = scn
        .file
        .target
        .as_ref()
        .context("the scenario has no target")?;
    Ok(match (&t.q_deg, &t.position_m, t.pose()) {
        (Some(q), _, _) => Target::Joints(q.iter().map(|d| d.to_radians()).collect()),
        (None, Some(_), Some(pose)) => Target::Pose(pose),
        (None, Some(p), None) => Target::Cartesian {
            p: *p,
            pitch: t.pitch_deg.unwrap_or(0.0).to_radians(),
            yaw: t.yaw_deg.unwrap_or(0.0).to_radians(),
        },
        (None, None, _) => bail!("target: give either q_deg or position_m"),
    })
}

/// The control crate's scenario options from the scenario file.
pub fn control_options(scn: &Scenario) -> Result<ScenarioOptions> {
    let f = &scn.file;
    let mut o = ScenarioOptions::new(scn.q0(), target(scn)?);
    o.duration = scn.duration();
    if let Some(h) = f.step_s {
        o.design.dt = h;
    }
    if let Some(h) = f.output_step_s {
        o.record_every = ((h / o.design.dt).round() as usize).max(1);
    }
    if let Some(c) = &f.controller {
        if let Some(p) = &c.poles {
            o.design.controller_poles = p
                .iter()
                .flat_map(|pair| pair.map(|r| Complex::new(r, 0.0)))
                .collect();
        }
        if let Some(s) = c.observer_speedup {
            o.design.observer_factor = s;
        }
        if let Some(m) = c.method {
            o.design.method = match m {
                SpecMethod::Canonical => Method::Canonical,
                SpecMethod::Robust => Method::Robust,
                SpecMethod::Lqr => Method::Lqr,
            };
        }
        let n = scn.q0().len();
        o.design.lqr = match (&c.q_diag, &c.r_diag, &c.bryson) {
            (Some(q), Some(r), _) => Some(LqrWeights::diagonal(q, r)?),
            // Bryson's rule: positions weighted by 1/θ_max², speeds by 1/θ̇_max² (0 when not
            // given), inputs by 1/v_max².
            (_, _, Some(b)) => {
                let speed = b
                    .max_joint_speed_deg_s
                    .map_or(f64::INFINITY, f64::to_radians);
                let mut x_max = vec![b.max_joint_error_deg.to_radians(); n];
                x_max.extend(std::iter::repeat_n(speed, n));
                Some(LqrWeights::bryson(&x_max, &vec![b.max_voltage_v; n])?)
            }
            _ => None,
        };
        if let Some(m) = c.observer {
            o.design.observer_method = match m {
                ObserverMethod::Canonical => Method::Canonical,
                ObserverMethod::Robust => Method::Robust,
                ObserverMethod::Kalman => Method::Kalman,
            };
        }
        if let (Some(w), Some(v)) = (&c.w_diag, &c.v_diag) {
            o.design.kalman = Some(KalmanWeights::diagonal(w, v)?);
        }
        // `true`: on; `false`: off; absent: the design's default (on where the poles are
        // derived).
        match c.integral {
            Some(true) => o.design.integral = IntegralChoice::On(IntegralOptions::default()),
            Some(false) => o.design.integral = IntegralChoice::Off,
            None => {}
        }
    }
    if let Some(d) = &f.detector
        && let Some(q) = d.quantise
    {
        o.loop_options.sim.quantize_encoders = q;
    }
    Ok(o)
}

/// Every recorded quantity of a closed-loop run as a CSV table (angles in degrees).
pub fn series_table(s: &Series, n: usize) -> crate::output::Table {
    series::table(
        &s.t,
        &[
            Quantity {
                name: "theta",
                unit: "deg",
                rows: &s.q,
                scale: DEG,
            },
            Quantity {
                name: "theta_hat",
                unit: "deg",
                rows: &s.theta_hat,
                scale: DEG,
            },
            Quantity {
                name: "residual",
                unit: "deg",
                rows: &s.residual,
                scale: DEG,
            },
            Quantity {
                name: "v_command",
                unit: "V",
                rows: &s.v_command,
                scale: 1.0,
            },
            Quantity {
                name: "v_applied",
                unit: "V",
                rows: &s.v_applied,
                scale: 1.0,
            },
        ],
        n,
    )
}

/// θ (solid) and θ̂ (dashed) per joint, with θe marked.
pub fn angle_plot(s: &Series, q_e_deg: &[f64], n: usize, title: &str) -> Result<String> {
    let curves = [
        Curve {
            quantity: Quantity {
                name: "theta",
                unit: "deg",
                rows: &s.q,
                scale: DEG,
            },
            label: "θ{j} (true)".into(),
            color: None,
            stroke: Stroke::Solid,
        },
        Curve {
            quantity: Quantity {
                name: "theta_hat",
                unit: "deg",
                rows: &s.theta_hat,
                scale: DEG,
            },
            label: "θ̂{j} (observer)".into(),
            color: Some(plotters::style::RGBColor(0, 0, 0)),
            stroke: Stroke::Thin,
        },
    ];
    let mut panels = series::joint_panels(&s.t, &curves, n, "θ", "deg");
    for (p, qe) in panels.iter_mut().zip(q_e_deg) {
        p.hlines
            .push(Mark::new(format!("θe = {qe:.1}°"), *qe, plot::COLORS[3]));
        p.y_min_span = 2.0;
    }
    plot::time_series(title, "time t [s]", &panels)
}

/// Applied voltage of every joint in one panel, with the amplifier range.
pub fn voltage_plot(s: &Series, limits: &[f64], n: usize, title: &str) -> Result<String> {
    let range = limits.iter().copied().fold(0.0_f64, f64::max);
    let panel = series::voltage_panel(
        &s.t,
        &s.v_applied,
        n,
        "applied to each motor (after saturation and faults)",
        "",
        Some(range),
        vec![],
    );
    plot::time_series(title, "time t [s]", &[panel])
}

/// The amplifier limits of the robot [V].
pub fn voltage_limits(scn: &Scenario) -> Vec<f64> {
    (0..scn.robot.dof())
        .map(|j| scn.robot.actuator(j).map_or(f64::NAN, |a| a.voltage_limit))
        .collect()
}

/// Runs the closed loop of the control crate for this scenario.
pub fn simulate(scn: &Scenario) -> Result<(Arm, ScenarioRun)> {
    let arm = Arm::new(scn.robot.clone()).context("building the controlled arm")?;
    let opts = control_options(scn)?;
    let run = operating_point_scenario(&arm, &opts).context("closed-loop simulation")?;
    Ok((arm, run))
}

/// Where the move ended against θe: the joint angles and the tool positions.
struct Ends {
    /// θe [rad].
    q_e: Vec<f64>,
    /// The last recorded angles [rad].
    q_end: Vec<f64>,
    /// The tool position at θe [m].
    p_e: nalgebra::Vector3<f64>,
}

/// Runs the scenario: the closed loop, its design and figures in the summary, the series and
/// the plots.
pub fn run(scn: &Scenario, ro: &RunOptions) -> Result<Outputs> {
    let (_arm, run) = simulate(scn)?;
    let mut out = Outputs::new(&scn.file.name, scn.file.kind.as_str(), ro.render);
    put_design(&run, &mut out);
    let ends = put_tool(scn, &run, &mut out)?;
    say_run(&run, &ends, &mut out);
    let (r, n) = (&run.report, scn.robot.dof());
    out.csv("timeseries.csv", || series_table(&run.series, n))?;
    let design_json = serde_json::to_string_pretty(
        &json!({"design": r.design, "implementation": r.implementation}),
    )?;
    out.text("design.json", || design_json);
    let title = "Closed-loop move θ0 → θe (§4.2): θ and the observer's θ̂";
    out.svg(
        "angles.svg",
        "Joint angles θ and estimates θ̂ during the move to the operating point",
        || angle_plot(&run.series, &r.q_e_deg, n, title),
    )?;
    out.svg("voltages.svg", "Motor voltages during the move", || {
        voltage_plot(
            &run.series,
            &voltage_limits(scn),
            n,
            "Applied motor voltages",
        )
    })?;
    posture_figure(scn, &ends, &mut out)?;
    Ok(out)
}

/// The operating point, the design and the closed loop's figures.
fn put_design(run: &ScenarioRun, out: &mut Outputs) {
    let r = &run.report;
    out.summary.put("q0", round_all(&r.q0_deg, 3), "deg");
    out.summary.put("q_e", round_all(&r.q_e_deg, 3), "deg");
    out.summary.put("v_e", round_all(&r.v_e, 4), "V");
    out.summary.put("source", &r.source, "");
    out.summary.put("method", r.design.method, "");
    out.summary
        .put("controller_poles", &r.design.controller_poles, "rad/s");
    out.summary
        .put("observer_poles", &r.design.observer_poles, "rad/s");
    out.summary.put("period", r.design.dt, "s");
    out.summary.put("coulomb_model", r.coulomb_model, "");
    out.summary
        .put("quantized_encoders", r.quantized_encoders, "");
    out.summary.put(
        "settling_time",
        r.settling_time_abs_s.map(|t| round(t, 4)),
        "s",
    );
    out.summary.put(
        "max_steady_state_error",
        round(r.max_steady_state_error_deg, 4),
        "deg",
    );
    out.summary.put(
        "coulomb_dead_band",
        r.coulomb_dead_band_deg.as_ref().map(|b| round_all(b, 4)),
        "deg",
    );
    // Only with integral action (the paper arm's files have none, and their summaries stay).
    if let (Some(int), Some(src)) = (&run.design.integral, run.design.integral_source) {
        out.summary.put(
            "integral",
            json!({"source": src, "band_deg": round(int.band.to_degrees(), 4)}),
            "see field names",
        );
    }
    out.summary
        .put("saturated_joints", &r.saturated_joints, "1");
    out.summary.put("joints", &r.joints, "see field names");
}

/// The tool's position at θe and at the end of the run, and the distance between them.
fn put_tool(scn: &Scenario, run: &ScenarioRun, out: &mut Outputs) -> Result<Ends> {
    let chain = scn.robot.chain();
    let q_end = run.series.q.last().cloned().unwrap_or_else(|| scn.q0());
    let q_e: Vec<f64> = run.report.q_e_deg.iter().map(|d| d.to_radians()).collect();
    let p_e = chain.forward(&q_e)?.translation.vector;
    let p_end = chain.forward(&q_end)?.translation.vector;
    out.summary.put("p_e", round_all(p_e.as_slice(), 5), "m");
    out.summary
        .put("p_end", round_all(p_end.as_slice(), 5), "m");
    out.summary
        .put("tool_error_end", round((p_end - p_e).norm(), 6), "m");
    Ok(Ends { q_e, q_end, p_e })
}

/// The headline: θe and where it came from, the settling, the dead band.
fn say_run(run: &ScenarioRun, ends: &Ends, out: &mut Outputs) {
    let r = &run.report;
    out.say(format!(
        "θe = {} from {:?}",
        arm::angles_text(&ends.q_e),
        source_name(&r.source)
    ));
    out.say(format!(
        "{}; largest steady-state error {:.3}°; saturated joints {:?}",
        r.settling_time_abs_s.map_or(
            "did not settle within 1° (static friction holds it further out)".into(),
            |t| format!("settled within 1° at {t:.3} s")
        ),
        r.max_steady_state_error_deg,
        r.saturated_joints
    ));
    if let Some(b) = &r.coulomb_dead_band_deg {
        out.say(format!(
            "Coulomb dead band (largest offset static friction can hold) {}°",
            b.iter()
                .map(|v| format!("{v:.3}"))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
}

/// `posture.svg` (Fig. 5): the start and the end of the run, in the plane of θ1, or top and
/// side views when the joints leave it (a 6R/7R arm).
fn posture_figure(scn: &Scenario, ends: &Ends, out: &mut Outputs) -> Result<()> {
    let chain = scn.robot.chain();
    let (q_e, q_end, p_e) = (&ends.q_e, &ends.q_end, ends.p_e);
    let q0 = scn.q0();
    let drawn = [
        arm::Drawn {
            q: &q0,
            label: format!("start θ0 = {}", arm::angles_text(&q0)),
            color: plot::COLORS[7],
            stroke: Stroke::Dashed,
        },
        arm::Drawn {
            q: q_end,
            label: format!("end of the run, θ = {}", arm::angles_text(q_end)),
            color: plot::COLORS[0],
            stroke: Stroke::Solid,
        },
    ];
    let target_label = format!("P = ({:.3}, {:.3}, {:.3}) m of θe", p_e.x, p_e.y, p_e.z);
    match arm::leaves_plane(chain, &[&q0, q_end, q_e])? {
        None => {
            let postures = drawn
                .iter()
                .map(|d| arm::posture(chain, d.q, d.label.clone(), d.color, d.stroke))
                .collect::<Result<Vec<_>>>()?;
            let (s, c) = q_e[0].sin_cos();
            let target = Cross {
                label: target_label,
                at: (p_e.x * c + p_e.y * s, p_e.z),
                color: plot::COLORS[3],
            };
            out.svg(
                "posture.svg",
                "Fig. 5: the operating point reached in fault-free mode",
                || {
                    plot::stick_figures(
                        "Operating point in fault-free mode (Fig. 5), in the plane of θ1",
                        &postures,
                        &[target],
                    )
                },
            )
        }
        Some(off) => {
            // The joints leave the vertical plane of joint 1 (a 6R/7R arm): top and side views.
            out.say(format!(
                "posture figure: top and side views of the joint origins from FK (the joints leave the plane of θ1 by up to {:.0} mm)",
                off * 1e3
            ));
            out.svg(
                "posture.svg",
                "The operating point reached in fault-free mode, top and side views",
                || {
                    arm::views_svg(
                        chain,
                        "Operating point in fault-free mode: top and side views",
                        &drawn,
                        &[arm::Mark {
                            label: target_label.clone(),
                            at: p_e,
                            color: plot::COLORS[3],
                        }],
                    )
                },
            )
        }
    }
}

fn source_name(s: &ftarm_control::operating_point::Source) -> String {
    match s {
        ftarm_control::operating_point::Source::Joints => "joint angles".into(),
        ftarm_control::operating_point::Source::Cartesian { branch, .. } => {
            format!("the closed-form IK ({branch})")
        }
        ftarm_control::operating_point::Source::Pose {
            position_error,
            orientation_error,
            ..
        } => format!(
            "the numeric IK of the tool pose (reached to {position_error:.1e} m, \
             {orientation_error:.1e} rad)"
        ),
    }
}
