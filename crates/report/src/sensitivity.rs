//! How far the paper's conclusions rest on the assumed robot figures (issue 23).
//!
//! The paper gives no length, mass, inertia or motor figure for its arm, so every one in
//! `fixtures/sirts.json` is the project's assumption (shared/design/robot.md). Here each group of
//! assumed figures is scaled by ½ and by 2, one group at a time, the arm rebuilt (and validated:
//! a scaling that breaks a physical condition is reported, not run), and three of the paper's
//! results computed again on it, from the paper's own scenario files:
//!
//! - §4.3 (Fig. 7, scenario `detection`): the delay from the onset of the stuck amplifier to the
//!   first alarm, whether the alarm is isolated to the faulty joint, and the false alarms. The
//!   controller is designed again for the scaled arm (the same poles) and the monitor takes its
//!   default scales from the scaled model, as a user with that arm would have them;
//! - §3.2 (Fig. 3, scenario `free-fall`): θ₂ after the free fall, nominal and with joint 2's
//!   Coulomb friction × 100 (stick–slip treatment), and whether the paper's conclusion, that the
//!   faulty joint travels less, still holds (|θ₂ faulty| < ½·|θ₂ nominal|, the report's test);
//! - §5.1 (scenario `accommodation`): the position error of the orientation-first alternative
//!   configuration with joint 3 locked, and the orientation error of the position-first one. These
//!   are kinematic: only the lengths move them.
//!
//! Every variant runs in parallel (rayon) and is deterministic; what cannot be computed on a
//! variant (a target out of reach, a design that fails) is recorded with its reason.

use crate::error::{Context, Result, bail};
use crate::output::{Outputs, round};
use crate::scenarios::{accommodation, detection, free_fall};
use crate::spec::Scenario;
use ftarm_dynamics::scenario::free_fall as simulate_free_fall;
use ftarm_dynamics::{CoulombFriction, Model};
use ftarm_kinematics::robot::{LinkFile, Placement};
use ftarm_kinematics::{Actuator, Robot, RobotFile};
use rayon::prelude::*;
use serde::Serialize;
use std::fmt::Write as _;
use std::sync::Arc;

/// The scale factors applied to each group of figures: a factor of two either way, the range
/// within which an assumed figure of an arm of this size could plausibly be wrong.
pub const FACTORS: [f64; 2] = [0.5, 2.0];

/// A group of assumed figures, scaled together.
struct Group {
    /// Short name (the table's first column).
    name: &'static str,
    /// What is scaled, and what is kept.
    what: &'static str,
    /// Scales the group by `k` in the robot file.
    apply: fn(&mut RobotFile, f64),
}

fn links(f: &mut RobotFile, mut g: impl FnMut(&mut LinkFile)) {
    f.joints
        .iter_mut()
        .filter_map(|j| j.link.as_mut())
        .for_each(&mut g);
}

fn actuators(f: &mut RobotFile, mut g: impl FnMut(&mut Actuator)) {
    f.joints
        .iter_mut()
        .filter_map(|j| j.actuator.as_mut())
        .for_each(&mut g);
}

fn scale_inertia(i: &mut [[f64; 3]; 3], k: f64) {
    i.iter_mut().flatten().for_each(|x| *x *= k);
}

fn scale_lengths(f: &mut RobotFile, k: f64) {
    for j in &mut f.joints {
        match &mut j.placement {
            Placement::Mdh { d, r, .. } => (*d, *r) = (*d * k, *r * k),
            Placement::Dh { d, a, .. } => (*d, *a) = (*d * k, *a * k),
            Placement::General(g) => g.xyz.iter_mut().for_each(|x| *x *= k),
        }
    }
    if let Some(t) = &mut f.tool {
        t.xyz.iter_mut().for_each(|x| *x *= k);
    }
}

