//! Scenario `workspace` (§5, eq. 7, Fig. 8): the tool positions the arm reaches within its joint
//! limits, sampled by the kinematics crate, with and without locked joints; the volume kept.
//!
//! The paper draws the workspace in perspective; here it is drawn as two occupancy maps — the
//! section through joint 1's axis (distance from the axis against height) and the view from
//! above — with the locked arm's workspace over the full one.

use crate::RunOptions;
use crate::error::{Context, Result};
use crate::output::{Outputs, Table, round, round_all};
use crate::plot::{self, Layer, Target, View};
use crate::spec::{LockSpec, Scenario, WorkspaceSpec};
use ftarm_kinematics::workspace::{self, Sampling, Workspace, WorkspaceOptions};
use nalgebra::Vector3;
use plotters::style::RGBColor;
use serde_json::json;

/// Points kept in each CSV (every k-th sample).
const CSV_POINTS: usize = 5000;
/// Cell side of the occupancy maps [m].
const CELL_M: f64 = 0.01;

fn bbox_json(w: &Workspace) -> serde_json::Value {
    json!({
        "min": round_all(w.bbox_min.as_slice(), 4),
        "max": round_all(w.bbox_max.as_slice(), 4),
    })
}

fn points_table(w: &Workspace) -> Table {
    let mut t = Table::new(vec!["x [m]".into(), "y [m]".into(), "z [m]".into()]);
    let k = (w.points.len() / CSV_POINTS).max(1);
    for p in w.points.iter().step_by(k) {
        t.push(vec![p.x, p.y, p.z]);
    }
    t
}

/// (reach in the arm's vertical plane, height) of a tool position [m]. With θ1 ∈ [0°, 180°]
/// (eq. 7) the plane's direction (cos θ1, sin θ1) has sin θ1 ≥ 0, so a point with y < 0 lies
/// behind joint 1's axis: reach = sign(y)·√(x² + y²). (For other θ1 ranges this section is only
/// the distance from the axis.)
fn section(p: &Vector3<f64>, behind_is_negative: bool) -> (f64, f64) {
    let r = p.x.hypot(p.y);
    if behind_is_negative && p.y < 0.0 {
        (-r, p.z)
    } else {
        (r, p.z)
    }
}

/// The occupancy layers of the two views: the section through joint 1's axis and from above.
struct Layers {
    side: Vec<Layer>,
    top: Vec<Layer>,
}

impl Layers {
    /// Adds the tool positions `points` as one layer of each view.
    fn push(
        &mut self,
        label: String,
        points: &[Vector3<f64>],
        signed: bool,
        color: RGBColor,
        alpha: f64,
    ) {
        self.side.push(Layer {
            label: label.clone(),
            rects: plot::occupied_runs(points.iter().map(|p| section(p, signed)), CELL_M),
            color,
            alpha,
        });
        self.top.push(Layer {
            label,
            rects: plot::occupied_runs(points.iter().map(|p| (p.x, p.y)), CELL_M),
            color,
            alpha,
        });
    }
}

/// The sampling of the file: random samples, seeded, and its voxel size.
fn sampling(scn: &Scenario, spec: &WorkspaceSpec) -> WorkspaceOptions {
    let mut opts = WorkspaceOptions {
        sampling: Sampling::Random {
            samples: spec.samples,
            seed: scn.seed(),
        },
        ..WorkspaceOptions::default()
    };
    if let Some(v) = spec.voxel_m {
        opts.voxel_size = v;
    }
    opts
}

/// Runs the scenario: the full workspace, then each lock's, and the two views of them.
pub fn run(scn: &Scenario, ro: &RunOptions) -> Result<Outputs> {
    let spec = scn
        .file
        .workspace
        .as_ref()
        .context("workspace section missing")?;
    let chain = scn.robot.chain();
    let opts = sampling(scn, spec);
    let lim1 = chain.joints()[0].limits;
    let signed = lim1.min >= 0.0 && lim1.max <= std::f64::consts::PI;
    let mut out = Outputs::new(&scn.file.name, scn.file.kind.as_str(), ro.render);
    let full = workspace::sample(chain, &opts, None).context("sampling the workspace")?;
    put_full(scn, spec, &opts, &full, &mut out)?;
    let mut layers = Layers {
        side: Vec::new(),
        top: Vec::new(),
    };
    layers.push(
        "full arm".into(),
        &full.points,
        signed,
        plot::COLORS[0],
        0.35,
    );
    let mut locks = Vec::new();
    for (i, l) in spec.locks.iter().enumerate() {
        locks.push(locked(
            scn,
            &opts,
            &full,
            l,
            i,
            signed,
            &mut layers,
            &mut out,
        )?);
    }
    out.summary.put("locks", locks, "");
    let views = views(scn, signed, layers);
    out.svg(
        "workspace.svg",
        "Workspace (Fig. 8): the full arm and the arm with a locked joint, section and top view",
        || {
            plot::occupancy(
                &format!(
                    "Workspace of the {} arm within the limits of eq. 7 ({} samples per case)",
                    scn.robot.name(),
                    spec.samples
                ),
                &views,
            )
        },
    )?;
    Ok(out)
}

