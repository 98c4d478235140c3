//! Scenario `detection` (§4.3, Fig. 7): the closed-loop move to θe, a fault at its onset (the
//! file's: the paper's amplifier 3 stuck at +5 V from t = 3 s in detection.json), the paper's residual r = θ − θ̂ with what a
//! threshold on it would do, and the fdi crate's detection stage (fault-torque observer,
//! thresholds, alarms, isolation).

use crate::RunOptions;
use crate::error::{Context, Result, bail};
use crate::faults::to_dynamics;
use crate::output::{Outputs, Table, round, round_all};
use crate::plot::{self, Mark, Stroke};
use crate::scenarios::operating_point::control_options;
use crate::series::{self, Curve, DEG, Quantity};
use crate::spec::Scenario;
use ftarm_control::Arm;
use ftarm_dynamics::Fault;
use ftarm_fdi::{
    DetectionOptions, DetectionReport, DetectionRun, DetectionSeries, MonitorOptions, NoiseOptions,
    RuleSpec, detection_scenario,
};
use plotters::style::RGBColor;

/// The scenario's one fault as a dynamics fault.
pub fn the_fault(scn: &Scenario) -> Result<Fault> {
    match scn.file.faults.as_slice() {
        [one] => to_dynamics(&one.model, one.onset_s),
        other => bail!(
            "detection runs exactly one fault; the file has {}",
            other.len()
        ),
    }
}

/// The fdi crate's options from the scenario file, with `fault` injected.
pub fn detection_options(scn: &Scenario, arm: &Arm, fault: Fault) -> Result<DetectionOptions> {
    let f = &scn.file;
    let ctl = control_options(scn)?;
    let det = f.detector.clone().unwrap_or_default();
    let noise = NoiseOptions {
        quantise: det.quantise.unwrap_or(true),
        gaussian_std_rad: det.noise_std_deg.unwrap_or(0.0).to_radians(),
    };
    // The monitor's default scales depend on the sampling period.
    let period = ctl.design.dt;
    let monitor = if det.persistence.is_some() || det.threshold.is_some() {
        let mut m = MonitorOptions::for_model_at(arm.model(), &noise, period)?;
        if let Some(p) = det.persistence {
            m.persistence = p;
        }
        if let Some(h) = det.threshold {
            m.rule = RuleSpec::Fixed { threshold: h };
        }
        Some(m)
    } else {
        None
    };
    // A file with no controller block gets the fdi crate's default design for the arm (the
    // paper's files give one).
    let design = f.controller.as_ref().map(|_| ctl.design);
    let mut o = DetectionOptions::new(ctl.q0, ctl.target, fault, scn.duration());
    o.noise = noise;
    o.noise_seed = scn.seed();
    o.design = design;
    o.period = period;
    o.monitor = monitor;
    o.record_every = ctl.record_every;
    Ok(o)
}

/// Runs the fdi crate's detection scenario for this file.
pub fn simulate(scn: &Scenario) -> Result<(Arm, DetectionRun)> {
    let arm = Arm::new(scn.robot.clone()).context("building the controlled arm")?;
    let opts = detection_options(scn, &arm, the_fault(scn)?)?;
    let run = detection_scenario(&arm, &opts).context("monitored closed-loop simulation")?;
    Ok((arm, run))
}

/// Puts the detection figures into `out` (shared with the pipeline scenario).
pub fn summarise(out: &mut Outputs, run: &DetectionRun, fault_joint: usize) {
    let r = &run.report;
    put_detection(out, r);
    put_paper_residual(out, &r.paper_residual, fault_joint);
    say_detection(out, r, fault_joint);
}

