//! Scenario `free-fall` (§3.2, Fig. 3): every motor input at 0 V for `duration_s` (5 s in the
//! paper) from θ0, nominal arm against the arm whose Coulomb friction on one joint is scaled
//! (joint 2 × 100 in the paper), for each friction treatment the
//! dynamics crate offers (the faulty case sits near the stick limit, so the treatment matters).

use crate::RunOptions;
use crate::arm;
use crate::error::{Context, Result, bail};
use crate::output::{Outputs, Table, round, round_all};
use crate::plot::{self, Mark, Panel, Posture, Series, Stroke};
use crate::series::{self, Quantity};
use crate::spec::Scenario;
use ftarm_dynamics::scenario::{FreeFallOptions, FreeFallReport, free_fall};
use ftarm_dynamics::{Integrator, Model, Sample, StopOptions, TimeSeries};
use ftarm_fmea::FaultLink;
use serde_json::json;
use std::sync::Arc;

/// The library options from the scenario file.
pub(crate) fn options(scn: &Scenario) -> Result<FreeFallOptions> {
    let f = &scn.file;
    if let Some(i) = &f.inputs
        && i.voltage_v.iter().any(|v| *v != 0.0)
    {
        bail!(
            "free-fall: the analysis of §3.2 holds every input at 0 V; inputs.voltage_v must be zeros"
        );
    }
    // The faulty joint and factor are the file's (the paper's joint 2 × 100 in free-fall.json).
    let (joint, factor) = match f.faults.as_slice() {
        [one] => match one.model {
            FaultLink::FrictionScale { joint, factor } if one.onset_s == 0.0 => (joint, factor),
            _ => bail!(
                "free-fall compares the nominal arm with one friction_scale fault from onset_s = 0; found {} at {} s",
                one.model,
                one.onset_s
            ),
        },
        _ => bail!("free-fall needs exactly one fault (friction_scale from onset_s = 0)"),
    };
    let mut o = FreeFallOptions::new(scn.q0(), joint, factor, scn.duration());
    o.stops = f
        .mechanical_stops
        .unwrap_or(false)
        .then(StopOptions::default);
    if let Some(h) = f.output_step_s {
        o.output_dt = h;
    }
    if let Some(h) = f.step_s {
        o.integrator = Integrator::Rk4 { max_step: h };
    }
    Ok(o)
}

fn case_color(friction: &str) -> plotters::style::RGBColor {
    if friction == "smooth" {
        plot::COLORS[1]
    } else {
        plot::COLORS[0]
    }
}

/// Runs the scenario: the free falls of the dynamics crate, their figures, then Fig. 3's
/// postures and the joint angles over time.
pub fn run(scn: &Scenario, ro: &RunOptions) -> Result<Outputs> {
    let model = Arc::new(Model::new(&scn.robot).context("building the dynamic model")?);
    let opts = options(scn)?;
    let report: FreeFallReport = free_fall(&model, &opts).context("free-fall simulation")?;
    let mut out = Outputs::new(&scn.file.name, scn.file.kind.as_str(), ro.render);
    put_report(&report, &mut out);
    put_cases(&report, &mut out)?;
    postures_figure(scn, &report, &mut out)?;
    angles_figure(scn, &report, &mut out)?;
    Ok(out)
}

/// The run's set-up figures.
fn put_report(report: &FreeFallReport, out: &mut Outputs) {
    out.summary.put("duration", report.duration, "s");
    out.summary.put("faulty_joint", report.faulty_joint, "1");
    out.summary
        .put("coulomb_factor", report.coulomb_factor, "1");
    out.summary.put(
        "gravity_torque_at_start",
        round(report.gravity_torque_at_start, 3),
        "N·m",
    );
    out.summary.put(
        "faulty_coulomb_level",
        round(report.faulty_coulomb_level, 3),
        "N·m",
    );
    out.summary.put("mechanical_stops", report.stops, "");
}

/// A simulated series as a table: `t [s]`, per joint q [rad], q̇ [rad/s], the motor voltage [V]
/// and torque [N·m], then the active faults (joined by `; `).
pub fn series_table(s: &TimeSeries) -> Table {
    let n = s.samples.first().map_or(0, |x| x.q.len());
    let column = |f: fn(&Sample) -> &Vec<f64>| s.samples.iter().map(|x| f(x).clone()).collect();
    let (q, qd, v, tau): (Vec<_>, Vec<_>, Vec<_>, Vec<_>) = (
        column(|x| &x.q),
        column(|x| &x.qd),
        column(|x| &x.v),
        column(|x| &x.tau),
    );
    let t: Vec<f64> = s.samples.iter().map(|x| x.t).collect();
    let mut table = series::table(
        &t,
        &[
            Quantity::new("q", "rad", &q, 1.0),
            Quantity::new("qd", "rad/s", &qd, 1.0),
            Quantity::new("v", "V", &v, 1.0),
            Quantity::new("tau", "N·m", &tau, 1.0),
        ],
        n,
    );
    let faults = s.samples.iter().map(|x| x.faults.join("; ")).collect();
    table.push_text_column("faults", faults);
    table
}

