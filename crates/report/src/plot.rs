//! SVG plots (plotters, SVG backend): time series in stacked panels, stick figures of the arm in
//! its vertical plane (or in top and side views, for arms whose joints leave that plane), point
//! clouds, and horizontal bar charts. Every plot has a title, axis
//! labels with units and a legend. Text is emitted as SVG `<text>`, so no font is needed.

use crate::error::{ReportError, Result};
use plotters::prelude::*;

/// Distinct colours (Tableau 10), joint j uses `COLORS[j]`.
pub const COLORS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// The colour of 0-based joint `j`.
pub fn joint_color(j: usize) -> RGBColor {
    COLORS[j % COLORS.len()]
}

/// Line style of a series.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stroke {
    /// Solid line.
    Solid,
    /// Dashed line.
    Dashed,
    /// Thin solid line (estimates drawn over the true value; cheaper than dashes in SVG).
    Thin,
}

/// One curve.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend entry.
    pub label: String,
    /// (x, y) points.
    pub points: Vec<(f64, f64)>,
    /// Colour.
    pub color: RGBColor,
    /// Solid or dashed.
    pub stroke: Stroke,
}

impl Series {
    /// A solid curve.
    pub fn solid(label: impl Into<String>, points: Vec<(f64, f64)>, color: RGBColor) -> Self {
        Self {
            label: label.into(),
            points,
            color,
            stroke: Stroke::Solid,
        }
    }
    /// A dashed curve.
    pub fn dashed(label: impl Into<String>, points: Vec<(f64, f64)>, color: RGBColor) -> Self {
        Self {
            label: label.into(),
            points,
            color,
            stroke: Stroke::Dashed,
        }
    }
}

/// A horizontal or vertical reference line (threshold, fault onset, alarm).
#[derive(Debug, Clone)]
pub struct Mark {
    /// Legend entry (empty: no legend entry).
    pub label: String,
    /// Position on the axis.
    pub at: f64,
    /// Colour.
    pub color: RGBColor,
}

impl Mark {
    /// A reference line at `at`.
    pub fn new(label: impl Into<String>, at: f64, color: RGBColor) -> Self {
        Self {
            label: label.into(),
            at,
            color,
        }
    }
}

/// One panel of a time-series figure.
#[derive(Debug, Clone, Default)]
pub struct Panel {
    /// Panel caption.
    pub title: String,
    /// Y axis label with unit.
    pub y_label: String,
    /// Curves.
    pub series: Vec<Series>,
    /// Horizontal lines (thresholds; drawn dotted).
    pub hlines: Vec<Mark>,
    /// Vertical lines (fault onset, alarms).
    pub vlines: Vec<Mark>,
    /// Smallest y range shown (so that noise-level data is not magnified), 0 for none.
    pub y_min_span: f64,
}

fn err<E: std::fmt::Display>(e: E) -> ReportError {
    ReportError::Plot(e.to_string())
}