/// The alarm, the isolation and the run's set-up.
fn put_detection(out: &mut Outputs, r: &DetectionReport) {
    out.summary.put("fault", &r.fault, "");
    out.summary.put("fault_time", r.fault_time, "s");
    out.summary
        .put("detection_time", r.detection_time.map(|t| round(t, 6)), "s");
    out.summary.put(
        "detection_delay",
        r.detection_delay.map(|t| round(t, 6)),
        "s",
    );
    out.summary
        .put("detecting_channel", &r.detecting_channel, "");
    out.summary.put("isolated_joint", r.isolated_joint, "1");
    out.summary
        .put("isolated_component", r.isolated_component, "");
    out.summary.put(
        "isolation_delay",
        r.isolation_delay.map(|t| round(t, 6)),
        "s",
    );
    out.summary.put("false_alarms", r.false_alarms, "1");
    // Only with integral action (the paper arm's design has none, and its summary stays).
    if let Some(src) = r.integral_source {
        out.summary.put("integral_source", src, "");
    }
    out.summary
        .put("joint_limit_exceeded", r.joint_limit_exceeded_s, "s");
    out.summary.put("implementation", r.implementation, "");
    out.summary.put("period", r.dt, "s");
    out.summary.put("quantised", r.quantised, "");
    out.summary
        .put("gaussian_std", r.gaussian_std_rad.to_degrees(), "deg");
}

/// The paper's residual r = θ − θ̂ of joint `j` (§4.3, Fig. 7), and both thresholds on it.
fn put_paper_residual(out: &mut Outputs, p: &ftarm_fdi::scenario::PaperResidualSummary, j: usize) {
    let deg = |v: &[f64]| round_all(&v.iter().map(|x| x.to_degrees()).collect::<Vec<_>>(), 6);
    let put_deg = |out: &mut Outputs, key: &str, rad: f64| {
        out.summary.put(key, round(rad.to_degrees(), 6), "deg");
    };
    put_deg(out, "residual_peak_motion", p.peak_before_fault_rad[j]);
    // Between the motion and the fault |r| ≤ |settled value| + largest deviation from it.
    let quiet = p.settled_rad[j].abs() + p.max_settled_deviation_rad[j];
    put_deg(out, "residual_peak_quiet", quiet);
    put_deg(out, "residual_settled", p.settled_rad[j]);
    put_deg(
        out,
        "residual_settled_deviation",
        p.max_settled_deviation_rad[j],
    );
    put_deg(out, "residual_peak_after_fault", p.max_after_fault_rad[j]);
    out.summary
        .put("residual_transient_end", round(p.transient_end_s, 4), "s");
    out.summary.put(
        "residual_peak_before_fault_per_joint",
        deg(&p.peak_before_fault_rad),
        "deg",
    );
    out.summary.put(
        "residual_fixed_threshold_per_joint",
        deg(&p.fixed_threshold_rad),
        "deg",
    );
    out.summary
        .put("residual_fixed_false_alarms", p.fixed_false_alarms, "1");
    out.summary
        .put("residual_fixed_detection_time", p.fixed_detection_s, "s");
    out.summary.put(
        "residual_adaptive_false_alarms",
        p.adaptive_false_alarms,
        "1",
    );
    out.summary.put(
        "residual_adaptive_detection_time",
        p.adaptive_detection_s,
        "s",
    );
}

/// The headline: the alarm and the isolation, then the paper's residual.
fn say_detection(out: &mut Outputs, r: &DetectionReport, j: usize) {
    let p = &r.paper_residual;
    out.say(format!(
        "{} from {} s: alarm at {} ({}), isolated {}, {} false alarms",
        r.fault,
        r.fault_time,
        r.detection_time
            .map_or("never".into(), |t| format!("{t:.3} s")),
        r.detecting_channel.as_deref().unwrap_or("—"),
        match (r.isolated_joint, r.isolated_component) {
            (Some(j), Some(c)) => format!("joint {j} ({c:?})"),
            _ => "nothing".into(),
        },
        r.false_alarms
    ));
    out.say(format!(
        "paper residual r{}: peak {:.4}° during the motion (ends {:.2} s), settles at {:.4}° ± {:.4}°, {:.4}° after the fault; a fixed threshold on r gives {} false alarms, one growing with ‖θ̂ − θe‖ gives {}",
        j + 1,
        p.peak_before_fault_rad[j].to_degrees(),
        p.transient_end_s,
        p.settled_rad[j].to_degrees(),
        p.max_settled_deviation_rad[j].to_degrees(),
        p.max_after_fault_rad[j].to_degrees(),
        p.fixed_false_alarms,
        p.adaptive_false_alarms
    ));
}

