//! Turning recorded runs (time vector plus one row per joint vector per tick) into CSV tables
//! and per-joint plot panels.

use crate::output::Table;
use crate::plot::{self, Mark, Panel, Series, Stroke};
use plotters::style::RGBColor;

/// Most points drawn per curve; longer curves are thinned keeping each bucket's extremes, so
/// short spikes (a residual at a fault) survive.
pub const MAX_PLOT_POINTS: usize = 600;

/// Keeps at most about `max` points: per bucket the first, the minimum and the maximum, in
/// time order.
pub fn decimate(points: Vec<(f64, f64)>, max: usize) -> Vec<(f64, f64)> {
    if points.len() <= max || max < 4 {
        return points;
    }
    let bucket = points.len().div_ceil(max / 3);
    let mut out = Vec::with_capacity(max + 3);
    for chunk in points.chunks(bucket) {
        let (mut lo, mut hi) = (0, 0);
        for (i, p) in chunk.iter().enumerate() {
            if p.1 < chunk[lo].1 {
                lo = i;
            }
            if p.1 > chunk[hi].1 {
                hi = i;
            }
        }
        let mut idx = [0, lo, hi];
        idx.sort_unstable();
        let mut last = usize::MAX;
        for i in idx {
            if i != last {
                out.push(chunk[i]);
                last = i;
            }
        }
    }
    if let Some(p) = points.last()
        && out.last() != Some(p)
    {
        out.push(*p);
    }
    out
}

/// One recorded quantity: rows indexed by tick, columns by joint.
#[derive(Debug, Clone, Copy)]
pub struct Quantity<'a> {
    /// Column prefix in CSVs and legend label (`theta`, `theta_hat`, …).
    pub name: &'a str,
    /// Unit after scaling (`deg`, `V`).
    pub unit: &'a str,
    /// The data, one row per tick.
    pub rows: &'a [Vec<f64>],
    /// Multiplier applied for output (180/π for radians shown in degrees).
    pub scale: f64,
}

impl<'a> Quantity<'a> {
    /// `rows` named `name`, in `unit` once multiplied by `scale`.
    pub fn new(name: &'a str, unit: &'a str, rows: &'a [Vec<f64>], scale: f64) -> Self {
        Self {
            name,
            unit,
            rows,
            scale,
        }
    }
}

/// Radians to degrees, for [`Quantity::scale`].
pub const DEG: f64 = 180.0 / std::f64::consts::PI;

/// One recorded scalar: a value per tick.
#[derive(Debug, Clone, Copy)]
pub struct Scalar<'a> {
    /// Column name in CSVs (`position_error`).
    pub name: &'a str,
    /// Unit after scaling.
    pub unit: &'a str,
    /// The data, one value per tick.
    pub values: &'a [f64],
    /// Multiplier applied for output.
    pub scale: f64,
}

/// Rows of 0/1 for rows of flags (an alarm per joint per tick), as a [`Quantity`] takes them.
pub fn flags(rows: &[Vec<bool>]) -> Vec<Vec<f64>> {
    rows.iter()
        .map(|r| r.iter().map(|&a| f64::from(u8::from(a))).collect())
        .collect()
}