/// (min, max) of the values, padded by 5 %, never empty.
fn span(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    if hi - lo < 1e-12 * (1.0 + lo.abs()) {
        let d = if lo.abs() > 0.0 { 0.1 * lo.abs() } else { 1.0 };
        return (lo - d, hi + d);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// The corner of the plotting area `(x0..x1, y0..y1)` holding the fewest of `points`, where
/// the legend hides the least data.
fn emptiest_corner(
    points: impl Iterator<Item = (f64, f64)>,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> SeriesLabelPosition {
    // Legend box ≈ 35 % of the width and 40 % of the height.
    let mut counts = [0usize; 4]; // UR, LR, UL, LL
    for (x, y) in points {
        let u = (x - x0) / (x1 - x0);
        let v = (y - y0) / (y1 - y0);
        let right = u > 0.65;
        let left = u < 0.35;
        let top = v > 0.6;
        let bottom = v < 0.4;
        if right && top {
            counts[0] += 1;
        }
        if right && bottom {
            counts[1] += 1;
        }
        if left && top {
            counts[2] += 1;
        }
        if left && bottom {
            counts[3] += 1;
        }
    }
    let best = (0..4).min_by_key(|&i| counts[i]).unwrap_or(0);
    match best {
        0 => SeriesLabelPosition::UpperRight,
        1 => SeriesLabelPosition::LowerRight,
        2 => SeriesLabelPosition::UpperLeft,
        _ => SeriesLabelPosition::LowerLeft,
    }
}

/// The chart every plot here draws on: f64 × f64 on the SVG backend.
type Chart<'a, 'b> = ChartContext<
    'a,
    SVGBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// A figure of stacked time-series panels sharing the x axis.
pub fn time_series(title: &str, x_label: &str, panels: &[Panel]) -> Result<String> {
    let width = 1000u32;
    let height = 70 + 260 * panels.len().max(1) as u32;
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root.titled(title, ("sans-serif", 24)).map_err(err)?;
        let areas = root.split_evenly((panels.len().max(1), 1));
        let x = time_span(panels);
        for (panel, area) in panels.iter().zip(areas.iter()) {
            draw_panel(area, panel, x_label, x)?;
        }
        root.present().map_err(err)?;
    }
    Ok(buf)
}

/// The shared time axis: from where the data starts (no padding on the left) to the padded end.
fn time_span(panels: &[Panel]) -> (f64, f64) {
    // The data and the vertical lines: a line is drawn where it says, even outside the data.
    let times = || {
        panels.iter().flat_map(|p| {
            p.series
                .iter()
                .flat_map(|s| s.points.iter().map(|q| q.0))
                .chain(p.vlines.iter().map(|m| m.at))
        })
    };
    let (a, b) = span(times());
    let lo = times().fold(f64::INFINITY, f64::min);
    (if lo.is_finite() { lo } else { a }, b)
}

/// The y range of a panel: its data and its horizontal lines, at least `y_min_span` wide.
fn panel_y_span(panel: &Panel) -> (f64, f64) {
    let (mut y0, mut y1) = span(
        panel
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|q| q.1))
            .chain(panel.hlines.iter().map(|m| m.at)),
    );
    if y1 - y0 < panel.y_min_span {
        let mid = 0.5 * (y0 + y1);
        y0 = mid - 0.5 * panel.y_min_span;
        y1 = mid + 0.5 * panel.y_min_span;
    }
    (y0, y1)
}

/// One time-series panel on `area`: axes, curves, marks and the legend in the emptiest corner.
fn draw_panel(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    panel: &Panel,
    x_label: &str,
    (x0, x1): (f64, f64),
) -> Result<()> {
    let (y0, y1) = panel_y_span(panel);
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 18))
        .margin(8)
        .x_label_area_size(42)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(&panel.y_label)
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 15))
        .light_line_style(RGBColor(235, 235, 235))
        .max_light_lines(4)
        .draw()
        .map_err(err)?;
    for s in &panel.series {
        draw_curve(&mut chart, s)?;
    }
    draw_marks(&mut chart, panel, (x0, x1), (y0, y1))?;
    let corner = emptiest_corner(
        panel.series.iter().flat_map(|s| s.points.iter().copied()),
        (x0, x1),
        (y0, y1),
    );
    chart
        .configure_series_labels()
        .position(corner)
        .label_font(("sans-serif", 13))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(160, 160, 160))
        .draw()
        .map_err(err)?;
    Ok(())
}

/// One curve in its stroke, with its legend entry when labelled.
fn draw_curve(chart: &mut Chart, s: &Series) -> Result<()> {
    let color = s.color;
    let style = color.stroke_width(2);
    let anno = match s.stroke {
        Stroke::Solid => chart
            .draw_series(LineSeries::new(s.points.iter().copied(), style))
            .map_err(err)?,
        Stroke::Thin => chart
            .draw_series(LineSeries::new(
                s.points.iter().copied(),
                color.stroke_width(1),
            ))
            .map_err(err)?,
        Stroke::Dashed => chart
            .draw_series(DashedLineSeries::new(s.points.iter().copied(), 6, 4, style))
            .map_err(err)?,
    };
    if !s.label.is_empty() {
        let stroke = s.stroke;
        anno.label(&s.label).legend(move |(x, y)| match stroke {
            Stroke::Dashed => PathElement::new(vec![(x, y), (x + 8, y)], color.stroke_width(2)),
            Stroke::Thin => PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(1)),
            Stroke::Solid => PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)),
        });
    }
    Ok(())
}

