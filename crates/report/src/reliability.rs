//! What the fault tolerance buys: R(t) and the MTTF of the paper's 5R arm and of the 7R xArm7,
//! with and without fault tolerance, from a fault tree generated from the FMEA
//! (`fixtures/fmea/sirts.json`), the failure rates of its FMECA extension
//! (`fixtures/fmeca/sirts.json`, **illustrative**), the arm's joint count, and the coverage
//! measured by the campaigns (`fixtures/reliability/coverage.json`) and the end-to-end
//! accommodation scenarios of the same reproduction.
//!
//! - Structure ([`ftarm_fta::arm`]): an FMEA row linked to a simulated joint fault is a
//!   per-joint mode (its item is repeated at every joint; its failure loses that joint); a row
//!   without a link is system-wide (its failure loses the task). The task survives one lost
//!   joint when the fault is covered, not two.
//! - Rate of a mode: β·α·λp (MIL-STD-1629A: the rate at which the mode occurs with its effect).
//! - Coverage of a per-joint mode whose fault kind a campaign family injects:
//!   c = P(detected within the deadline) × P(isolated correctly) × P(accommodation succeeds)
//!   = detected_in_time/effective × isolated/detected_in_time × kept/scenarios; a mode no
//!   campaign injects gets c = 0 (no credit claimed for what was not measured).

use crate::error::{Context, Result, bail};
use crate::output::{Outputs, round};
use crate::plot::{self, Panel, Series};
use ftarm_fta::arm::{Arm, ArmMode, ArmReliability};
use ftarm_fta::fmeca::Fmeca;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use std::path::Path;

