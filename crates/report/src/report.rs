//! The reproduction report: for each figure or number the paper gives, the paper's value, ours,
//! and a verdict (reproduced / differs because … / not comparable because …), using
//! `shared/design/paper-notes.md` for the known inconsistencies of the paper.
//!
//! Every verdict is computed from the scenario summaries with a stated criterion, so the report
//! changes verdict when the numbers change.

use crate::reproduce::Reproduction;
use serde_json::Value;
use std::fmt::Write as _;

/// One line of the comparison table.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The paper's item (`Table 1`, `Fig. 3` …).
    pub item: String,
    /// What the paper prints or says.
    pub paper: String,
    /// What we get.
    pub ours: String,
    /// Reproduced / differs because … / not comparable because ….
    pub verdict: String,
    /// The scenario the figures come from.
    pub scenario: String,
}

/// The value at `path` (`a.b.0.c`) of scenario `name`'s summary.
pub fn at<'a>(all: &'a Value, name: &str, path: &str) -> Option<&'a Value> {
    let mut v = all.get(name)?;
    for part in path.split('.') {
        v = match part.parse::<usize>() {
            Ok(i) if v.is_array() => v.get(i)?,
            _ => v.get(part)?,
        };
    }
    Some(v)
}

fn num(all: &Value, name: &str, path: &str) -> Option<f64> {
    at(all, name, path).and_then(Value::as_f64)
}

fn nums(all: &Value, name: &str, path: &str) -> Option<Vec<f64>> {
    at(all, name, path)?
        .as_array()?
        .iter()
        .map(Value::as_f64)
        .collect()
}

fn deg_list(v: &[f64], digits: usize) -> String {
    let parts: Vec<String> = v.iter().map(|x| crate::output::fixed(*x, digits)).collect();
    format!("({})°", parts.join(", "))
}

fn missing(item: &str, paper: &str, scenario: &str) -> Row {
    Row {
        item: item.into(),
        paper: paper.into(),
        ours: "—".into(),
        verdict: format!("not run: scenario `{scenario}` missing or without this figure"),
        scenario: scenario.into(),
    }
}

/// Table 1: the six RPNs of the actuator subsystem.
fn table1(all: &Value) -> Row {
    let item = "Table 1 (§2): RPN = O·S·D of the actuator subsystem";
    let paper = "motor: loss 1·2·2 = 4, deterioration 2·2·2 = 8, inopportune 1·2·2 = 4; brake: loss 1·3·2 = 6, deterioration 2·3·2 = 12, inappropriate 1·3·2 = 6";
    let printed = [
        ("motor-loss", 4),
        ("motor-deterioration", 8),
        ("motor-inopportune", 4),
        ("brake-loss", 6),
        ("brake-deterioration", 12),
        ("brake-inappropriate", 6),
    ];
    let Some(analyses) = at(all, "fmea", "analyses").and_then(Value::as_array) else {
        return missing(item, paper, "fmea");
    };
    let Some(t1) = analyses.iter().find(|a| a["file"] == "actuators") else {
        return missing(item, paper, "fmea");
    };
    let ours: Vec<(String, Option<i64>)> = printed
        .iter()
        .map(|(id, _)| (id.to_string(), t1["rpn"][id].as_i64()))
        .collect();
    let same = printed
        .iter()
        .zip(&ours)
        .all(|((_, p), (_, o))| Some(*p as i64) == *o);
    let first = t1["ranking"][0].as_str().unwrap_or("?");
    let critical: Vec<&str> = t1["critical"]
        .as_array()
        .map(|a| a.iter().filter_map(Value::as_str).collect())
        .unwrap_or_default();
    Row {
        item: item.into(),
        paper: paper.into(),
        ours: format!(
            "{}; ranked first: {first}; above the threshold {}: {}",
            ours.iter()
                .map(|(id, v)| format!("{id} {}", v.map_or("?".into(), |v| v.to_string())))
                .collect::<Vec<_>>()
                .join(", "),
            t1["critical_threshold"],
            critical.join(", ")
        ),
        verdict: if same && first == "brake-deterioration" {
            "reproduced (all six RPNs and the ranking)".into()
        } else {
            "DIFFERS: the RPNs or the ranking do not match Table 1".into()
        },
        scenario: "fmea".into(),
    }
}