/// Each case (friction model, nominal or faulty): its series, its end, its headline.
fn put_cases(report: &FreeFallReport, out: &mut Outputs) -> Result<()> {
    let fj = report.faulty_joint; // 1-based
    let mut cases = Vec::new();
    for c in &report.cases {
        let name = c.friction.name();
        let tag = if c.faulty { "faulty" } else { "nominal" };
        out.csv(&format!("{name}_{tag}.csv"), || series_table(&c.series))?;
        cases.push(json!({
            "label": c.label,
            "friction": name,
            "faulty": c.faulty,
            "final_q_deg": round_all(&c.final_q_deg, 2),
            "final_kinetic_energy_j": round(c.final_kinetic_energy, 6),
        }));
        out.summary.put(
            &format!("{name}_{tag}_q{fj}_final"),
            round(c.final_q_deg[fj - 1], 2),
            "deg",
        );
        out.say(format!(
            "{name:>10} {tag:>7}: θ({} s) = {}",
            report.duration,
            arm::angles_text(&c.final_q_rad)
        ));
    }
    out.summary.put("cases", cases, "");
    Ok(())
}

/// Fig. 3: the postures at the end, nominal solid and faulty dashed, over the start.
fn postures_figure(scn: &Scenario, report: &FreeFallReport, out: &mut Outputs) -> Result<()> {
    let chain = scn.robot.chain();
    let fj = report.faulty_joint;
    let mut postures: Vec<Posture> = vec![arm::posture(
        chain,
        &report.q0,
        format!("start θ0 = {}", arm::angles_text(&report.q0)),
        plot::COLORS[7],
        Stroke::Dashed,
    )?];
    for c in &report.cases {
        postures.push(arm::posture(
            chain,
            &c.final_q_rad,
            format!(
                "{} friction, {} at t = {} s: θ{fj} = {:.1}°",
                c.friction.name().replace('_', "–"),
                if c.faulty {
                    format!("Coulomb ×{} on joint {fj}", report.coulomb_factor)
                } else {
                    "nominal".into()
                },
                report.duration,
                c.final_q_deg[fj - 1]
            ),
            case_color(c.friction.name()),
            if c.faulty {
                Stroke::Dashed
            } else {
                Stroke::Solid
            },
        )?);
    }
    let caption = format!(
        "Fig. 3: postures after {} s at 0 V, nominal (solid) and joint-{fj} Coulomb × {} (dashed)",
        report.duration, report.coulomb_factor
    );
    out.svg("postures.svg", &caption, || {
        plot::stick_figures(
            &format!(
                "Free fall at 0 V (§3.2, Fig. 3): postures at t = {} s, limits {}",
                report.duration,
                if report.stops {
                    "enforced"
                } else {
                    "ignored (paper-notes #8)"
                }
            ),
            &postures,
            &[],
        )
    })
}

/// Joint `j`'s angle over time in every case.
fn angle_panel(report: &FreeFallReport, j: usize) -> Panel {
    Panel {
        title: format!("joint {}", j + 1),
        y_label: format!("θ{} [deg]", j + 1),
        series: report
            .cases
            .iter()
            .map(|c| {
                let pts = c
                    .series
                    .samples
                    .iter()
                    .map(|s| (s.t, s.q[j].to_degrees()))
                    .collect();
                let label = format!(
                    "{} {}",
                    c.friction.name().replace('_', "–"),
                    if c.faulty { "faulty" } else { "nominal" }
                );
                let color = case_color(c.friction.name());
                if c.faulty {
                    Series::dashed(label, pts, color)
                } else {
                    Series::solid(label, pts, color)
                }
            })
            .collect(),
        hlines: if j == 1 {
            vec![Mark::new("hanging vertical −90°", -90.0, plot::COLORS[7])]
        } else {
            vec![]
        },
        vlines: vec![],
        y_min_span: 0.0,
    }
}

/// Joint angles over time for joints 2…4.
fn angles_figure(scn: &Scenario, report: &FreeFallReport, out: &mut Outputs) -> Result<()> {
    let n = scn.robot.dof();
    let panels: Vec<Panel> = (1..n.min(4)).map(|j| angle_panel(report, j)).collect();
    out.svg(
        "angles.svg",
        "Joint angles during the free fall, nominal (solid) and faulty (dashed)",
        || {
            plot::time_series(
                &format!(
                    "Free fall at 0 V: joint angles, nominal vs Coulomb × {} on joint {}",
                    report.coulomb_factor, report.faulty_joint
                ),
                "time t [s]",
                &panels,
            )
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_series_table_reads_back_bit_for_bit() {
        let sample = |t: f64, x: f64, faults: &[&str]| Sample {
            t,
            q: vec![x, -x / 3.0],
            qd: vec![1e-300, -0.0],
            v: vec![24.0, x * 1e7],
            tau: vec![std::f64::consts::PI, -x],
            faults: faults.iter().map(|s| s.to_string()).collect(),
        };
        let s = TimeSeries {
            samples: vec![
                sample(0.0, 0.1, &[]),
                sample(0.001, 1.0 / 7.0, &["J3 stuck at 5 V", "J1, cut"]),
            ],
        };
        let csv = series_table(&s).to_csv().unwrap();
        let mut r = csv::Reader::from_reader(csv.as_slice());
        let header: Vec<String> = r.headers().unwrap().iter().map(str::to_owned).collect();
        assert_eq!(header[..3], ["t [s]", "q1 [rad]", "q2 [rad]"]);
        assert_eq!(header.last().unwrap(), "faults");
        for (row, want) in r.records().map(Result::unwrap).zip(&s.samples) {
            let got: Vec<f64> = (0..9).map(|i| row[i].parse().unwrap()).collect();
            let flat: Vec<f64> = std::iter::once(want.t)
                .chain(
                    want.q
                        .iter()
                        .chain(&want.qd)
                        .chain(&want.v)
                        .chain(&want.tau)
                        .copied(),
                )
                .collect();
            assert_eq!(
                got.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                flat.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
            );
            assert_eq!(&row[9], want.faults.join("; "));
        }
    }
}