/// The recorded series as a table: `t [s]`, then per joint θ, θ̂, r [deg], τ̂_f, its threshold
/// and the true fault torque [N·m], the innovation and its threshold [deg], the alarm (0/1),
/// commanded and applied voltages [V].
pub fn series_table(s: &DetectionSeries) -> Table {
    let n = s.theta.first().map_or(0, Vec::len);
    let alarm = series::flags(&s.alarm);
    series::table(
        &s.t,
        &[
            Quantity::new("theta", "deg", &s.theta, DEG),
            Quantity::new("theta_hat", "deg", &s.theta_hat, DEG),
            Quantity::new("residual", "deg", &s.residual, DEG),
            Quantity::new("tau_f", "N·m", &s.tau_f, 1.0),
            Quantity::new("tau_threshold", "N·m", &s.tau_threshold, 1.0),
            Quantity::new("tau_f_true", "N·m", &s.tau_f_true, 1.0),
            Quantity::new("innovation", "deg", &s.innovation, DEG),
            Quantity::new("innovation_threshold", "deg", &s.innovation_threshold, DEG),
            Quantity::new("alarm", "flag", &alarm, 1.0),
            Quantity::new("v_command", "V", &s.v_command, 1.0),
            Quantity::new("v_applied", "V", &s.v_applied, 1.0),
        ],
        n,
    )
}

/// Adds the detection CSV and plots to `out` (shared with the pipeline scenario).
pub fn plots(out: &mut Outputs, run: &DetectionRun, n: usize, limits: &[f64]) -> Result<()> {
    let r = &run.report;
    out.csv("timeseries.csv", || series_table(&run.series))?;
    let mut marks = vec![Mark::new(
        format!("fault at {} s", r.fault_time),
        r.fault_time,
        RGBColor(0, 0, 0),
    )];
    if let Some(t) = r.detection_time {
        marks.push(Mark::new(format!("alarm at {t:.3} s"), t, plot::COLORS[3]));
    }
    residuals_plot(out, run, n, &marks)?;
    fault_torque_plot(out, run, n, &marks)?;
    angles_plot(out, run, n, &marks)?;
    voltages_plot(out, run, n, limits, &marks)
}

/// `residuals.svg` (Fig. 7): r per joint, a fixed threshold, the onset and the alarm.
fn residuals_plot(out: &mut Outputs, run: &DetectionRun, n: usize, marks: &[Mark]) -> Result<()> {
    let (s, r) = (&run.series, &run.report);
    let fixed = &r.paper_residual.fixed_threshold_rad;
    out.svg(
        "residuals.svg",
        "Fig. 7: the paper's residual r = θ − θ̂ per joint, a fixed threshold, the fault onset and the alarm",
        || {
            let curves = [Curve {
                quantity: Quantity { name: "r", unit: "deg", rows: &s.residual, scale: DEG },
                label: "r{j} = θ{j} − θ̂{j}".into(),
                color: None,
                stroke: Stroke::Solid,
            }];
            let mut panels = series::joint_panels(&s.t, &curves, n, "r", "deg");
            for (j, p) in panels.iter_mut().enumerate() {
                let h = fixed[j].to_degrees();
                p.hlines.push(Mark::new(format!("±{h:.4}° (4 encoder counts)"), h, plot::COLORS[7]));
                p.hlines.push(Mark::new("", -h, plot::COLORS[7]));
                p.vlines = marks.to_vec();
            }
            plot::time_series(
                &format!("Residuals r = θ − θ̂ (§4.3, Fig. 7): {}", r.fault),
                "time t [s]",
                &panels,
            )
        },
    )
}