/// A CSV table: `t [s]`, then for each quantity one column per joint, `name_j [unit]`.
pub fn table(t: &[f64], quantities: &[Quantity<'_>], n: usize) -> Table {
    table_with(t, quantities, &[], n)
}

/// [`table`], then one column per scalar, `name [unit]`. A missing value is written NaN.
pub fn table_with(
    t: &[f64],
    quantities: &[Quantity<'_>],
    scalars: &[Scalar<'_>],
    n: usize,
) -> Table {
    let mut header = vec!["t [s]".to_string()];
    for q in quantities {
        for j in 1..=n {
            header.push(format!("{}{j} [{}]", q.name, q.unit));
        }
    }
    header.extend(scalars.iter().map(|s| format!("{} [{}]", s.name, s.unit)));
    let mut table = Table::new(header);
    for (k, &tk) in t.iter().enumerate() {
        let mut row = Vec::with_capacity(1 + quantities.len() * n + scalars.len());
        row.push(tk);
        for q in quantities {
            let r = q.rows.get(k);
            for j in 0..n {
                row.push(r.and_then(|r| r.get(j)).map_or(f64::NAN, |v| v * q.scale));
            }
        }
        for s in scalars {
            row.push(s.values.get(k).map_or(f64::NAN, |v| v * s.scale));
        }
        table.push(row);
    }
    table
}

/// A curve to draw in each joint's panel.
#[derive(Debug, Clone)]
pub struct Curve<'a> {
    /// The data.
    pub quantity: Quantity<'a>,
    /// Legend label; `{j}` is replaced by the joint number.
    pub label: String,
    /// Colour (`None`: the joint's colour).
    pub color: Option<RGBColor>,
    /// Line style.
    pub stroke: Stroke,
}

/// One panel per joint with every curve, the y label `{y}{j} [{unit}]`.
pub fn joint_panels(t: &[f64], curves: &[Curve<'_>], n: usize, y: &str, unit: &str) -> Vec<Panel> {
    (0..n)
        .map(|j| Panel {
            title: format!("joint {}", j + 1),
            y_label: format!("{y}{} [{unit}]", j + 1),
            series: curves
                .iter()
                .map(|c| {
                    let pts: Vec<(f64, f64)> = t
                        .iter()
                        .zip(c.quantity.rows)
                        .filter_map(|(&tk, r)| r.get(j).map(|v| (tk, v * c.quantity.scale)))
                        .collect();
                    Series {
                        label: c.label.replace("{j}", &(j + 1).to_string()),
                        points: decimate(pts, MAX_PLOT_POINTS),
                        color: c.color.unwrap_or(plot::joint_color(j)),
                        stroke: c.stroke,
                    }
                })
                .collect(),
            hlines: vec![],
            vlines: vec![],
            y_min_span: 0.0,
        })
        .collect()
}

/// Every joint's voltage in one panel (legend `v{j}` followed by `legend`), with the amplifier
/// range ±`range` [V] when given and the event lines `vlines`.
pub fn voltage_panel(
    t: &[f64],
    rows: &[Vec<f64>],
    n: usize,
    title: &str,
    legend: &str,
    range: Option<f64>,
    vlines: Vec<Mark>,
) -> Panel {
    let curves = [Curve {
        quantity: Quantity {
            name: "v",
            unit: "V",
            rows,
            scale: 1.0,
        },
        label: format!("v{{j}}{legend}"),
        color: None,
        stroke: Stroke::Solid,
    }];
    let mut panel = Panel {
        title: title.into(),
        y_label: "voltage v [V]".into(),
        series: joint_panels(t, &curves, n, "v", "V")
            .into_iter()
            .flat_map(|p| p.series)
            .collect(),
        vlines,
        ..Default::default()
    };
    if let Some(l) = range {
        panel.hlines.push(Mark::new(
            format!("amplifier range ±{l} V"),
            l,
            plot::COLORS[3],
        ));
        panel.hlines.push(Mark::new("", -l, plot::COLORS[3]));
    }
    panel
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_the_spike_and_the_ends() {
        // A flat signal with one spike: the spike, the first and the last point survive.
        let mut pts: Vec<(f64, f64)> = (0..10_000).map(|i| (i as f64, 0.0)).collect();
        pts[4321].1 = 7.0;
        let d = decimate(pts, 300);
        assert!(d.len() <= 310, "{}", d.len());
        assert!(d.iter().any(|p| p.1 == 7.0));
        assert_eq!(d.first().unwrap().0, 0.0);
        assert_eq!(d.last().unwrap().0, 9999.0);
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0), "time order kept");
    }
}