/// The panel's horizontal (dashed) and vertical lines, with their legend entries.
fn draw_marks(
    chart: &mut Chart,
    panel: &Panel,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Result<()> {
    for m in &panel.hlines {
        let color = m.color;
        let anno = chart
            .draw_series(DashedLineSeries::new(
                [(x0, m.at), (x1, m.at)],
                12,
                8,
                color.stroke_width(1),
            ))
            .map_err(err)?;
        if !m.label.is_empty() {
            anno.label(&m.label).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(1))
            });
        }
    }
    for m in &panel.vlines {
        let color = m.color;
        let anno = chart
            .draw_series(LineSeries::new(
                [(m.at, y0), (m.at, y1)],
                color.stroke_width(2),
            ))
            .map_err(err)?;
        if !m.label.is_empty() {
            anno.label(&m.label).legend(move |(x, y)| {
                PathElement::new(
                    vec![(x + 10, y - 6), (x + 10, y + 6)],
                    color.stroke_width(2),
                )
            });
        }
    }
    Ok(())
}

/// One posture of the arm drawn as a stick figure: the base, then every joint origin and the
/// tool, as (horizontal reach, height) in the arm's vertical plane.
#[derive(Debug, Clone)]
pub struct Posture {
    /// Legend entry.
    pub label: String,
    /// Points from the base to the tool [m].
    pub points: Vec<(f64, f64)>,
    /// Colour.
    pub color: RGBColor,
    /// Solid (normal) or dashed (faulty).
    pub stroke: Stroke,
}

/// A marked point (a target) in a stick-figure plot.
#[derive(Debug, Clone)]
pub struct Target {
    /// Legend entry.
    pub label: String,
    /// (reach, height) [m].
    pub at: (f64, f64),
    /// Colour.
    pub color: RGBColor,
}

/// Stick figures overlaid in the arm's vertical plane, equal scales on both axes.
pub fn stick_figures(title: &str, postures: &[Posture], targets: &[Target]) -> Result<String> {
    let (w, h) = (900u32, 760u32);
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        draw_sticks(
            &root,
            &StickPanel {
                caption: title.to_owned(),
                x_label: "horizontal reach in the arm's plane [m]".to_owned(),
                y_label: "height z [m]".to_owned(),
                floor: true,
                postures: postures.to_vec(),
                targets: targets.to_vec(),
            },
            22,
        )?;
        root.present().map_err(err)?;
    }
    Ok(buf)
}

/// One panel of [`stick_views`]: postures and targets already projected on its two axes.
#[derive(Debug, Clone)]
pub struct StickPanel {
    /// Panel caption.
    pub caption: String,
    /// X axis label with unit.
    pub x_label: String,
    /// Y axis label with unit.
    pub y_label: String,
    /// Draw the floor z = 0 (the y axis is the height).
    pub floor: bool,
    /// The postures in this projection.
    pub postures: Vec<Posture>,
    /// The targets in this projection.
    pub targets: Vec<Target>,
}

/// Stick figures in several projections side by side (e.g. the top and side views of a 6R or
/// 7R arm, whose joints leave any one plane), equal scales on both axes of each panel.
pub fn stick_views(title: &str, panels: &[StickPanel]) -> Result<String> {
    let (pw, ph) = (760u32, 720u32);
    let w = pw * panels.len().max(1) as u32;
    let h = ph + 50;
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root.titled(title, ("sans-serif", 24)).map_err(err)?;
        let areas = root.split_evenly((1, panels.len().max(1)));
        for (panel, area) in panels.iter().zip(areas.iter()) {
            draw_sticks(area, panel, 18)?;
        }
        root.present().map_err(err)?;
    }
    Ok(buf)
}

/// Draws one stick-figure panel on `area` (see [`stick_figures`]).
fn draw_sticks(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    panel: &StickPanel,
    caption_size: u32,
) -> Result<()> {
    let ((x0, x1), (y0, y1)) = equal_aspect(area.dim_in_pixel(), panel);
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.caption, ("sans-serif", caption_size))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(&panel.x_label)
        .y_desc(&panel.y_label)
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 15))
        .light_line_style(RGBColor(235, 235, 235))
        .max_light_lines(4)
        .draw()
        .map_err(err)?;
    if panel.floor {
        chart
            .draw_series(LineSeries::new(
                [(x0, 0.0), (x1, 0.0)],
                BLACK.stroke_width(2),
            ))
            .map_err(err)?
            .label("floor z = 0")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    }
    for p in &panel.postures {
        draw_posture(&mut chart, p)?;
    }
    for t in &panel.targets {
        let color = t.color;
        chart
            .draw_series([Cross::new(t.at, 9, color.stroke_width(3))])
            .map_err(err)?
            .label(&t.label)
            .legend(move |(x, y)| Cross::new((x + 10, y), 6, color.stroke_width(2)));
    }
    let corner = emptiest_corner(dense_links(&panel.postures), (x0, x1), (y0, y1));
    chart
        .configure_series_labels()
        .position(corner)
        .label_font(("sans-serif", 14))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(160, 160, 160))
        .draw()
        .map_err(err)?;
    Ok(())
}