/// The coverage file, relative to the repository.
pub const COVERAGE: &str = "fixtures/reliability/coverage.json";
/// The FMEA the tree is generated from.
pub const FMEA: &str = "fixtures/fmea/sirts.json";
/// Its FMECA extension (the rates).
pub const FMECA: &str = "fixtures/fmeca/sirts.json";

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CoverageFile {
    #[allow(dead_code)]
    note: String,
    deadline_s: f64,
    arms: Vec<ArmCoverage>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ArmCoverage {
    arm: String,
    accommodation_scenario: String,
    campaign: Value,
    families: Vec<Family>,
}

/// One campaign fault family's counts.
#[derive(Deserialize, Serialize, Clone)]
#[serde(deny_unknown_fields)]
struct Family {
    family: String,
    fmea_kind: String,
    injected: u64,
    effective: u64,
    detected_in_time: u64,
    isolated: u64,
}

impl Family {
    fn check(&self) -> Result<()> {
        if self.effective == 0
            || self.effective > self.injected
            || self.detected_in_time > self.effective
            || self.isolated > self.detected_in_time
        {
            bail!(
                "{COVERAGE}: family `{}` needs isolated ≤ detected_in_time ≤ effective ≤ injected, effective > 0",
                self.family
            );
        }
        Ok(())
    }
}

/// P(accommodation succeeds) from an end-to-end scenario's summary: the task resumed, no joint
/// limit passed, and the alternative configuration met at least its priority. (kept, run).
fn accommodation_kept(all: &Value, scenario: &str) -> Result<(u64, u64)> {
    let e2e = all
        .get(scenario)
        .and_then(|s| s.get("end_to_end"))
        .with_context(|| format!("{COVERAGE}: scenario `{scenario}` has no end_to_end summary"))?;
    let kept = !e2e["task_resumed_s"].is_null()
        && e2e["limits_respected"] == true
        && e2e["alternative"]["met"]
            .as_str()
            .is_some_and(|m| m != "none");
    Ok((u64::from(kept), 1))
}

/// The mode list of the generated tree: every FMECA mode with its FMEA row's structure.
fn modes(fmea: &ftarm_fmea::Analysis, fmeca: &Fmeca, fam: &[Family], acc: f64) -> Vec<ArmMode> {
    let mut out = Vec::new();
    for item in &fmeca.items {
        for m in &item.modes {
            let link = fmea
                .rows
                .iter()
                .find(|r| r.id == m.fmea_row)
                .and_then(|r| r.fault.as_ref());
            let coverage = link
                .and_then(|l| fam.iter().find(|f| f.fmea_kind == l.kind()))
                .map_or(0.0, |f| f.isolated as f64 / f.effective as f64 * acc);
            out.push(ArmMode {
                id: m.fmea_row.clone(),
                rate: m.beta * m.alpha * item.failure_rate,
                per_joint: link.is_some(),
                coverage,
            });
        }
    }
    out
}

/// The times of the curves [h]: 0 to 10 years in steps of 0.1 year (index 10 is 1 year).
fn times() -> Vec<f64> {
    (0..=100).map(|i| i as f64 * 876.0).collect()
}

/// One arm's figures for the summary.
fn arm_summary(a: &ArmCoverage, arm: &Arm, r: &ArmReliability, kept: (u64, u64)) -> Value {
    let at = |t: f64| {
        r.curve
            .iter()
            .find(|p| (p.0 - t).abs() < 1e-9)
            .map(|p| (round(p.1, 6), round(p.2, 6)))
    };
    let coverage: serde_json::Map<String, Value> = arm
        .modes
        .iter()
        .filter(|m| m.per_joint)
        .map(|m| (m.id.clone(), json!(round(m.coverage, 6))))
        .collect();
    json!({
        "arm": a.arm,
        "joints": arm.joints,
        "campaign": a.campaign,
        "families": a.families,
        "accommodation": {"scenario": a.accommodation_scenario, "kept": kept.0, "run": kept.1},
        "per_joint_modes": arm.modes.iter().filter(|m| m.per_joint).count(),
        "system_modes": arm.modes.iter().filter(|m| !m.per_joint).count(),
        "coverage": coverage,
        "mttf_without_h": round(r.mttf_without, 1),
        "mttf_with_h": round(r.mttf_with, 1),
        "r_1y": at(8760.0),
        "r_5y": at(5.0 * 8760.0),
    })
}

fn panel(label: &str, r: &ArmReliability) -> Panel {
    let pts = |f: fn(&(f64, f64, f64)) -> f64| -> Vec<(f64, f64)> {
        r.curve.iter().map(|p| (p.0 / 8760.0, f(p))).collect()
    };
    Panel {
        title: format!(
            "{label}: MTTF {:.0} h without, {:.0} h with fault tolerance",
            r.mttf_without, r.mttf_with
        ),
        y_label: "R(t) = P(task kept) [1]".into(),
        series: vec![
            Series::dashed("without fault tolerance", pts(|p| p.1), plot::COLORS[1]),
            Series::solid(
                "with fault tolerance (measured coverage)",
                pts(|p| p.2),
                plot::COLORS[0],
            ),
        ],
        ..Panel::default()
    }
}

/// Computes the section's figures; `all` is every scenario's summary (for the accommodation).
pub fn run(all: &Value, repo: &Path, render: bool) -> Result<Outputs> {
    let read = |rel: &str| {
        std::fs::read_to_string(repo.join(rel)).with_context(|| format!("reading {rel}"))
    };
    let cov: CoverageFile = serde_json::from_str(&read(COVERAGE)?).context(COVERAGE)?;
    let fmea = ftarm_fmea::Analysis::from_path(&repo.join(FMEA)).context(FMEA)?;
    let fmeca = Fmeca::from_json_str(FMECA, &read(FMECA)?).context(FMECA)?;
    let ids: Vec<&str> = fmea.rows.iter().map(|r| r.id.as_str()).collect();
    fmeca.validate(Some(&ids)).context(FMECA)?;
    let mut out = Outputs::new("reliability", "reliability", render);
    let (mut arms, mut panels) = (Vec::new(), Vec::new());
    for a in &cov.arms {
        a.families.iter().try_for_each(Family::check)?;
        let kept = accommodation_kept(all, &a.accommodation_scenario)?;
        let joints = crate::load_named(&a.accommodation_scenario)?.robot.dof();
        let arm = Arm {
            name: a.arm.clone(),
            joints,
            modes: modes(&fmea, &fmeca, &a.families, kept.0 as f64 / kept.1 as f64),
        };
        let r = arm.reliability(&times()).with_context(|| a.arm.clone())?;
        out.say(format!(
            "{}: MTTF {:.0} h without fault tolerance, {:.0} h with it; R(1 year) {:.4} → {:.4}",
            a.arm, r.mttf_without, r.mttf_with, r.curve[10].1, r.curve[10].2
        ));
        arms.push(arm_summary(a, &arm, &r, kept));
        panels.push(panel(&a.arm, &r));
    }
    out.summary.put("deadline_s", cov.deadline_s, "s");
    out.summary.put("arms", arms, "see field names (hours)");
    out.summary.put(
        "rates",
        "illustrative (fixtures/fmeca/sirts.json cites no source)",
        "-",
    );
    out.svg(
        "reliability.svg",
        "R(t) of the 5R and the 7R arm without and with fault tolerance (coverage from the campaigns; rates illustrative)",
        || plot::time_series("What the fault tolerance buys (illustrative rates)", "t [years]", &panels),
    )?;
    Ok(out)
}

/// The report's section "What the fault tolerance buys", from [`run`]'s outputs.
pub fn section(o: &Outputs) -> String {
    let all = o.summary_json();
    let mut s = String::from(
        "## What the fault tolerance buys\n\n\
         A fault tree of each arm is generated from the FMEA `fixtures/fmea/sirts.json` and the \
         arm's joint count (`ftarm_fta::arm`): a row linked to a simulated joint fault is a \
         per-joint mode, repeated at every joint, whose failure loses that joint; a row without \
         a link is system-wide and loses the task. The task is lost when a system-wide mode \
         fails, when two joints are lost, or when one is lost and the fault tolerance does not \
         cover it. Each mode fails at β·α·λp from `fixtures/fmeca/sirts.json`: **every rate is \
         ILLUSTRATIVE** (no cited source; the 7R arm uses the same per-joint rates). Coverage \
         c = P(detected within the deadline) × P(isolated correctly) × P(accommodation \
         succeeds), a late or wrong detection being uncovered, combined with the tree by the \
         separable method of Amari, Dugan & Misra (1999); a mode no campaign injects gets \
         c = 0. Without fault tolerance every c is 0 and the first failure loses the task.\n\n",
    );
    let deadline = all["deadline_s"].as_f64().unwrap_or(f64::NAN);
    for a in all["arms"].as_array().into_iter().flatten() {
        s.push_str(&arm_section(a, deadline));
    }
    s.push_str("![R(t) without and with fault tolerance](reliability/reliability.svg)\n\n");
    s.push_str("*R(t) of the 5R and the 7R arm without (dashed) and with (solid) fault tolerance; rates illustrative.*\n\n");
    s
}

fn arm_section(a: &Value, deadline: f64) -> String {
    let c = &a["campaign"];
    let acc = &a["accommodation"];
    let mut s = format!(
        "### {} ({} joints)\n\nCampaign `{}` on `{}`, {} runs, seed {} (`{}`; {}). \
         P(accommodation succeeds) = {}/{}: the end-to-end scenario [`{}`](#scenario-{}) \
         (task resumed, no joint limit passed, the alternative met its priority) — one \
         fault, so a point, not a statistical estimate.\n\n\
         | family (FMEA kind) | injected | effective | detected ≤ {} ms | isolated right | c |\n|---|---|---|---|---|---|\n",
        a["arm"].as_str().unwrap_or("?"),
        a["joints"],
        c["spec"].as_str().unwrap_or("?"),
        c["robot"].as_str().unwrap_or("?"),
        c["runs"],
        c["seed"],
        c["command"].as_str().unwrap_or("?"),
        c["source"].as_str().unwrap_or("?"),
        acc["kept"],
        acc["run"],
        acc["scenario"].as_str().unwrap_or("?"),
        acc["scenario"].as_str().unwrap_or("?"),
        deadline * 1e3,
    );
    let p_acc = acc["kept"].as_f64().unwrap_or(0.0) / acc["run"].as_f64().unwrap_or(1.0);
    for f in a["families"].as_array().into_iter().flatten() {
        let (eff, det, iso) = (&f["effective"], &f["detected_in_time"], &f["isolated"]);
        let c = iso.as_f64().unwrap_or(0.0) / eff.as_f64().unwrap_or(1.0) * p_acc;
        s.push_str(&format!(
            "| {} ({}) | {} | {eff} | {det}/{eff} | {iso}/{det} | {c:.6} |\n",
            f["family"].as_str().unwrap_or("?"),
            f["fmea_kind"].as_str().unwrap_or("?"),
            f["injected"],
        ));
    }
    let cov: Vec<String> = a["coverage"]
        .as_object()
        .into_iter()
        .flatten()
        .map(|(k, v)| format!("{k} {v}"))
        .collect();
    let r = |key: &str, i: usize| a[key][i].as_f64().map_or("?".into(), |v| format!("{v:.4}"));
    s.push_str(&format!(
        "\nPer-joint modes and their c: {}; system-wide modes: {}.\n\n\
         | | without fault tolerance | with it |\n|---|---|---|\n\
         | MTTF [h] | {} | {} |\n| R(1 year) | {} | {} |\n| R(5 years) | {} | {} |\n\n",
        cov.join(", "),
        a["system_modes"],
        a["mttf_without_h"],
        a["mttf_with_h"],
        r("r_1y", 0),
        r("r_1y", 1),
        r("r_5y", 0),
        r("r_5y", 1),
    ));
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Summaries of two end-to-end scenarios that kept the task.
    fn kept() -> Value {
        let e2e = json!({"end_to_end": {"task_resumed_s": 4.6, "limits_respected": true,
                                        "alternative": {"met": "orientation"}}});
        json!({"accommodation": e2e, "accommodation-xarm7": e2e})
    }

    #[test]
    fn coverage_is_traced_to_the_campaign_counts() {
        let o = run(&kept(), &crate::repo_root(), false).unwrap();
        let s = o.summary_json();
        let arms = s["arms"].as_array().unwrap();
        assert_eq!(
            (arms[0]["joints"].as_u64(), arms[1]["joints"].as_u64()),
            (Some(5), Some(7))
        );
        let c5 = &arms[0]["coverage"];
        // Amplifier stuck (board-inopportune, motor-inopportune): 279 of 280 effective faults
        // isolated right within 50 ms; encoder offset 275/275; a torque loss is not injected.
        assert_eq!(
            c5["motor-inopportune"].as_f64(),
            Some(round(279.0 / 280.0, 6))
        );
        assert_eq!(c5["encoder-deterioration"].as_f64(), Some(1.0));
        assert_eq!(c5["motor-loss"].as_f64(), Some(0.0));
        assert_eq!(
            arms[1]["coverage"]["motor-deterioration"].as_f64(),
            Some(round(139.0 / 145.0, 6))
        );
        for a in arms {
            assert!(a["mttf_with_h"].as_f64() > a["mttf_without_h"].as_f64());
        }
    }

    #[test]
    fn a_failed_accommodation_gives_no_credit() {
        let mut all = kept();
        all["accommodation"]["end_to_end"]["alternative"]["met"] = json!("none");
        let o = run(&all, &crate::repo_root(), false).unwrap();
        let a = &o.summary_json()["arms"][0];
        assert_eq!(a["accommodation"]["kept"], 0);
        assert_eq!(a["mttf_with_h"], a["mttf_without_h"]);
        let e = run(&json!({}), &crate::repo_root(), false).unwrap_err();
        assert!(e.line().contains("no end_to_end summary"), "{}", e.line());
    }
}