/// A curve of `rows` (one row per sample, one column per joint).
fn curve<'a>(
    name: &'static str,
    unit: &'static str,
    rows: &'a [Vec<f64>],
    scale: f64,
    label: &str,
    color: Option<RGBColor>,
    stroke: Stroke,
) -> Curve<'a> {
    Curve {
        quantity: Quantity {
            name,
            unit,
            rows,
            scale,
        },
        label: label.into(),
        color,
        stroke,
    }
}

/// `fault_torque.svg`: the detection stage's fault-torque estimate with its threshold.
fn fault_torque_plot(
    out: &mut Outputs,
    run: &DetectionRun,
    n: usize,
    marks: &[Mark],
) -> Result<()> {
    let s = &run.series;
    out.svg(
        "fault_torque.svg",
        "The detection stage: estimated fault torque per joint with its threshold, and the alarm",
        || {
            let grey = Some(plot::COLORS[7]);
            let curves = [
                curve(
                    "tau_f",
                    "N·m",
                    &s.tau_f,
                    1.0,
                    "τ̂f{j} estimate",
                    None,
                    Stroke::Solid,
                ),
                curve(
                    "h",
                    "N·m",
                    &s.tau_threshold,
                    1.0,
                    "± threshold",
                    grey,
                    Stroke::Thin,
                ),
                curve("h", "N·m", &s.tau_threshold, -1.0, "", grey, Stroke::Thin),
            ];
            let mut panels = series::joint_panels(&s.t, &curves, n, "τ̂f", "N·m");
            for p in panels.iter_mut() {
                p.vlines = marks.to_vec();
            }
            plot::time_series(
                "Detection stage: fault-torque observer, thresholds and alarm",
                "time t [s]",
                &panels,
            )
        },
    )
}

/// `angles.svg`: θ and the control observer's θ̂.
fn angles_plot(out: &mut Outputs, run: &DetectionRun, n: usize, marks: &[Mark]) -> Result<()> {
    let s = &run.series;
    out.svg(
        "angles.svg",
        "Joint angles θ and the control observer's θ̂ through the move and the fault",
        || {
            let black = Some(RGBColor(0, 0, 0));
            let curves = [
                curve("theta", "deg", &s.theta, DEG, "θ{j}", None, Stroke::Solid),
                curve(
                    "theta_hat",
                    "deg",
                    &s.theta_hat,
                    DEG,
                    "θ̂{j}",
                    black,
                    Stroke::Thin,
                ),
            ];
            let mut panels = series::joint_panels(&s.t, &curves, n, "θ", "deg");
            for p in panels.iter_mut() {
                p.vlines = marks.to_vec();
                p.y_min_span = 2.0;
            }
            plot::time_series("Joint angles and estimates", "time t [s]", &panels)
        },
    )
}

/// `voltages.svg`: the applied motor voltages, on the range of the amplifiers.
fn voltages_plot(
    out: &mut Outputs,
    run: &DetectionRun,
    n: usize,
    limits: &[f64],
    marks: &[Mark],
) -> Result<()> {
    let s = &run.series;
    out.svg(
        "voltages.svg",
        "Applied motor voltages: amplifier 3 stuck at +5 V after the fault",
        || {
            let range = limits.iter().copied().fold(0.0_f64, f64::max);
            let panel = series::voltage_panel(
                &s.t,
                &s.v_applied,
                n,
                "applied to each motor",
                "",
                Some(range),
                marks.to_vec(),
            );
            plot::time_series("Applied motor voltages", "time t [s]", &[panel])
        },
    )
}

/// Runs the scenario.
pub fn run(scn: &Scenario, ro: &RunOptions) -> Result<Outputs> {
    let (_arm, run) = simulate(scn)?;
    let mut out = Outputs::new(&scn.file.name, scn.file.kind.as_str(), ro.render);
    let j = scn.file.faults[0].model.joint();
    summarise(&mut out, &run, j);
    plots(
        &mut out,
        &run,
        scn.robot.dof(),
        &crate::scenarios::operating_point::voltage_limits(scn),
    )?;
    Ok(out)
}