/// The x and y ranges of a stick panel: every point, target and the base, the narrower range
/// widened to the plotting area's proportions (equal aspect) for an area of `(w, h)` pixels.
fn equal_aspect((w, h): (u32, u32), panel: &StickPanel) -> ((f64, f64), (f64, f64)) {
    let all = || {
        panel
            .postures
            .iter()
            .flat_map(|p| p.points.iter().copied())
            .chain(panel.targets.iter().map(|t| t.at))
            .chain([(0.0, 0.0)])
    };
    let (mut x0, mut x1) = span(all().map(|p| p.0));
    let (mut y0, mut y1) = span(all().map(|p| p.1));
    let (pw, ph) = (w as f64 - 110.0, h as f64 - 130.0);
    let (sx, sy) = ((x1 - x0) / pw, (y1 - y0) / ph);
    if sx > sy {
        let extra = (sx * ph - (y1 - y0)) / 2.0;
        y0 -= extra;
        y1 += extra;
    } else {
        let extra = (sy * pw - (x1 - x0)) / 2.0;
        x0 -= extra;
        x1 += extra;
    }
    ((x0, x1), (y0, y1))
}

/// One posture: its links in its stroke, its legend entry and a dot on every joint.
fn draw_posture(chart: &mut Chart, p: &Posture) -> Result<()> {
    let color = p.color;
    let style = color.stroke_width(4);
    let anno = match p.stroke {
        Stroke::Solid | Stroke::Thin => chart
            .draw_series(LineSeries::new(p.points.iter().copied(), style))
            .map_err(err)?,
        Stroke::Dashed => chart
            .draw_series(DashedLineSeries::new(
                p.points.iter().copied(),
                10,
                6,
                style,
            ))
            .map_err(err)?,
    };
    let dashed = p.stroke == Stroke::Dashed;
    anno.label(&p.label).legend(move |(x, y)| {
        if dashed {
            PathElement::new(vec![(x, y), (x + 9, y)], color.stroke_width(4))
        } else {
            PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(4))
        }
    });
    chart
        .draw_series(p.points.iter().map(|&q| Circle::new(q, 5, color.filled())))
        .map_err(err)?;
    Ok(())
}

/// The links sampled densely, so that the corner count sees them, not only their joints.
fn dense_links(postures: &[Posture]) -> impl Iterator<Item = (f64, f64)> + '_ {
    postures.iter().flat_map(|p| {
        p.points.windows(2).flat_map(|w| {
            (0..=20).map(move |k| {
                let a = k as f64 / 20.0;
                (
                    w[0].0 + a * (w[1].0 - w[0].0),
                    w[0].1 + a * (w[1].1 - w[0].1),
                )
            })
        })
    })
}

/// A layer of filled cells (an occupancy map): axis-aligned rectangles `[(x0, y0), (x1, y1)]`.
#[derive(Debug, Clone)]
pub struct Layer {
    /// Legend entry.
    pub label: String,
    /// Rectangles.
    pub rects: Vec<[(f64, f64); 2]>,
    /// Colour.
    pub color: RGBColor,
    /// Opacity 0…1.
    pub alpha: f64,
}

/// One panel of an occupancy figure.
#[derive(Debug, Clone)]
pub struct View {
    /// Panel caption.
    pub title: String,
    /// X axis label with unit.
    pub x_label: String,
    /// Y axis label with unit.
    pub y_label: String,
    /// Layers, drawn in order (later on top).
    pub layers: Vec<Layer>,
    /// Marked points.
    pub targets: Vec<Target>,
}

