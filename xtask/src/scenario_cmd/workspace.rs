//! Scenario `workspace` (§5, eq. 7, Fig. 8): the tool positions the arm reaches within its joint
//! limits, sampled by the kinematics crate, with and without locked joints; the volume kept.
//!
//! The paper draws the workspace in perspective; here it is drawn as two occupancy maps — the
//! section through joint 1's axis (distance from the axis against height) and the view from
//! above — with the locked arm's workspace over the full one.

use super::RunOptions;
use super::output::{Outputs, Table, round, round_all};
use super::plot::{self, Layer, Target, View};
use super::spec::Scenario;
use anyhow::{Context, Result};
use ftarm_kinematics::workspace::{self, Sampling, Workspace, WorkspaceOptions};
use nalgebra::Vector3;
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

/// Runs the scenario.
pub fn run(scn: &Scenario, ro: &RunOptions) -> Result<Outputs> {
    let spec = scn
        .file
        .workspace
        .as_ref()
        .context("workspace section missing")?;
    let chain = scn.robot.chain();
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
    let lim1 = chain.joints()[0].limits;
    let signed = lim1.min >= 0.0 && lim1.max <= std::f64::consts::PI;
    let section = |p: &Vector3<f64>| section(p, signed);
    let mut out = Outputs::new(&scn.file.name, scn.file.kind.as_str(), ro.render);
    let full = workspace::sample(chain, &opts, None).context("sampling the workspace")?;
    out.summary.put("samples", spec.samples, "1");
    out.summary.put("voxel_size", opts.voxel_size, "m");
    out.summary
        .put("full_volume", round(full.volume(), 5), "m^3");
    out.summary.put("full_bbox", bbox_json(&full), "m");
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
    out.csv("points_full.csv", || points_table(&full))?;

    let colors = [
        plot::COLORS[1],
        plot::COLORS[3],
        plot::COLORS[2],
        plot::COLORS[4],
    ];
    let mut side = vec![Layer {
        label: "full arm".into(),
        rects: plot::occupied_runs(full.points.iter().map(section), CELL_M),
        color: plot::COLORS[0],
        alpha: 0.35,
    }];
    let mut top = vec![Layer {
        label: "full arm".into(),
        rects: plot::occupied_runs(full.points.iter().map(|p| (p.x, p.y)), CELL_M),
        color: plot::COLORS[0],
        alpha: 0.35,
    }];
    let mut locks = Vec::new();
    for (i, l) in spec.locks.iter().enumerate() {
        let lock = ftarm_accommodation::Lock {
            joint: l.joint - 1,
            angle: l.angle_deg.to_radians(),
        };
        // The volumes (locked, and the union that estimates the healthy one) are the
        // accommodation crate's.
        // The healthy sampling `full` is shared by every lock.
        let v = ftarm_accommodation::locked_volume(chain, &opts, &full, lock)
            .with_context(|| format!("workspace with joint {} locked", l.joint))?;
        let cmp = &v;
        let label = format!("joint {} locked at {}°", l.joint, l.angle_deg);
        out.say(format!(
            "{label}: volume ≈ {:.3} m³, keeps {:.1} % of the workspace (of {:.3} m³: the healthy arm's voxels with those only the locked arm's denser samples found)",
            v.locked_volume,
            100.0 * v.kept_fraction,
            v.union_volume
        ));
        locks.push(json!({
            "joint": l.joint,
            "angle_deg": l.angle_deg,
            "volume_m3": round(v.locked_volume, 5),
            "full_volume_with_locked_m3": round(v.union_volume, 5),
            "kept_fraction": round(v.kept_fraction, 4),
            "bbox_m": bbox_json(&cmp.locked),
        }));
        out.csv(&format!("points_lock{}.csv", l.joint), || {
            points_table(&cmp.locked)
        })?;
        let color = colors[i % colors.len()];
        side.push(Layer {
            label: label.clone(),
            rects: plot::occupied_runs(cmp.locked.points.iter().map(section), CELL_M),
            color,
            alpha: 0.75,
        });
        top.push(Layer {
            label,
            rects: plot::occupied_runs(cmp.locked.points.iter().map(|p| (p.x, p.y)), CELL_M),
            color,
            alpha: 0.75,
        });
    }
    out.summary.put("locks", locks, "");

    // The operating point of §4.1 for reference.
    let mut targets = Vec::new();
    let mut top_targets = Vec::new();
    if let Ok(x) = chain.forward(&theta_e_or_mid(scn)) {
        let p = x.translation.vector;
        targets.push(Target {
            label: "operating point P (§4.1)".into(),
            at: section(&p),
            color: plot::COLORS[3],
        });
        top_targets.push(Target {
            label: "operating point P (§4.1)".into(),
            at: (p.x, p.y),
            color: plot::COLORS[3],
        });
    }
    let views = [
        View {
            title: "section in the arm's vertical plane (every θ1)".into(),
            x_label: if signed {
                "reach in the plane of θ1, sign(y)·√(x² + y²) [m]".into()
            } else {
                "distance from joint 1's axis √(x² + y²) [m]".into()
            },
            y_label: "height z [m]".into(),
            layers: side,
            targets,
        },
        View {
            title: "seen from above".into(),
            x_label: "x [m]".into(),
            y_label: "y [m]".into(),
            layers: top,
            targets: top_targets,
        },
    ];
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