/// §2: the whole robot, which the paper lists but does not tabulate.
fn whole_robot(all: &Value) -> Row {
    let item = "§2: the whole robot (controller, mechanical, actuators, sensors)";
    let paper = "subsystems listed; \"all the subsystems must be analysed and listed in the same way\"; no table";
    let Some(a) = at(all, "fmea", "analyses")
        .and_then(Value::as_array)
        .and_then(|v| v.iter().find(|a| a["file"] == "sirts"))
    else {
        return missing(item, paper, "fmea");
    };
    Row {
        item: item.into(),
        paper: paper.into(),
        ours: format!(
            "{} failure modes ({} assumed, {} linked to a simulated fault), {} above the threshold {}",
            a["rows"],
            a["assumed_rows"],
            a["linked_rows"],
            a["critical"].as_array().map_or(0, Vec::len),
            a["critical_threshold"]
        ),
        verdict: "not comparable because the paper gives only the actuators; our other rows are assumed and marked so".into(),
        scenario: "fmea".into(),
    }
}

/// Fig. 3, nominal arm.
fn fig3_nominal(all: &Value) -> Row {
    let item = "Fig. 3 (§3.2): 0 V for 5 s, nominal arm";
    let paper = "arm 1 does not move; arms 2 and 3 reach an equilibrium in a vertical position";
    let (Some(q), Some(qs)) = (cases(all, "stick_slip", false), cases(all, "smooth", false)) else {
        return missing(item, paper, "free-fall");
    };
    let vertical = |q: &[f64]| q[0].abs() < 0.5 && (q[1] + 90.0).abs() < 5.0;
    Row {
        item: item.into(),
        paper: paper.into(),
        ours: format!(
            "θ({} s) = {} stick–slip, {} smooth",
            num(all, "free-fall", "duration").unwrap_or(f64::NAN),
            deg_list(&q, 1),
            deg_list(&qs, 1)
        ),
        verdict: if vertical(&q) && vertical(&qs) {
            "reproduced: θ1 stays at 0, joint 2 hangs within 5° of −90° (outside its −15°…80° limits, which the paper's picture ignores: paper-notes #8)".into()
        } else {
            "DIFFERS: the nominal arm does not hang vertical".into()
        },
        scenario: "free-fall".into(),
    }
}

fn cases(all: &Value, friction: &str, faulty: bool) -> Option<Vec<f64>> {
    let list = at(all, "free-fall", "cases")?.as_array()?;
    let c = list
        .iter()
        .find(|c| c["friction"] == friction && c["faulty"] == faulty)?;
    c["final_q_deg"]
        .as_array()?
        .iter()
        .map(Value::as_f64)
        .collect()
}

/// Fig. 3, Coulomb × 100 on joint 2.
fn fig3_faulty(all: &Value) -> Row {
    let item = "Fig. 3 (§3.2): joint 2 Coulomb friction × 100";
    let paper = "the motion of arm 2 decreases: at t = 5 s its amplitude is not as wide as in the normal case";
    let (Some(n), Some(f), Some(fs)) = (
        cases(all, "stick_slip", false),
        cases(all, "stick_slip", true),
        cases(all, "smooth", true),
    ) else {
        return missing(item, paper, "free-fall");
    };
    let g = num(all, "free-fall", "gravity_torque_at_start").unwrap_or(f64::NAN);
    let lvl = num(all, "free-fall", "faulty_coulomb_level").unwrap_or(f64::NAN);
    let smaller = f[1].abs() < 0.5 * n[1].abs() && fs[1].abs() < 0.5 * n[1].abs();
    Row {
        item: item.into(),
        paper: paper.into(),
        ours: format!(
            "θ2({} s) = {:.1}° (stick–slip), {:.1}° (smooth) against {:.1}° nominal; gravity on joint 2 at θ0 {g:.1} N·m vs faulty friction {lvl:.1} N·m",
            num(all, "free-fall", "duration").unwrap_or(f64::NAN),
            f[1],
            fs[1],
            n[1]
        ),
        verdict: if smaller {
            "reproduced (qualitatively: the paper gives a drawing, no angle); both friction treatments agree".into()
        } else {
            "DIFFERS: the faulty joint 2 moves as far as the nominal one".into()
        },
        scenario: "free-fall".into(),
    }
}