/// The full arm's volume, bounding box and reach, and its points.
fn put_full(
    scn: &Scenario,
    spec: &WorkspaceSpec,
    opts: &WorkspaceOptions,
    full: &Workspace,
    out: &mut Outputs,
) -> Result<()> {
    out.summary.put("samples", spec.samples, "1");
    out.summary.put("voxel_size", opts.voxel_size, "m");
    out.summary
        .put("full_volume", round(full.volume(), 5), "m^3");
    out.summary.put("full_bbox", bbox_json(full), "m");
    let max_reach = full
        .points
        .iter()
        .map(|p| (p - Vector3::new(0.0, 0.0, full_z0(scn))).norm())
        .fold(0.0, f64::max);
    out.summary
        .put("max_reach_from_shoulder", round(max_reach, 4), "m");
    out.say(format!(
        "full arm: volume ≈ {:.3} m³ ({} samples, voxels {} m), reach from the shoulder {:.3} m",
        full.volume(),
        spec.samples,
        opts.voxel_size,
        max_reach
    ));
    out.csv("points_full.csv", || points_table(full))
}

/// The `i`-th lock of the file: the locked arm's volume (the accommodation crate's; the
/// healthy sampling `full` is shared by every lock), its points and its layers.
fn locked(
    scn: &Scenario,
    opts: &WorkspaceOptions,
    full: &Workspace,
    l: &LockSpec,
    i: usize,
    signed: bool,
    layers: &mut Layers,
    out: &mut Outputs,
) -> Result<serde_json::Value> {
    const COLORS: [RGBColor; 4] = [
        plot::COLORS[1],
        plot::COLORS[3],
        plot::COLORS[2],
        plot::COLORS[4],
    ];
    let lock = ftarm_accommodation::Lock {
        joint: l.joint - 1,
        angle: l.angle_deg.to_radians(),
    };
    let v = ftarm_accommodation::locked_volume(scn.robot.chain(), opts, full, lock)
        .with_context(|| format!("workspace with joint {} locked", l.joint))?;
    let label = format!("joint {} locked at {}°", l.joint, l.angle_deg);
    out.say(format!(
        "{label}: volume ≈ {:.3} m³, keeps {:.1} % of the workspace (of {:.3} m³: the healthy arm's voxels with those only the locked arm's denser samples found)",
        v.locked_volume,
        100.0 * v.kept_fraction,
        v.union_volume
    ));
    let summary = json!({
        "joint": l.joint,
        "angle_deg": l.angle_deg,
        "volume_m3": round(v.locked_volume, 5),
        "full_volume_with_locked_m3": round(v.union_volume, 5),
        "kept_fraction": round(v.kept_fraction, 4),
        "bbox_m": bbox_json(&v.locked),
    });
    out.csv(&format!("points_lock{}.csv", l.joint), || {
        points_table(&v.locked)
    })?;
    layers.push(
        label,
        &v.locked.points,
        signed,
        COLORS[i % COLORS.len()],
        0.75,
    );
    Ok(summary)
}

/// The section and the top view, with the operating point of §4.1 for reference.
fn views(scn: &Scenario, signed: bool, layers: Layers) -> [View; 2] {
    let mut targets = Vec::new();
    let mut top_targets = Vec::new();
    if let Ok(x) = scn.robot.chain().forward(&theta_e_or_mid(scn)) {
        let p = x.translation.vector;
        targets.push(Target {
            label: "operating point P (§4.1)".into(),
            at: section(&p, signed),
            color: plot::COLORS[3],
        });
        top_targets.push(Target {
            label: "operating point P (§4.1)".into(),
            at: (p.x, p.y),
            color: plot::COLORS[3],
        });
    }
    [
        View {
            title: "section in the arm's vertical plane (every θ1)".into(),
            x_label: if signed {
                "reach in the plane of θ1, sign(y)·√(x² + y²) [m]".into()
            } else {
                "distance from joint 1's axis √(x² + y²) [m]".into()
            },
            y_label: "height z [m]".into(),
            layers: layers.side,
            targets,
        },
        View {
            title: "seen from above".into(),
            x_label: "x [m]".into(),
            y_label: "y [m]".into(),
            layers: layers.top,
            targets: top_targets,
        },
    ]
}

/// Height of the shoulder (joint 2's origin) [m].
fn full_z0(scn: &Scenario) -> f64 {
    let q = vec![0.0; scn.robot.dof()];
    scn.robot
        .chain()
        .frames(&q)
        .ok()
        .and_then(|f| f.get(1).map(|x| x.translation.vector.z))
        .unwrap_or(0.0)
}

/// The target of the file when given as joint angles, else the middle of the limits.
fn theta_e_or_mid(scn: &Scenario) -> Vec<f64> {
    scn.target_q().unwrap_or_else(|| {
        scn.robot
            .chain()
            .joints()
            .iter()
            .map(|j| 0.5 * (j.limits.min + j.limits.max))
            .collect()
    })
}
