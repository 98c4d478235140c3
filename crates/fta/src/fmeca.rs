//! FMECA criticality analysis, MIL-STD-1629A task 102 (quantitative approach).
//!
//! For each failure mode of an item with part failure rate λp:
//!
//! - the **mode criticality** Cm = β·α·λp·t, with α the mode's share of the item's
//!   failures (the mode ratio; an item's α sum to at most 1), β the conditional probability
//!   that the mode produces the stated severity (the failure effect probability, 1.0 actual
//!   loss, 0.1–1.0 probable, 0–0.1 possible) and t the operating time;
//! - the **item criticality** per severity class, Cr = Σ Cm over the item's modes of that
//!   class.
//!
//! The input extends an FMEA file's rows (by their `id`) with λp, α and β. Each rate carries
//! its provenance: an item without `rate_source` is marked *illustrative* in the report.
//! [`criticality_matrix_svg`] draws the criticality matrix: severity class across, log₁₀ Cm
//! up, one point per mode.

use crate::FtaError;
use serde::{Deserialize, Serialize};

/// MIL-STD-1629A severity classification.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Severity {
    /// Category I, catastrophic: death or system loss.
    I,
    /// Category II, critical: severe injury or major system damage.
    II,
    /// Category III, marginal: minor injury or damage, delay or degradation.
    III,
    /// Category IV, minor: unscheduled maintenance or repair.
    IV,
}

impl Severity {
    /// 0 for I … 3 for IV.
    pub fn index(self) -> usize {
        self as usize
    }
}

/// One failure mode of an item.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mode {
    /// The FMEA row (its `id`) this mode extends.
    pub fmea_row: String,
    /// The failure mode ratio α ∈ [0, 1].
    pub alpha: f64,
    /// The failure effect probability β ∈ [0, 1].
    pub beta: f64,
    /// The severity class.
    pub severity: Severity,
}

/// An item (a part) with its failure rate and modes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Item {
    /// The item's name.
    pub item: String,
    /// The part failure rate λp [failures per hour].
    pub failure_rate: f64,
    /// Where λp comes from (handbook, table, datasheet); absent: illustrative.
    #[serde(default)]
    pub rate_source: Option<String>,
    /// Its failure modes.
    pub modes: Vec<Mode>,
}

/// A criticality analysis: the items and the operating time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fmeca {
    /// The system.
    pub system: String,
    /// Free text: where the figures come from.
    #[serde(default)]
    pub note: Option<String>,
    /// The operating time t [h] (the mission phase duration).
    pub operating_time: f64,
    /// The items.
    pub items: Vec<Item>,
}

/// The criticality of one mode.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ModeCriticality {
    /// The item.
    pub item: String,
    /// The FMEA row.
    pub fmea_row: String,
    /// Its severity class.
    pub severity: Severity,
    /// Cm = β·α·λp·t.
    pub cm: f64,
    /// True when the item's λp has no cited source.
    pub illustrative: bool,
}

/// The criticality of one item per severity class.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ItemCriticality {
    /// The item.
    pub item: String,
    /// Cr for classes I, II, III, IV.
    pub cr: [f64; 4],
    /// True when the item's λp has no cited source.
    pub illustrative: bool,
}

/// The result of task 102.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Report {
    /// Every mode's Cm.
    pub modes: Vec<ModeCriticality>,
    /// Every item's Cr per class.
    pub items: Vec<ItemCriticality>,
}

impl Fmeca {
    /// Parses the JSON form.
    pub fn from_json_str(name: &str, text: &str) -> Result<Self, FtaError> {
        serde_json::from_str(text).map_err(|error| FtaError::Json {
            file: name.to_string(),
            error,
        })
    }