const GROUPS: [Group; 11] = [
    Group {
        name: "link masses",
        what: "every link's mass and inertia about its centre of mass (the same shapes, a denser material)",
        apply: |f, k| {
            links(f, |l| {
                l.mass *= k;
                scale_inertia(&mut l.inertia, k);
            })
        },
    },
    Group {
        name: "centres of mass",
        what: "every link's centre-of-mass offset (mass and inertia about the centre kept)",
        apply: |f, k| links(f, |l| l.com.iter_mut().for_each(|c| *c *= k)),
    },
    Group {
        name: "link inertias",
        what: "every link's inertia about its centre of mass (mass kept)",
        apply: |f, k| links(f, |l| scale_inertia(&mut l.inertia, k)),
    },
    Group {
        name: "lengths",
        what: "R1, D3, D4, R5: every placement offset (the target position kept, so θe moves)",
        apply: scale_lengths,
    },
    Group {
        name: "rotor inertia Ia",
        what: "every motor's rotor inertia",
        apply: |f, k| actuators(f, |a| a.rotor_inertia *= k),
    },
    Group {
        name: "gear ratio N",
        what: "every gear ratio (reflected inertia, friction and torque at the joint, encoder resolution follow; servo poles kept)",
        apply: |f, k| actuators(f, |a| a.gear_ratio *= k),
    },
    Group {
        name: "viscous Fv",
        what: "every motor-side viscous coefficient",
        apply: |f, k| actuators(f, |a| a.viscous *= k),
    },
    Group {
        name: "Coulomb Fs",
        what: "every motor-side Coulomb level (the free fall's faulty joint keeps its × 100 on top)",
        apply: |f, k| actuators(f, |a| a.coulomb *= k),
    },
    Group {
        name: "torque constant Kc",
        what: "every motor's torque constant",
        apply: |f, k| actuators(f, |a| a.torque_constant *= k),
    },
    Group {
        name: "amplifier gain K",
        what: "every amplifier's gain",
        apply: |f, k| actuators(f, |a| a.amplifier_gain *= k),
    },
    Group {
        name: "encoder counts",
        what: "every encoder's counts per motor revolution (rounded)",
        apply: |f, k| {
            actuators(f, |a| {
                a.encoder_counts = ((f64::from(a.encoder_counts) * k).round() as u32).max(1)
            })
        },
    },
];

/// The three results on one variant of the arm; `None` with the reason in `*_error` where the
/// stage could not be computed.
#[derive(Debug, Clone, Serialize, Default)]
pub struct Outcome {
    /// The group scaled (`reference` for the assumed set itself).
    pub group: String,
    /// Its factor (1 for the reference).
    pub factor: f64,
    /// Why the scaled robot file was refused, if it was.
    pub robot_error: Option<String>,
    /// §4.3: onset to first alarm [s].
    pub detection_delay_s: Option<f64>,
    /// §4.3: the joint the alarm was isolated to (1-based).
    pub isolated_joint: Option<usize>,
    /// §4.3: the faulty joint (1-based).
    pub fault_joint: Option<usize>,
    /// §4.3: alarms before the onset.
    pub false_alarms: Option<usize>,
    /// §4.3: why the detection run failed, if it did.
    pub detection_error: Option<String>,
    /// §3.2: θ₂ at the end of the free fall, nominal arm, stick–slip friction [deg].
    pub fall_nominal_q2_deg: Option<f64>,
    /// §3.2: the same with joint 2's Coulomb friction × 100 [deg].
    pub fall_faulty_q2_deg: Option<f64>,
    /// §3.2: whether |θ₂ faulty| < ½·|θ₂ nominal| (the paper's conclusion).
    pub fall_conclusion_holds: Option<bool>,
    /// §3.2: why the free fall failed, if it did.
    pub fall_error: Option<String>,
    /// §5.1: position error of the orientation-first configuration [m].
    pub locked_position_error_m: Option<f64>,
    /// §5.1: orientation error of the position-first configuration [rad].
    pub locked_orientation_error_rad: Option<f64>,
    /// §5.1: why the locked-joint IK failed, if it did.
    pub locked_error: Option<String>,
}

/// The paper's three scenario files, which must share one robot file.
pub struct Scenarios {
    /// `detection` (§4.3).
    pub detection: Scenario,
    /// `free-fall` (§3.2).
    pub free_fall: Scenario,
    /// `accommodation` (§5.1).
    pub accommodation: Scenario,
}

impl Scenarios {
    /// The committed scenario files of the paper.
    pub fn paper() -> Result<Self> {
        let s = Self {
            detection: crate::load_named("detection")?,
            free_fall: crate::load_named("free-fall")?,
            accommodation: crate::load_named("accommodation")?,
        };
        let p = &s.detection.robot_path;
        if s.free_fall.robot_path != *p || s.accommodation.robot_path != *p {
            bail!(
                "sensitivity: the detection, free-fall and accommodation scenarios must use one robot file"
            );
        }
        Ok(s)
    }

    fn with_robot(s: &Scenario, robot: &Robot) -> Scenario {
        Scenario {
            robot: robot.clone(),
            ..s.clone()
        }
    }
}