/// §4.1: θe from the IK.
fn theta_e(all: &Value) -> Row {
    let item = "§4.1: operating point θe by the inverse kinematic model";
    let paper =
        "P = (0.30, 0, 0.80) m, pitch θ234 = 10°, yaw θ5 = 0° → θe = (60°, −4°, 45°, −31°, 0°)";
    let Some(q) = nums(all, "operating-point", "q_e") else {
        return missing(item, paper, "operating-point");
    };
    let printed = [60.0, -4.0, 45.0, -31.0, 0.0];
    let dev = q
        .iter()
        .zip(printed)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let p = nums(all, "operating-point", "p_e").unwrap_or_default();
    Row {
        item: item.into(),
        paper: paper.into(),
        ours: format!(
            "θe = {} at P = ({}) m (largest deviation from the print {dev:.2}°)",
            deg_list(&q, 2),
            p.iter()
                .map(|x| format!("{x:.3}"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        verdict: if dev < 0.5 {
            "reproduced to the printed rounding, with Py = 0.30·tan 60° = 0.520 m instead of the printed Py = 0, which would give θ1 = 0° (paper-notes #1)".into()
        } else {
            format!("DIFFERS by {dev:.2}°")
        },
        scenario: "operating-point".into(),
    }
}

/// Fig. 5: the closed-loop move.
fn fig5(all: &Value) -> Row {
    let item = "Fig. 5 (§4.2): operating point reached in fault-free mode";
    let paper = "the arm is driven to θe by pole placement and a full-order observer; the motion phase lasts about 0.75 s (§4.3.1); no poles given";
    let (Some(ts), Some(sse)) = (
        num(all, "operating-point", "settling_time"),
        num(all, "operating-point", "max_steady_state_error"),
    ) else {
        return missing(item, paper, "operating-point");
    };
    let sat = at(all, "operating-point", "saturated_joints")
        .map(|v| v.to_string())
        .unwrap_or_default();
    Row {
        item: item.into(),
        paper: paper.into(),
        ours: format!(
            "settles within 1° of θe at {ts:.2} s, largest steady-state error {sse:.2}° (Coulomb dead band), joints saturating the ±10 V amplifier: {sat}"
        ),
        verdict: if (0.5..=1.0).contains(&ts) && sse < 1.0 {
            "reproduced with assumed poles and robot figures (the paper gives neither): the move lasts about as long as the paper's 0.75 s".into()
        } else {
            format!("differs: settling takes {ts:.2} s against the paper's ≈ 0.75 s")
        },
        scenario: "operating-point".into(),
    }
}

/// Fig. 7: residuals and detection.
fn fig7(all: &Value) -> Vec<Row> {
    let item = "Fig. 7 (§4.3.1): residual r = θ − θ̂, amplifier 3 stuck at +5 V from t = 3 s";
    let paper = "non-negligible residual during the motion (about 0.75 s, model mismatch away from the operating point), almost nil from 0.75 s to 3 s, significant after the fault; detection by thresholding";
    let Some(ft) = num(all, "detection", "fault_time") else {
        return vec![missing(item, paper, "detection")];
    };
    let dt = num(all, "detection", "detection_time");
    let iso = at(all, "detection", "isolated_joint").and_then(Value::as_u64);
    let fa = at(all, "detection", "false_alarms").and_then(Value::as_u64);
    let motion = num(all, "detection", "residual_peak_motion");
    let end = num(all, "detection", "residual_transient_end");
    let quiet = num(all, "detection", "residual_peak_quiet");
    let after = num(all, "detection", "residual_peak_after_fault");
    let fmt = |v: Option<f64>| v.map_or("?".into(), |v| format!("{v:.4}"));
    let shape_ok = matches!((motion, quiet, after), (Some(m), Some(q), Some(a)) if m > 3.0 * q && a > 10.0 * q);
    let delay = dt.map(|d| d - ft);
    let detected_ok =
        matches!(delay, Some(d) if (0.0..=0.02).contains(&d)) && iso == Some(3) && fa == Some(0);
    vec![
        Row {
            item: format!("{item}: residual shape"),
            paper: paper.into(),
            ours: format!(
                "peak |r3| {} ° during the motion (which ends at {} s), at most {} ° from then to the fault, {} ° after it",
                fmt(motion),
                end.map_or("?".into(), |e| format!("{e:.2}")),
                fmt(quiet),
                fmt(after)
            ),
            verdict: if shape_ok {
                "reproduced: large during the motion, near nil until 3 s, large after the fault".into()
            } else {
                "differs: the residual does not have the paper's three phases".into()
            },
            scenario: "detection".into(),
        },
        Row {
            item: format!("{item}: decision"),
            paper: "thresholding (no threshold, time or delay given); the motion transient is left unsolved".into(),
            ours: format!(
                "alarm at {} s ({} ms after the onset), isolated joint {}, false alarms {}",
                dt.map_or("never".into(), |d| format!("{d:.3}")),
                delay.map_or("—".into(), |d| format!("{:.0}", d * 1e3)),
                iso.map_or("none".into(), |j| j.to_string()),
                fa.map_or("?".into(), |n| n.to_string())
            ),
            verdict: if detected_ok {
                "reproduced and completed: detected within 20 ms, isolated to joint 3, no false alarm during the motion (thresholds that follow the transient)".into()
            } else {
                "differs: not detected within 20 ms, mis-isolated, or false alarms".into()
            },
            scenario: "detection".into(),
        },
    ]
}

/// Fig. 8: the workspace.
fn fig8(all: &Value) -> Row {
    let item = "Fig. 8 (§5, eq. 7–8): the workspace";
    let paper =
        "a perspective drawing of the reachable volume within the limits of eq. 7; no figure";
    let Some(v) = num(all, "workspace", "full_volume") else {
        return missing(item, paper, "workspace");
    };
    let locked = at(all, "workspace", "locks.0");
    let kept = locked.and_then(|l| l["kept_fraction"].as_f64());
    let lv = locked.and_then(|l| l["volume_m3"].as_f64());
    let uv = locked.and_then(|l| l["full_volume_with_locked_m3"].as_f64());
    Row {
        item: item.into(),
        paper: paper.into(),
        ours: format!(
            "volume ≈ {v:.3} m³ from the healthy arm's samples, {} m³ with the voxels the locked arm's denser samples add (sampling undercounts); with joint 3 locked at 0°: {} m³, {} of that union kept",
            uv.map_or("?".into(), |x| format!("{x:.3}")),
            lv.map_or("?".into(), |x| format!("{x:.3}")),
            kept.map_or("?".into(), |k| format!("{:.0} %", 100.0 * k))
        ),
        verdict: "not comparable because the paper gives a picture only; ours is drawn as a section and a top view, with the locked arm's workspace over it".into(),
        scenario: "workspace".into(),
    }
}

/// §5.1: the alternative configuration with joint 3 locked at 0°.
fn s51(all: &Value) -> Row {
    let item = "§5.1: joint 3 locked at 0°, alternative configuration for the operating point";
    let paper = "θ = (60°, 18°, 0°, −8°, 0°), reaching P with θ24 = 10°";
    let Some(q) = nums(all, "accommodation", "orientation_first.q_deg") else {
        return missing(item, paper, "accommodation");
    };
    let pe = num(all, "accommodation", "orientation_first.position_error_m").unwrap_or(f64::NAN);
    let qp = nums(all, "accommodation", "position_first.q_deg").unwrap_or_default();
    let pp = num(all, "accommodation", "position_first.position_error_m").unwrap_or(f64::NAN);
    let limits = at(all, "accommodation", "position_first.active_limits")
        .and_then(Value::as_array)
        .map(|a| {
            a.iter()
                .map(|l| {
                    format!(
                        "joint {} on its {} {}°",
                        l["joint"],
                        l["side"].as_str().unwrap_or("?"),
                        l["value_deg"]
                    )
                })
                .collect::<Vec<_>>()
                .join(", ")
        })
        .unwrap_or_default();
    let printed = [60.0, 18.0, 0.0, -8.0, 0.0];
    let dev = q
        .iter()
        .zip(printed)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    Row {
        item: item.into(),
        paper: paper.into(),
        ours: format!(
            "orientation first: {} with {:.1} mm of position error; position first: {} with {:.1} mm ({})",
            deg_list(&q, 1),
            pe * 1e3,
            deg_list(&qp, 1),
            pp * 1e3,
            if limits.is_empty() {
                "no limit active".to_string()
            } else {
                limits
            }
        ),
        verdict: if dev < 0.5 {
            "reproduced to the printed rounding, but it does not reach P: position and pitch are 4 equations for 3 joints (paper-notes #6); reaching P exactly needs θ4 below its −35° limit".into()
        } else {
            format!("differs from the printed configuration by {dev:.1}°")
        },
        scenario: "accommodation".into(),
    }
}

/// Fig. 9: the reconfigured arm.
fn fig9(all: &Value) -> Row {
    let item = "Fig. 9 (§5.1): redundant joint configuration after the fault";
    let paper = "a drawing of the arm in the alternative configuration; no trajectory, no times";
    if let Some(q) = nums(all, "accommodation", "final_q_deg") {
        // The end-to-end run: detection, braking, reconfiguration, the move.
        let pe = num(all, "accommodation", "final_position_error_m").unwrap_or(f64::NAN);
        let oe = num(all, "accommodation", "final_orientation_error_deg").unwrap_or(f64::NAN);
        let resumed = num(all, "accommodation", "task_resumed_time");
        let brake = num(all, "accommodation", "braking_angle");
        return Row {
            item: item.into(),
            paper: paper.into(),
            ours: format!(
                "end to end: joint 3 braked at {}, arm at {} after {}; tool {:.1} mm and {:.1}° from the target",
                brake.map_or("?".into(), |b| format!("{b:.1}°")),
                deg_list(&q, 1),
                resumed.map_or("never resumed".into(), |t| format!("resuming at {t:.2} s")),
                pe * 1e3,
                oe
            ),
            verdict: {
                // §5.1 prints (60°, 18°, 0°, −8°, 0°): the run reproduces it if the arm ends
                // there to the printed rounding (half a degree).
                let paper_q = [60.0, 18.0, 0.0, -8.0, 0.0];
                if q.len() == 5 && q.iter().zip(paper_q).all(|(a, b)| (a - b).abs() <= 0.5) {
                    "reproduced: the arm ends in §5.1's configuration to the printed rounding, reached by simulating what the paper only draws (detection, power cut and brake, reconfigured controller, the planned move)".into()
                } else {
                    format!(
                        "differs: the arm ends at {} instead of §5.1's (60, 18, 0, −8, 0)°; the paper draws the configuration only",
                        deg_list(&q, 1)
                    )
                }
            },
            scenario: "accommodation".into(),
        };
    }
    let Some(q) = nums(all, "accommodation", "orientation_first.q_deg") else {
        return missing(item, paper, "accommodation");
    };
    Row {
        item: item.into(),
        paper: paper.into(),
        ours: format!(
            "the configuration {} drawn in the arm's plane over the healthy one, with the position-first alternative",
            deg_list(&q, 1)
        ),
        verdict: "reproduced as a drawing (the paper gives no numbers beyond §5.1's configuration); the end-to-end run (detection, braking, reconfigured controller, the move) is not simulated yet".into(),
        scenario: "accommodation".into(),
    }
}

/// Beyond the paper: the FMEA chained to simulation, detection and accommodation.
fn pipeline(all: &Value) -> Row {
    let item = "Beyond §2–§5: FMEA → simulation → detection → accommodation";
    let paper = "the stages are presented one after the other; only joint 3's amplifier fault is simulated; D is a judgement";
    let Some(rows) = at(all, "pipeline", "rows").and_then(Value::as_array) else {
        return missing(item, paper, "pipeline");
    };
    let count = |stage: &str| rows.iter().filter(|r| r["stage"] == stage).count();
    let detected = rows
        .iter()
        .filter(|r| r["detection_time_s"].as_f64().is_some())
        .count();
    let not_detected: Vec<&str> = rows
        .iter()
        .filter(|r| r["stage"] == "not detected")
        .filter_map(|r| r["id"].as_str())
        .collect();
    let sensor = count("sensor fault: detected, no joint to lock");
    let plural = if sensor == 1 { "" } else { "s" };
    Row {
        item: item.into(),
        paper: paper.into(),
        ours: format!(
            "{} linked failure modes: {} simulated, {detected} detected, {} accommodated by locking the isolated joint, {sensor} sensor fault{plural}; not detected at rest: {}",
            rows.len(),
            rows.len() - count("not simulated"),
            count("accommodated"),
            if not_detected.is_empty() { "none".to_string() } else { not_detected.join(", ") }
        ),
        verdict: "not comparable because the paper does not chain the stages; faults that change nothing while the arm holds still (friction, a locked joint) go unseen until it moves, which a D index should say".into(),
        scenario: "pipeline".into(),
    }
}

/// The comparison rows, in the paper's order.
pub fn rows(all: &Value) -> Vec<Row> {
    let mut r = vec![
        table1(all),
        whole_robot(all),
        fig3_nominal(all),
        fig3_faulty(all),
        theta_e(all),
        fig5(all),
    ];
    r.extend(fig7(all));
    r.extend([fig8(all), s51(all), fig9(all), pipeline(all)]);
    r
}

/// The operating-point move under the paper's pole placement and under LQR, side by side: the
/// scenarios `operating-point` and `operating-point-lqr` (same move, arm, observer design rule,
/// period and encoders; only the controller's design differs). `None` unless both ran.
fn placement_against_lqr(all: &Value) -> Option<String> {
    const PP: &str = "operating-point";
    const LQR: &str = "operating-point-lqr";
    all.get(PP)?;
    all.get(LQR)?;
    let joints = |name: &str, key: &str| -> Option<Vec<f64>> {
        at(all, name, "joints")?
            .as_array()?
            .iter()
            .map(|j| j.get(key).and_then(Value::as_f64))
            .collect()
    };
    let max = |v: &[f64]| v.iter().copied().fold(0.0_f64, f64::max);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "## Pole placement against LQR on the operating-point move
"
    );
    let _ = writeln!(
        s,
        "The same move θ0 = 0 → θe on the nonlinear arm (stick–slip friction, quantised encoders, \
         1 ms), the controller designed two ways: the paper's pole placement (canonical form, the \
         control crate's default poles) and the linear–quadratic regulator on the sampled model \
         (DARE on the ZOH model). LQR weights by Bryson's rule, not tuned: Q = diag(1/θ_max²) on the \
         joint angles with θ_max the largest joint move of this scenario (60°, so the starting \
         error alone asks for about the whole voltage budget), speeds unweighted, and \
         R = diag(1/v_max²) with v_max = 10 V, the amplifier range. Both observers are placed \
         4× faster than their controller's poles (for LQR: the stable eigenvalues of the \
         Hamiltonian).\n"
    );
    let _ = writeln!(
        s,
        "| design | within 1° after [s] | peak commanded voltage [V] | time above the range [s] | largest steady error [°] | steady error per joint [°] |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for (label, name) in [
        ("pole placement (canonical)", PP),
        ("LQR (Bryson's rule)", LQR),
    ] {
        let settle = num(all, name, "settling_time")
            .map_or_else(|| "not within 1°".to_string(), |t| format!("{t:.3}"));
        let peak = max(&joints(name, "peak_command_v")?);
        let sat = max(&joints(name, "time_saturated_s")?);
        let steady = joints(name, "steady_state_error_deg")?;
        let _ = writeln!(
            s,
            "| {label} ([{name}](#{})) | {settle} | {peak:.2} | {sat:.3} | {:.3} | {} |",
            anchor(name),
            max(&steady),
            deg_list(&steady, 3)
        );
    }
    let _ = writeln!(s);
    Some(s)
}

fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// The scenarios in the paper's order (others follow, by name).
pub const PAPER_ORDER: [&str; 7] = [
    "fmea",
    "free-fall",
    "operating-point",
    "detection",
    "workspace",
    "accommodation",
    "pipeline",
];

/// The report in Markdown.
pub fn markdown(rep: &Reproduction, rows: &[Row]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Reproducing *Fault tolerance in robotics* (Noureddine, Larroque & Rotella, 2009)\n"
    );
    let _ = writeln!(
        s,
        "Written by `cargo xtask reproduce` from the scenario files in `fixtures/scenarios/` \
         (re-mint this copy with `cargo xtask reproduce --out docs/reproduction --no-csv`). The robot \
         is `fixtures/sirts.json`, whose lengths, masses and motor figures are the project's assumed \
         reference set: the paper gives none. Where the paper is inconsistent the verdicts cite the \
         project's notes on it, summarised [at the end](#notes-on-the-paper).\n"
    );
    let _ = writeln!(s, "## The paper against ours\n");
    let _ = writeln!(s, "| item | the paper | ours | verdict |");
    let _ = writeln!(s, "|---|---|---|---|");
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} ([{}](#{})) | {} |",
            cell(&r.item),
            cell(&r.paper),
            cell(&r.ours),
            r.scenario,
            anchor(&r.scenario),
            cell(&r.verdict)
        );
    }
    let _ = writeln!(s);
    let all = rep.summaries();
    if let Some(section) = placement_against_lqr(&all) {
        s.push_str(&section);
    }
    s.push_str(&real_arms(rep));
    s.push_str(&crate::reliability::section(&rep.reliability));
    s.push_str(&crate::sensitivity::section(&rep.sensitivity));
    s.push_str(&crate::sweep::section(rep.sweep.as_ref().map(|(r, _)| r)));
    let mut names: Vec<&String> = rep.outputs.keys().collect();
    names.sort_by_key(|n| {
        (
            PAPER_ORDER
                .iter()
                .position(|p| p == n)
                .unwrap_or(usize::MAX),
            *n,
        )
    });
    for name in names {
        let o = &rep.outputs[name];
        let _ = writeln!(s, "## Scenario `{name}`\n");
        let _ = writeln!(
            s,
            "`cargo xtask scenario {name} --out DIR` — kind `{}`; summary: [`{name}/summary.json`]({name}/summary.json).\n",
            o.kind
        );
        for line in &o.headline {
            let _ = writeln!(s, "- {line}");
        }
        if !o.headline.is_empty() {
            let _ = writeln!(s);
        }
        for (file, caption) in &o.plots {
            let _ = writeln!(s, "![{caption}]({name}/{file})\n");
            let _ = writeln!(s, "*{caption}.*\n");
        }
    }
    let _ = writeln!(s, "## Notes on the paper\n");
    for (n, text) in NOTES {
        let _ = writeln!(s, "- paper-notes {n}: {text}");
    }
    s
}