    /// Checks the ranges: t > 0, λp ≥ 0, α and β in [0, 1], an item's α summing to ≤ 1, and
    /// every `fmea_row` among `known_rows` when given (the FMEA file's ids).
    pub fn validate(&self, known_rows: Option<&[&str]>) -> Result<(), FtaError> {
        let bad = |who: &str, what: &str, v: f64, range: &'static str| FtaError::Fmeca {
            who: who.to_string(),
            what: what.to_string(),
            value: v,
            range,
        };
        if !(self.operating_time > 0.0 && self.operating_time.is_finite()) {
            return Err(bad("operating time", "t", self.operating_time, "(0, ∞)"));
        }
        for it in &self.items {
            if !(it.failure_rate >= 0.0 && it.failure_rate.is_finite()) {
                return Err(bad(&it.item, "λp", it.failure_rate, "[0, ∞)"));
            }
            let mut sum = 0.0;
            for m in &it.modes {
                let who = format!("{} / {}", it.item, m.fmea_row);
                if !(0.0..=1.0).contains(&m.alpha) {
                    return Err(bad(&who, "α", m.alpha, "[0, 1]"));
                }
                if !(0.0..=1.0).contains(&m.beta) {
                    return Err(bad(&who, "β", m.beta, "[0, 1]"));
                }
                if let Some(rows) = known_rows
                    && !rows.contains(&m.fmea_row.as_str())
                {
                    return Err(FtaError::Undefined {
                        kind: "FMEA row",
                        name: m.fmea_row.clone(),
                        referrer: format!("item `{}`", it.item),
                    });
                }
                sum += m.alpha;
            }
            if sum > 1.0 + 1e-9 {
                return Err(bad(&it.item, "Σα over its modes", sum, "[0, 1]"));
            }
        }
        Ok(())
    }

    /// Cm for every mode and Cr per class for every item (MIL-STD-1629A, 102.4.3).
    pub fn report(&self) -> Result<Report, FtaError> {
        self.validate(None)?;
        let t = self.operating_time;
        let mut modes = Vec::new();
        let mut items = Vec::new();
        for it in &self.items {
            let illustrative = it.rate_source.is_none();
            let mut cr = [0.0; 4];
            for m in &it.modes {
                let cm = m.beta * m.alpha * it.failure_rate * t;
                cr[m.severity.index()] += cm;
                modes.push(ModeCriticality {
                    item: it.item.clone(),
                    fmea_row: m.fmea_row.clone(),
                    severity: m.severity,
                    cm,
                    illustrative,
                });
            }
            items.push(ItemCriticality {
                item: it.item.clone(),
                cr,
                illustrative,
            });
        }
        Ok(Report { modes, items })
    }
}

/// One mode's point in the matrix and where its label goes.
struct Placed<'r> {
    x: f64,
    log_cm: f64,
    label_y: f64,
    illustrative: bool,
    row: &'r str,
}

/// The modes with Cm > 0, their labels laid out column by column: from the top down, each label
/// at its point's height or one line `line` below the label above it, whichever is lower, so no
/// two labels overlap (a leader line joins a moved label to its point).
fn place(report: &Report, line: f64) -> Vec<Placed<'_>> {
    let mut v: Vec<Placed<'_>> = report
        .modes
        .iter()
        .filter(|m| m.cm > 0.0)
        .map(|m| Placed {
            x: 3.0 - m.severity.index() as f64,
            log_cm: m.cm.log10(),
            label_y: m.cm.log10(),
            illustrative: m.illustrative,
            row: &m.fmea_row,
        })
        .collect();
    v.sort_by(|a, b| a.x.total_cmp(&b.x).then(b.log_cm.total_cmp(&a.log_cm)));
    for i in 1..v.len() {
        if v[i].x == v[i - 1].x {
            v[i].label_y = v[i].log_cm.min(v[i - 1].label_y - line);
        }
    }
    v
}

/// The y range of the matrix: the decades spanned by the points and labels, padded.
fn decades(report: &Report) -> (f64, f64) {
    let logs = || {
        report
            .modes
            .iter()
            .filter(|m| m.cm > 0.0)
            .map(|m| m.cm.log10())
    };
    let lo = logs().fold(f64::INFINITY, f64::min);
    let hi = logs().fold(f64::NEG_INFINITY, f64::max);
    if lo.is_finite() {
        (lo.floor() - 0.5, hi.ceil() + 0.5)
    } else {
        (-6.0, 0.0)
    }
}