/// The names of the groups of figures, in the table's order.
pub fn group_names() -> Vec<&'static str> {
    GROUPS.iter().map(|g| g.name).collect()
}

/// One variant: `group` (one of [`group_names`], or `reference` with factor 1) scaled by
/// `factor`. Errors: an unknown group, a factor that is not positive and finite.
pub fn variant(s: &Scenarios, group: &str, factor: f64) -> Result<Outcome> {
    if !(factor > 0.0 && factor.is_finite()) {
        bail!("sensitivity: factor {factor} is not a positive number");
    }
    let mut file = s.detection.robot.description().clone();
    if group != "reference" {
        let g = GROUPS.iter().find(|g| g.name == group).with_context(|| {
            format!(
                "sensitivity: no group '{group}' (known: {})",
                group_names().join(", ")
            )
        })?;
        (g.apply)(&mut file, factor);
    }
    Ok(outcome(
        s,
        group,
        factor,
        Robot::new(file).map_err(|e| e.to_string()),
    ))
}

/// Every variant: the reference, then each group at each of [`FACTORS`].
pub fn outcomes(s: &Scenarios) -> Result<Vec<Outcome>> {
    let mut variants = vec![("reference", 1.0)];
    for g in &GROUPS {
        variants.extend(FACTORS.map(|k| (g.name, k)));
    }
    variants
        .par_iter()
        .map(|&(name, k)| variant(s, name, k))
        .collect()
}

fn outcome(
    s: &Scenarios,
    group: &str,
    factor: f64,
    robot: std::result::Result<Robot, String>,
) -> Outcome {
    let mut o = Outcome {
        group: group.to_string(),
        factor,
        ..Outcome::default()
    };
    let robot = match robot {
        Ok(r) => r,
        Err(e) => {
            o.robot_error = Some(e);
            return o;
        }
    };
    match detection::simulate(&Scenarios::with_robot(&s.detection, &robot)) {
        Ok((_, run)) => {
            let r = &run.report;
            o.detection_delay_s = r.detection_delay;
            o.isolated_joint = r.isolated_joint;
            o.false_alarms = Some(r.false_alarms);
            o.fault_joint = detection::the_fault(&s.detection)
                .ok()
                .map(|f| f.kind.joint() + 1);
        }
        Err(e) => o.detection_error = Some(e.line()),
    }
    match fall(&Scenarios::with_robot(&s.free_fall, &robot)) {
        Ok((n, f)) => {
            o.fall_nominal_q2_deg = Some(n);
            o.fall_faulty_q2_deg = Some(f);
            o.fall_conclusion_holds = Some(f.abs() < 0.5 * n.abs());
        }
        Err(e) => o.fall_error = Some(e.line()),
    }
    match accommodation::static_errors(&Scenarios::with_robot(&s.accommodation, &robot)) {
        Ok([(pos, _), (_, ori)]) => {
            o.locked_position_error_m = Some(pos);
            o.locked_orientation_error_rad = Some(ori);
        }
        Err(e) => o.locked_error = Some(e.line()),
    }
    o
}

/// θ₂ at the end of the free fall [deg], nominal and faulty, under stick–slip friction alone
/// (the treatment the report's verdict reads).
fn fall(scn: &Scenario) -> Result<(f64, f64)> {
    let model = Arc::new(Model::new(&scn.robot).context("building the dynamic model")?);
    let mut opts = free_fall::options(scn)?;
    opts.treatments = vec![CoulombFriction::StickSlip];
    let rep = simulate_free_fall(&model, &opts).context("free-fall simulation")?;
    let q2 = |faulty| {
        rep.case("stick_slip", faulty)
            .and_then(|c| c.final_q_deg.get(1).copied())
            .context("free-fall: no stick-slip case with a joint 2")
    };
    Ok((q2(false)?, q2(true)?))
}

/// Runs every variant of the paper's scenarios: the summary holds the table's rows, the
/// headline one sentence per result.
pub fn run(render: bool) -> Result<Outputs> {
    let s = Scenarios::paper()?;
    let rows = outcomes(&s)?;
    let mut out = Outputs::new("sensitivity", "sensitivity", render);
    out.summary.put("factors", FACTORS, "1");
    out.summary.put(
        "groups",
        GROUPS
            .iter()
            .map(|g| serde_json::json!({"name": g.name, "what": g.what}))
            .collect::<Vec<_>>(),
        "",
    );
    let rounded: Vec<Outcome> = rows.iter().map(rounded).collect();
    out.summary
        .put("rows", &rounded, "s, deg, m, rad (see field names)");
    for line in sentences(&rows) {
        out.say(line);
    }
    Ok(out)
}