/// The section "Beyond the paper: real arms": one row per scenario run on another robot than the
/// paper's (the real arms of `fixtures/robots/`, with their assumed motors), with its headline
/// figures; empty when there is none.
fn real_arms(rep: &Reproduction) -> String {
    let all = rep.summaries();
    let mut rows = Vec::new();
    for (name, o) in &rep.outputs {
        let robot = at(&all, name, "robot")
            .and_then(Value::as_str)
            .unwrap_or(crate::paper::ROBOT);
        if robot == crate::paper::ROBOT {
            continue;
        }
        rows.push(format!(
            "| [{name}](#{}) | `{robot}` | {} | {} |",
            anchor(name),
            o.kind,
            cell(&o.headline.join("; "))
        ));
    }
    if rows.is_empty() {
        return String::new();
    }
    let mut s = String::from(
        "## Beyond the paper: real arms\n\n\
         The same stages on arms the paper does not treat: the URDFs of `fixtures/robots/` \
         (unchanged third-party descriptions) with the motor data of `*_assumed_motors.json` — \
         torque limits and brakes from the makers, every other motor figure ASSUMED \
         (`fixtures/robots/make_assumed_motors.py`). No pole table, threshold or operating point \
         is tuned by hand for them: the controller poles are derived for each joint from the \
         linear model and the voltage budget, and the operating points come from the scenario \
         files' tool poses or joint angles.\n\n\
         | scenario | robot | kind | result |\n|---|---|---|---|\n",
    );
    for r in rows {
        s.push_str(&r);
        s.push('\n');
    }
    s.push('\n');
    s
}