/// The criticality matrix as an SVG document: severity class I–IV across (most severe on
/// the right, as in MIL-STD-1629A figure 102.2), log₁₀ Cm up, one labelled point per mode
/// (hollow when its rate is illustrative), labels moved apart where points coincide.
pub fn criticality_matrix_svg(report: &Report, title: &str) -> Result<String, FtaError> {
    use plotters::prelude::*;
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    let (lo, hi) = decades(report);
    let (w, h) = (1000u32, 640u32);
    let mut svg = String::new();
    {
        let area = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        let fail = |e: &dyn std::fmt::Display| FtaError::Unsupported(format!("SVG: {e}"));
        area.fill(&WHITE).map_err(|e| fail(&e))?;
        let mut chart = ChartBuilder::on(&area)
            .caption(title, ("sans-serif", 20))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(-0.5f64..3.9f64, lo..hi)
            .map_err(|e| fail(&e))?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(5)
            .x_label_formatter(&|x| match x.round() as i64 {
                0 if (x - 0.0).abs() < 0.25 => "IV (minor)".into(),
                1 if (x - 1.0).abs() < 0.25 => "III (marginal)".into(),
                2 if (x - 2.0).abs() < 0.25 => "II (critical)".into(),
                3 if (x - 3.0).abs() < 0.25 => "I (catastrophic)".into(),
                _ => String::new(),
            })
            .x_desc("severity class (MIL-STD-1629A)")
            .y_desc("log10 Cm = log10(β·α·λp·t)")
            .draw()
            .map_err(|e| fail(&e))?;
        // One label line is 15 px; in data units that is 15/(plot height) of the y span.
        let line = (hi - lo) * 15.0 / (h as f64 - 110.0);
        for m in place(report, line) {
            let style = if m.illustrative {
                RED.stroke_width(2)
            } else {
                RED.filled()
            };
            chart
                .draw_series(std::iter::once(Circle::new((m.x, m.log_cm), 5, style)))
                .map_err(|e| fail(&e))?;
            let at = (m.x + 0.12, m.label_y);
            let leader = PathElement::new(vec![(m.x + 0.03, m.log_cm), at], BLACK.mix(0.4));
            chart
                .draw_series(std::iter::once(leader))
                .map_err(|e| fail(&e))?;
            let text = Text::new(
                m.row.to_string(),
                at,
                TextStyle::from(("sans-serif", 12).into_font())
                    .pos(Pos::new(HPos::Left, VPos::Center)),
            );
            chart
                .draw_series(std::iter::once(text))
                .map_err(|e| fail(&e))?;
        }
        let note = "hollow: illustrative rate (no cited source); filled: cited";
        area.draw(&Text::new(note, (80, h as i32 - 16), ("sans-serif", 12)))
            .map_err(|e| fail(&e))?;
        area.present().map_err(|e| fail(&e))?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn example() -> Fmeca {
        Fmeca::from_json_str(
            "t",
            r#"{"system": "arm", "operating_time": 1000,
                "items": [
                  {"item": "motor", "failure_rate": 2e-5, "rate_source": "datasheet",
                   "modes": [{"fmea_row": "motor-loss", "alpha": 0.6, "beta": 1.0, "severity": "II"},
                             {"fmea_row": "motor-drift", "alpha": 0.4, "beta": 0.5, "severity": "III"}]},
                  {"item": "encoder", "failure_rate": 1e-5,
                   "modes": [{"fmea_row": "enc-loss", "alpha": 1.0, "beta": 0.1, "severity": "II"}]}
                ]}"#,
        )
        .unwrap()
    }

    #[test]
    fn cm_and_cr_follow_task_102() {
        let r = example().report().unwrap();
        // Cm = β·α·λp·t: 1·0.6·2e-5·1000 = 0.012; 0.5·0.4·2e-5·1000 = 0.004; 0.1·1·1e-5·1000 = 0.001.
        let cm: Vec<f64> = r.modes.iter().map(|m| m.cm).collect();
        for (a, b) in cm.iter().zip([0.012, 0.004, 0.001]) {
            assert!((a - b).abs() < 1e-15, "{a} vs {b}");
        }
        assert!(
            (r.items[0].cr[1] - 0.012).abs() < 1e-15 && (r.items[0].cr[2] - 0.004).abs() < 1e-15
        );
        assert!(!r.items[0].illustrative && r.items[1].illustrative);
        let svg = criticality_matrix_svg(&r, "arm").unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("motor-loss"));
    }

    #[test]
    fn ranges_and_rows_are_checked() {
        let mut f = example();
        f.items[0].modes[1].alpha = 0.5;
        assert_eq!(
            f.report().unwrap_err().to_string(),
            "motor: Σα over its modes = 1.1 is outside [0, 1]"
        );
        let f = example();
        assert_eq!(
            f.validate(Some(&["motor-loss", "motor-drift"]))
                .unwrap_err()
                .to_string(),
            "item `encoder` refers to undefined FMEA row `enc-loss`"
        );
    }
}