fn rounded(o: &Outcome) -> Outcome {
    let r = |v: Option<f64>, d| v.map(|x| round(x, d));
    Outcome {
        detection_delay_s: r(o.detection_delay_s, 6),
        fall_nominal_q2_deg: r(o.fall_nominal_q2_deg, 4),
        fall_faulty_q2_deg: r(o.fall_faulty_q2_deg, 4),
        locked_position_error_m: r(o.locked_position_error_m, 6),
        locked_orientation_error_rad: r(o.locked_orientation_error_rad, 6),
        ..o.clone()
    }
}

/// Whether the §4.3 conclusion holds on a variant: detected within 20 ms, isolated to the
/// faulty joint, no false alarm (the report's verdict on Fig. 7).
fn detection_holds(o: &Outcome) -> bool {
    matches!(o.detection_delay_s, Some(d) if (0.0..=0.02).contains(&d))
        && o.isolated_joint.is_some()
        && o.isolated_joint == o.fault_joint
        && o.false_alarms == Some(0)
}

/// The headline: for each result, over which variants it holds.
fn sentences(rows: &[Outcome]) -> Vec<String> {
    let failing = |test: &dyn Fn(&Outcome) -> bool| -> Vec<String> {
        rows.iter()
            .filter(|o| !test(o))
            .map(|o| format!("{} × {}", o.group, o.factor))
            .collect()
    };
    let say = |what: &str, bad: Vec<String>| {
        if bad.is_empty() {
            format!("{what}: holds on all {} variants", rows.len())
        } else {
            format!(
                "{what}: holds on {} of {} variants; not on {}",
                rows.len() - bad.len(),
                rows.len(),
                bad.join(", ")
            )
        }
    };
    let locked = rows
        .iter()
        .filter_map(|o| o.locked_position_error_m)
        .map(|e| e * 1e3);
    let (lo, hi) = locked.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), e| {
        (a.min(e), b.max(e))
    });
    vec![
        say(
            "§4.3 (stuck amplifier detected within 20 ms, isolated to its joint, no false alarm)",
            failing(&detection_holds),
        ),
        say(
            "§3.2 (the joint with 100 × friction falls less than half as far)",
            failing(&|o| o.fall_conclusion_holds == Some(true)),
        ),
        format!(
            "§5.1 (joint 3 locked): the orientation-first configuration misses P by {lo:.1}–{hi:.1} mm over the variants; only the lengths move it"
        ),
    ]
}