/// Occupancy maps side by side, equal scales on both axes of each panel.
pub fn occupancy(title: &str, views: &[View]) -> Result<String> {
    let (pw, ph) = (640u32, 640u32);
    let w = pw * views.len().max(1) as u32;
    let h = ph + 50;
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root.titled(title, ("sans-serif", 24)).map_err(err)?;
        let areas = root.split_evenly((1, views.len().max(1)));
        for (view, area) in views.iter().zip(areas.iter()) {
            let corners = || {
                view.layers
                    .iter()
                    .flat_map(|l| l.rects.iter().flat_map(|r| [r[0], r[1]]))
                    .chain(view.targets.iter().map(|t| t.at))
            };
            let (mut x0, mut x1) = span(corners().map(|p| p.0));
            let (mut y0, mut y1) = span(corners().map(|p| p.1));
            let (dx, dy) = (x1 - x0, y1 - y0);
            if dx > dy {
                y0 -= (dx - dy) / 2.0;
                y1 += (dx - dy) / 2.0;
            } else {
                x0 -= (dy - dx) / 2.0;
                x1 += (dy - dx) / 2.0;
            }
            let mut chart = ChartBuilder::on(area)
                .caption(&view.title, ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(45)
                .y_label_area_size(60)
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc(&view.x_label)
                .y_desc(&view.y_label)
                .label_style(("sans-serif", 13))
                .axis_desc_style(("sans-serif", 15))
                .light_line_style(RGBColor(235, 235, 235))
                .max_light_lines(4)
                .draw()
                .map_err(err)?;
            for l in &view.layers {
                let color = l.color;
                let style = color.mix(l.alpha).filled();
                chart
                    .draw_series(l.rects.iter().map(|r| Rectangle::new(*r, style)))
                    .map_err(err)?
                    .label(&l.label)
                    .legend(move |(x, y)| {
                        Rectangle::new([(x, y - 6), (x + 18, y + 6)], color.mix(0.8).filled())
                    });
            }
            for t in &view.targets {
                let color = t.color;
                chart
                    .draw_series([Cross::new(t.at, 8, color.stroke_width(3))])
                    .map_err(err)?
                    .label(&t.label)
                    .legend(move |(x, y)| Cross::new((x + 10, y), 6, color.stroke_width(2)));
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .label_font(("sans-serif", 14))
                .background_style(WHITE.mix(0.9))
                .border_style(RGBColor(160, 160, 160))
                .draw()
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    Ok(buf)
}

/// Bins points on a square grid of side `cell` and merges the occupied cells of each row into
/// runs: the rectangles of an occupancy map (compact SVG even for 10⁵ points).
pub fn occupied_runs(points: impl Iterator<Item = (f64, f64)>, cell: f64) -> Vec<[(f64, f64); 2]> {
    let mut cells: Vec<(i64, i64)> = points
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .map(|(x, y)| ((y / cell).floor() as i64, (x / cell).floor() as i64))
        .collect();
    cells.sort_unstable();
    cells.dedup();
    let mut rects = Vec::new();
    let mut i = 0;
    while i < cells.len() {
        let (row, start) = cells[i];
        let mut end = start;
        while i + 1 < cells.len() && cells[i + 1].0 == row && cells[i + 1].1 == end + 1 {
            end += 1;
            i += 1;
        }
        rects.push([
            (start as f64 * cell, row as f64 * cell),
            ((end + 1) as f64 * cell, (row + 1) as f64 * cell),
        ]);
        i += 1;
    }
    rects
}

/// One bar of a horizontal bar chart.
#[derive(Debug, Clone)]
pub struct Bar {
    /// Text written beside the bar.
    pub label: String,
    /// Length.
    pub value: f64,
    /// Colour.
    pub color: RGBColor,
}

/// A horizontal bar chart, first bar on top, with an optional threshold line and a legend of
/// the colours used.
pub fn bars(
    title: &str,
    x_label: &str,
    bars: &[Bar],
    threshold: Option<Mark>,
    legend: &[(String, RGBColor)],
) -> Result<String> {
    let n = bars.len().max(1);
    // Empty rows below the bars hold the legend, so it never covers a bar or its label.
    let legend_rows = if legend.is_empty() && threshold.is_none() {
        0
    } else {
        legend.len() + usize::from(threshold.is_some()) + 1
    };
    let rows = (n + legend_rows) as f64;
    let (w, h) = (1000u32, 110 + 26 * (n + legend_rows) as u32);
    let vmax = bars
        .iter()
        .map(|b| b.value)
        .fold(0.0_f64, f64::max)
        .max(1.0);
    let x1 = vmax * 1.9; // room for the labels right of the bars
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(20)
            .build_cartesian_2d(0.0..x1, 0.0..rows)
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_y_mesh()
            .disable_y_axis()
            .x_desc(x_label)
            // No ticks in the room kept for the labels, beyond the longest bar.
            .x_label_formatter(&|v| {
                if *v <= vmax * 1.0001 {
                    format!("{v:.0}")
                } else {
                    String::new()
                }
            })
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 15))
            .light_line_style(RGBColor(235, 235, 235))
            .max_light_lines(4)
            .draw()
            .map_err(err)?;
        draw_bars(&mut chart, bars, rows, vmax)?;
        draw_bar_legend(&mut chart, threshold, legend, (legend_rows as f64, rows))?;
        root.present().map_err(err)?;
    }
    Ok(buf)
}