/// The notes on the paper the verdicts cite (the project's paper-notes, in one line each).
pub const NOTES: [(&str, &str); 6] = [
    (
        "#1",
        "§4.1 and §5.1 print P = (0.30, 0, 0.80) m with θ1 = arctg(Py/Px) = 60°; Py = 0 gives θ1 = 0°. We keep θ1 = 60° and the printed Px, Pz, so Py = 0.30·tan 60° = 0.520 m.",
    ),
    (
        "#2",
        "Eq. 1 drops the Coulomb term N·Fs·sgn(θ̇) that §3.2 varies: the simulated arm keeps it, the linear model of §4.2 (at rest) does not.",
    ),
    (
        "#6",
        "§5.1 asks the arm with θ3 = 0 to reach P and keep θ24 = 10°: 4 equations for 3 joints, no solution in general. We solve it as a prioritised task and report the error left.",
    ),
    (
        "#7",
        "§5.1's B4 = Px − R5 cos θ1 sin θ24 − D3 does not follow from eq. 8; the closed form is derived from eq. 8 instead.",
    ),
    (
        "#8",
        "§3.2's arm hanging vertical is outside joint 2's −15°…80° limits: the free fall ignores the limits unless mechanical stops are switched on.",
    ),
    (
        "#9",
        "Eq. 7's open interval 0° < θ1 excludes the initial position θ1 = 0: limits are closed intervals.",
    ),
];