/// The report's section: the table and the sentences.
pub fn section(o: &Outputs) -> String {
    let all = o.summary_json();
    let mut s = String::from(
        "## Sensitivity to the assumed robot figures\n\n\
         The paper gives no length, mass, inertia or motor figure for its arm; `fixtures/sirts.json` \
         is an assumed set. Each group of figures below is scaled by ½ and by 2, one group at a \
         time, and three of the paper's results are computed again on the scaled arm from the \
         paper's scenario files (`ftarm_report::sensitivity`): §4.3's detection of the stuck \
         amplifier (the controller designed again with the same poles, the monitor on the scaled \
         model's default scales), §3.2's free fall (stick–slip friction), §5.1's locked-joint \
         configurations.\n\n",
    );
    for line in &o.headline {
        let _ = writeln!(s, "- {line}");
    }
    s.push_str(
        "\n| group | × | §4.3 delay [ms] | isolated (fault) | false alarms | §3.2 θ₂(5 s) nominal / faulty [°] | holds | §5.1 position error [mm] | §5.1 orientation error [°] |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    let mut notes = Vec::new();
    for r in all["rows"].as_array().into_iter().flatten() {
        s.push_str(&row_line(r));
        let name = format!("{} × {}", r["group"].as_str().unwrap_or("?"), r["factor"]);
        for (key, stage) in [
            ("robot_error", "the robot file is refused"),
            ("detection_error", "§4.3 not computed"),
            ("fall_error", "§3.2 not computed"),
            ("locked_error", "§5.1 not computed"),
        ] {
            if let Some(e) = r[key].as_str() {
                notes.push(format!("- {name}: {stage}: {e}\n"));
            }
        }
    }
    s.push('\n');
    for n in notes {
        s.push_str(&n);
    }
    s.push_str("\nThe groups:\n");
    for g in all["groups"].as_array().into_iter().flatten() {
        let _ = writeln!(
            s,
            "- {}: {}",
            g["name"].as_str().unwrap_or("?"),
            g["what"].as_str().unwrap_or("?")
        );
    }
    s.push('\n');
    s
}

/// One row of the section's table, from a summary row.
fn row_line(r: &serde_json::Value) -> String {
    let f = |v: &serde_json::Value, scale: f64, d: usize| {
        v.as_f64()
            .map_or("—".to_string(), |x| format!("{:.*}", d, x * scale))
    };
    let int = |v: &serde_json::Value| v.as_u64().map_or("—".into(), |j| j.to_string());
    format!(
        "| {} | {} | {} | {} ({}) | {} | {} / {} | {} | {} | {} |\n",
        r["group"].as_str().unwrap_or("?"),
        r["factor"],
        f(&r["detection_delay_s"], 1e3, 1),
        int(&r["isolated_joint"]),
        int(&r["fault_joint"]),
        int(&r["false_alarms"]),
        f(&r["fall_nominal_q2_deg"], 1.0, 1),
        f(&r["fall_faulty_q2_deg"], 1.0, 1),
        r["fall_conclusion_holds"]
            .as_bool()
            .map_or("—", |b| if b { "yes" } else { "no" }),
        f(&r["locked_position_error_m"], 1e3, 1),
        f(
            &r["locked_orientation_error_rad"],
            180.0 / std::f64::consts::PI,
            2
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn committed() -> serde_json::Value {
        let p = crate::repo_root().join("docs/reproduction/summary.json");
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
    }

    /// The reference variant runs reduced versions of the three scenarios (the free fall under
    /// one friction treatment, the locked-joint IK without its figures and end-to-end run): on
    /// the assumed set they must give the committed full scenarios' figures.
    #[test]
    fn the_reference_variant_gives_the_scenarios_figures() {
        let s = Scenarios::paper().unwrap();
        let o = variant(&s, "reference", 1.0).unwrap();
        let all = committed();
        let close = |a: f64, b: f64, tol: f64| (a - b).abs() <= tol;
        let d = all["detection"]["detection_delay"].as_f64().unwrap();
        assert!(close(o.detection_delay_s.unwrap(), d, 1e-9), "{o:?}");
        assert_eq!(o.isolated_joint, Some(3));
        assert_eq!(o.fault_joint, Some(3));
        assert_eq!(o.false_alarms, Some(0));
        let q2 = |faulty: bool| {
            all["free-fall"]["cases"]
                .as_array()
                .unwrap()
                .iter()
                .find(|c| c["friction"] == "stick_slip" && c["faulty"] == faulty)
                .unwrap()["final_q_deg"][1]
                .as_f64()
                .unwrap()
        };
        // The committed angles are rounded to 0.01°.
        assert!(
            close(o.fall_nominal_q2_deg.unwrap(), q2(false), 0.006),
            "{o:?}"
        );
        assert!(
            close(o.fall_faulty_q2_deg.unwrap(), q2(true), 0.006),
            "{o:?}"
        );
        assert_eq!(o.fall_conclusion_holds, Some(true));
        let pe = all["accommodation"]["orientation_first"]["position_error_m"]
            .as_f64()
            .unwrap();
        assert!(close(o.locked_position_error_m.unwrap(), pe, 1e-6), "{o:?}");
    }

    /// The arm's dynamics see the torque constant and the amplifier gain only as their product
    /// N·Kc·K (eq. 1): doubling either must change every result in the same way, bit for bit.
    #[test]
    fn torque_constant_and_amplifier_gain_enter_as_their_product() {
        let s = Scenarios::paper().unwrap();
        let a = variant(&s, "torque constant Kc", 2.0).unwrap();
        let b = variant(&s, "amplifier gain K", 2.0).unwrap();
        let strip = |o: &Outcome| {
            let mut v = serde_json::to_value(o).unwrap();
            v.as_object_mut().unwrap().remove("group");
            v
        };
        assert_eq!(strip(&a), strip(&b));
        assert!(a.detection_delay_s.is_some(), "{a:?}");
    }

    #[test]
    fn unknown_groups_and_bad_factors_are_refused_by_name() {
        let s = Scenarios::paper().unwrap();
        let e = variant(&s, "paint colour", 2.0).unwrap_err().line();
        assert!(
            e.contains("paint colour") && e.contains("gear ratio N"),
            "{e}"
        );
        for k in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = variant(&s, "lengths", k).unwrap_err().line();
            assert!(e.contains("factor"), "{e}");
        }
    }
}
