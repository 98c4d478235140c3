//! Drawing the arm: joint origins projected into the arm's vertical plane.
//!
//! Joints 2–4 of the paper's arm move in the vertical plane that joint 1 turns (§5), so a
//! posture is drawn as a stick figure in that plane: horizontal reach along the direction
//! (cos θ1, sin θ1, 0) against height z. A 6R or 7R arm's joints leave that plane
//! ([`out_of_plane`]): it is drawn in top and side views of the base frame instead ([`View`]).
//! Geometry from the kinematics crate's frames; this module only projects.

use crate::error::Result;
use crate::output::fixed;
use crate::plot::{Posture, Stroke};
use ftarm_kinematics::Chain;
use plotters::style::RGBColor;

/// (reach, height) of the base, every joint frame's origin and the tool [m], for posture `q`
/// [rad], in the vertical plane at azimuth `q[0]`.
pub fn plane_points(chain: &Chain, q: &[f64]) -> Result<Vec<(f64, f64)>> {
    let frames = chain.frames(q)?;
    let tool = chain.forward(q)?;
    let (s, c) = q[0].sin_cos();
    let proj = |p: &nalgebra::Vector3<f64>| (p.x * c + p.y * s, p.z);
    let mut pts = vec![(0.0, 0.0)];
    for f in &frames {
        let p = proj(&f.translation.vector);
        // Frames sharing an origin (joints 1 and 2, 4 and 5 of the paper's arm) draw once.
        if pts
            .last()
            .is_none_or(|l: &(f64, f64)| (l.0 - p.0).hypot(l.1 - p.1) > 1e-9)
        {
            pts.push(p);
        }
    }
    pts.push(proj(&tool.translation.vector));
    Ok(pts)
}

/// How far [m] the base, joint origins and tool of posture `q` [rad] leave the vertical plane at
/// azimuth `q[0]` that [`plane_points`] draws: 0 for the paper's arm (joints 2–4 move in it),
/// centimetres for a 6R or 7R arm's offsets and wrist.
pub fn out_of_plane(chain: &Chain, q: &[f64]) -> Result<f64> {
    let (s, c) = q[0].sin_cos();
    let off = |p: &nalgebra::Vector3<f64>| (-p.x * s + p.y * c).abs();
    let frames = chain.frames(q)?;
    let tool = chain.forward(q)?;
    Ok(frames
        .iter()
        .map(|f| off(&f.translation.vector))
        .chain([off(&tool.translation.vector)])
        .fold(0.0, f64::max))
}

/// An orthographic view of the chain in the base frame, for arms that [`plane_points`] would
/// misdraw.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    /// From above: (x, y).
    Top,
    /// From the side, looking along +y: (x, z).
    Side,
}

impl View {
    /// The axis labels (x, y) of the view.
    pub fn labels(self) -> (&'static str, &'static str) {
        match self {
            View::Top => ("x [m]", "y [m]"),
            View::Side => ("x [m]", "height z [m]"),
        }
    }

    /// The 2-D point of the 3-D point `p`.
    pub fn project(self, p: &nalgebra::Vector3<f64>) -> (f64, f64) {
        match self {
            View::Top => (p.x, p.y),
            View::Side => (p.x, p.z),
        }
    }
}

/// The base, every joint frame's origin and the tool [m] of posture `q` [rad] in `view` (FK).
pub fn view_points(chain: &Chain, q: &[f64], view: View) -> Result<Vec<(f64, f64)>> {
    let frames = chain.frames(q)?;
    let tool = chain.forward(q)?;
    let mut pts = vec![(0.0, 0.0)];
    for f in &frames {
        let p = view.project(&f.translation.vector);
        if pts
            .last()
            .is_none_or(|l: &(f64, f64)| (l.0 - p.0).hypot(l.1 - p.1) > 1e-9)
        {
            pts.push(p);
        }
    }
    pts.push(view.project(&tool.translation.vector));
    Ok(pts)
}

/// A posture ready for [`crate::plot::stick_figures`].
pub fn posture(
    chain: &Chain,
    q: &[f64],
    label: impl Into<String>,
    color: RGBColor,
    stroke: Stroke,
) -> Result<Posture> {
    Ok(Posture {
        label: label.into(),
        points: plane_points(chain, q)?,
        color,
        stroke,
    })
}

/// Joint angles as `(60.0°, −4.0°, …)` for captions.
pub fn angles_text(q: &[f64]) -> String {
    let parts: Vec<String> = q.iter().map(|a| fixed(a.to_degrees(), 1)).collect();
    format!("({})°", parts.join(", "))
}

/// Off-plane distance [m] above which a posture is not drawn in the arm's plane.
const PLANE_TOLERANCE: f64 = 1e-6;

/// `None` when every posture of `qs` lies in its vertical plane of joint 1 (the paper's arm:
/// [`plane_points`] draws it truly), else the largest distance out of it [m] (a 6R or 7R arm:
/// draw it with [`views_svg`]).
pub fn leaves_plane(chain: &Chain, qs: &[&[f64]]) -> Result<Option<f64>> {
    let mut worst = 0.0_f64;
    for q in qs {
        worst = worst.max(out_of_plane(chain, q)?);
    }
    Ok((worst > PLANE_TOLERANCE).then_some(worst))
}

/// One posture to draw in [`views_svg`].
pub struct Drawn<'a> {
    /// Joint angles [rad].
    pub q: &'a [f64],
    /// Legend entry.
    pub label: String,
    /// Colour.
    pub color: RGBColor,
    /// Solid or dashed.
    pub stroke: Stroke,
}

/// A marked point [m] in the base frame for [`views_svg`].
pub struct Mark {
    /// Legend entry.
    pub label: String,
    /// Position in the base frame [m].
    pub at: nalgebra::Vector3<f64>,
    /// Colour.
    pub color: RGBColor,
}

/// The postures as stick figures (base, joint origins from FK, tool) in the top and side views
/// of the base frame, side by side: what is meaningful for an arm whose joints leave the
/// vertical plane of joint 1.
pub fn views_svg(chain: &Chain, title: &str, drawn: &[Drawn], marks: &[Mark]) -> Result<String> {
    let mut panels = Vec::new();
    for (view, caption) in [
        (View::Top, "top view (from +z)"),
        (View::Side, "side view (from −y)"),
    ] {
        let (x_label, y_label) = view.labels();
        let postures = drawn
            .iter()
            .map(|d| {
                Ok(Posture {
                    label: d.label.clone(),
                    points: view_points(chain, d.q, view)?,
                    color: d.color,
                    stroke: d.stroke,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let targets = marks
            .iter()
            .map(|m| crate::plot::Target {
                label: m.label.clone(),
                at: view.project(&m.at),
                color: m.color,
            })
            .collect();
        panels.push(crate::plot::StickPanel {
            caption: caption.to_owned(),
            x_label: x_label.to_owned(),
            y_label: y_label.to_owned(),
            floor: view == View::Side,
            postures,
            targets,
        });
    }
    crate::plot::stick_views(title, &panels)
}