fn anchor(name: &str) -> String {
    format!("scenario-{}", name.to_lowercase())
}

/// The comparison table for the terminal: item and verdict.
pub fn terminal_table(rows: &[Row]) -> String {
    let mut s = String::new();
    for r in rows {
        let _ = writeln!(s, "- {}\n    ours: {}\n    → {}", r.item, r.ours, r.verdict);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn table1_verdict_follows_the_numbers() {
        // The printed RPNs give "reproduced"; one wrong RPN flips the verdict.
        let mut all = json!({"fmea": {"analyses": [{
            "file": "actuators", "critical_threshold": 8, "critical": ["brake-deterioration"],
            "ranking": ["brake-deterioration"],
            "rpn": {"motor-loss": 4, "motor-deterioration": 8, "motor-inopportune": 4,
                    "brake-loss": 6, "brake-deterioration": 12, "brake-inappropriate": 6}
        }]}});
        assert!(table1(&all).verdict.starts_with("reproduced"));
        all["fmea"]["analyses"][0]["rpn"]["brake-loss"] = 9.into();
        assert!(table1(&all).verdict.starts_with("DIFFERS"));
    }

    #[test]
    fn missing_scenarios_say_so() {
        let rows = rows(&json!({}));
        assert!(rows.iter().all(|r| r.verdict.starts_with("not run")));
        assert_eq!(
            at(&json!({"a": {"b": [1, {"c": 2}]}}), "a", "b.1.c"),
            Some(&json!(2))
        );
    }
}