/// Each bar, from the top row down, with its label right of it.
fn draw_bars(chart: &mut Chart, bars: &[Bar], rows: f64, vmax: f64) -> Result<()> {
    for (i, b) in bars.iter().enumerate() {
        let top = rows - i as f64 - 0.15;
        let bottom = rows - i as f64 - 0.85;
        chart
            .draw_series([Rectangle::new(
                [(0.0, bottom), (b.value, top)],
                b.color.filled(),
            )])
            .map_err(err)?;
        // The label takes the bar's colour, so a bar of length 0 still shows its class.
        let label_color = if b.value > 0.0 { BLACK } else { b.color };
        chart
            .draw_series([Text::new(
                b.label.clone(),
                (b.value + vmax * 0.02, top - 0.05),
                ("sans-serif", 13).into_font().color(&label_color),
            )])
            .map_err(err)?;
    }
    Ok(())
}

/// The threshold line over the bar rows `(from, to)` and the legend of the colours, in the rows
/// kept for it below the bars.
fn draw_bar_legend<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    threshold: Option<Mark>,
    legend: &[(String, RGBColor)],
    (from, to): (f64, f64),
) -> Result<()> {
    if let Some(m) = threshold {
        let color = m.color;
        chart
            .draw_series(DashedLineSeries::new(
                [(m.at, from), (m.at, to)],
                5,
                4,
                color.stroke_width(2),
            ))
            .map_err(err)?
            .label(&m.label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
    }
    for (label, color) in legend {
        let color = *color;
        chart
            .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())
            .map_err(err)?
            .label(label)
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 18, y + 5)], color.filled()));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .label_font(("sans-serif", 14))
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(160, 160, 160))
        .draw()
        .map_err(err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn titles_labels_and_legends_are_svg_text() {
        // The SVG backend writes text as <text> elements: the title, the axis labels and the
        // legend entries must all appear verbatim.
        let p = Panel {
            title: "joint 3".into(),
            y_label: "residual r3 [deg]".into(),
            series: vec![Series::solid(
                "r3",
                vec![(0.0, 0.0), (1.0, 2.0)],
                joint_color(2),
            )],
            hlines: vec![Mark::new("threshold", 1.0, BLACK)],
            vlines: vec![Mark::new("alarm", 0.5, RED)],
            ..Default::default()
        };
        let svg = time_series("Residuals", "time t [s]", &[p]).unwrap();
        for s in [
            "Residuals",
            "time t [s]",
            "residual r3 [deg]",
            ">\nr3\n<",
            "threshold",
            "alarm",
        ] {
            assert!(svg.contains(s), "{s} missing");
        }
        assert!(svg.contains("<text"));
    }

    #[test]
    fn degenerate_data_still_plots() {
        // A constant (or empty) series must not produce an empty axis range.
        let p = Panel {
            title: "flat".into(),
            y_label: "y [1]".into(),
            series: vec![Series::solid("c", vec![(0.0, 3.0), (1.0, 3.0)], BLUE)],
            ..Default::default()
        };
        assert!(time_series("t", "x", &[p]).is_ok());
        assert!(time_series("t", "x", &[Panel::default()]).is_ok());
        assert_eq!(span(std::iter::empty()), (-1.0, 1.0));
    }

    #[test]
    fn runs_cover_exactly_the_occupied_cells() {
        // Cells (0,0), (1,0), (2,0) merge into one run; (5,0) and (0,1) stand alone.
        let pts = [
            (0.05, 0.05),
            (0.15, 0.02),
            (0.25, 0.09),
            (0.55, 0.0),
            (0.01, 0.11),
            (0.02, 0.12),
        ];
        let r = occupied_runs(pts.into_iter(), 0.1);
        assert_eq!(r.len(), 3);
        let area: f64 = r
            .iter()
            .map(|q| (q[1].0 - q[0].0) * (q[1].1 - q[0].1))
            .sum();
        assert!(
            (area - 5.0 * 0.01).abs() < 1e-12,
            "five cells of 0.01 m²: {area}"
        );
    }
}
