//! Kinematics subcommands: `fk`, `ik`, `workspace`, `urdf`.
//!
//! Angles are radians unless `--deg` is given (then degrees, in and out; the JSON says which in
//! its `"unit"` field). Joints are numbered 1…n. `--robot` takes a robot file (`.json`, listing
//! its joints or over a URDF) or a URDF (`.urdf`); `--tip LINK` / `--base LINK` choose the chain
//! in a URDF tree, and the import's note (what was welded and lumped) goes to stderr. `--json` prints one JSON object on stdout; otherwise a short human-readable
//! report. Every error reaches main, which prints it on one line and exits with code 2.

use crate::cli_util;
use anyhow::{Context, Result, bail};
use ftarm_kinematics::workspace::{self, Lock, Sampling, Workspace, WorkspaceOptions};
use ftarm_kinematics::{ClosedIkSolutions, Robot, Sirts5r, wrap_pi};
use nalgebra::{Isometry3, Matrix4, Vector3};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

/// Subcommands of this module.
#[derive(clap::Subcommand)]
pub enum Cmd {
    /// Forward kinematics: tool pose (and optionally every joint frame) for joint angles.
    Fk(FkArgs),
    /// Closed-form inverse kinematics of the paper's 5R arm (§4.1): every solution for a tool
    /// position, pitch θ234 and yaw θ5, each flagged within/outside the joint limits.
    Ik(IkArgs),
    /// Sample the workspace (Fig. 8): tool positions, bounding box, voxel volume; optionally
    /// with one joint locked, and the fraction of the workspace kept.
    Workspace(WorkspaceArgs),
    /// Convert between robot file and URDF: a `.json` robot is written as URDF, a `.urdf` as
    /// a robot file (JSON).
    Urdf(UrdfArgs),
}

/// Arguments of `fk`.
#[derive(clap::Args, Debug)]
pub struct FkArgs {
    /// Robot file (.json) or URDF (.urdf).
    #[arg(long)]
    pub robot: PathBuf,
    /// The chain in a URDF tree.
    #[command(flatten)]
    pub chain: cli_util::ChainArgs,
    /// Joint angles θ1,…,θn (comma-separated).
    #[arg(long, allow_hyphen_values = true)]
    pub q: String,
    /// Angles in degrees (input and output).
    #[arg(long)]
    pub deg: bool,
    /// Also report every joint frame X_0j.
    #[arg(long)]
    pub frames: bool,
    /// One JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `ik`: the closed form of §4.1, or with `--lock` the locked-joint solver.
#[derive(clap::Args, Debug)]
pub struct IkArgs {
    /// Robot file (.json) or URDF (.urdf); must have the paper's 5R structure.
    #[arg(long)]
    pub robot: PathBuf,
    /// The chain in a URDF tree.
    #[command(flatten)]
    pub chain: cli_util::ChainArgs,
    /// Tool position Px,Py,Pz [m].
    #[arg(long, allow_hyphen_values = true)]
    pub position: String,
    /// Pitch θ234 = θ2 + θ3 + θ4 (with θ1 = atan2(Py, Px)).
    #[arg(long, allow_hyphen_values = true)]
    pub pitch: f64,
    /// Yaw θ5.
    #[arg(long, allow_hyphen_values = true, default_value_t = 0.0)]
    pub yaw: f64,
    /// Angles in degrees (input and output).
    #[arg(long)]
    pub deg: bool,
    /// Only the paper's choice (base facing the target, θ3 ≥ 0).
    #[arg(long, conflicts_with = "lock")]
    pub paper: bool,
    /// One JSON object on stdout.
    #[arg(long)]
    pub json: bool,
    /// A locked joint and the task priorities (§5.1): the closed form gives way to the
    /// accommodation crate's prioritised solver.
    #[command(flatten)]
    pub locked: crate::accom_cmd::LockArgs,
}

/// Arguments of `workspace`.
#[derive(clap::Args, Debug)]
pub struct WorkspaceArgs {
    /// Robot file (.json) or URDF (.urdf).
    #[arg(long)]
    pub robot: PathBuf,
    /// The chain in a URDF tree.
    #[command(flatten)]
    pub chain: cli_util::ChainArgs,
    /// Lock joint J at ANGLE (`J=ANGLE`, J from 1; ANGLE in degrees with --deg).
    #[arg(long, value_name = "J=ANGLE", allow_hyphen_values = true)]
    pub lock: Option<String>,
    /// The lock angle is in degrees.
    #[arg(long)]
    pub deg: bool,
    /// Random joint samples (uniform inside the limits).
    #[arg(long, default_value_t = 100_000)]
    pub samples: usize,
    /// RNG seed of the samples.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Sample a regular grid of K values per joint instead (limits included).
    #[arg(long, value_name = "K", conflicts_with_all = ["samples", "seed"])]
    pub grid: Option<usize>,
    /// Voxel side of the volume estimate [m].
    #[arg(long, default_value_t = 0.02)]
    pub voxel: f64,
    /// Output folder: points.csv (the arm as asked: locked with --lock), points_full.csv
    /// (with --lock: the healthy arm), summary.json.
    #[arg(long)]
    pub out: PathBuf,
    /// Print the summary as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `urdf`.
#[derive(clap::Args, Debug)]
pub struct UrdfArgs {
    /// Robot file (.json → URDF out) or URDF (.urdf → robot file out).
    #[arg(long)]
    pub robot: PathBuf,
    /// The chain in a URDF tree.
    #[command(flatten)]
    pub chain: cli_util::ChainArgs,
    /// Write here (whole or not at all) instead of stdout.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Runs one subcommand.
pub fn run(cmd: Cmd) -> Result<()> {
    match cmd {
        Cmd::Fk(a) => fk(&a),
        Cmd::Ik(a) => ik(&a),
        Cmd::Workspace(a) => workspace_cmd(&a),
        Cmd::Urdf(a) => urdf(&a),
    }
}

/// Loads a robot file, or a URDF when the extension is `.urdf`, with the chain `chain`.
fn load(path: &Path, chain: &cli_util::ChainArgs) -> Result<Robot> {
    cli_util::load_robot_in(path, chain)
}

fn is_urdf(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("urdf"))
}

/// Radians to the output unit.
fn out_angle(v: f64, deg: bool) -> f64 {
    if deg { v.to_degrees() } else { v }
}

fn unit(deg: bool) -> &'static str {
    if deg { "deg" } else { "rad" }
}

fn rows3(m: &nalgebra::Matrix3<f64>) -> Value {
    json!(
        (0..3)
            .map(|i| [m[(i, 0)], m[(i, 1)], m[(i, 2)]])
            .collect::<Vec<_>>()
    )
}

fn pose_rows(x: &Isometry3<f64>) -> Value {
    let m: Matrix4<f64> = x.to_homogeneous();
    json!(
        (0..4)
            .map(|i| [m[(i, 0)], m[(i, 1)], m[(i, 2)], m[(i, 3)]])
            .collect::<Vec<_>>()
    )
}

fn vec3(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn fk(a: &FkArgs) -> Result<()> {
    let robot = load(&a.robot, &a.chain)?;
    let q = cli_util::parse_angles(&a.q, "--q", a.deg)?;
    let chain = robot.chain();
    let x = chain.forward(&q).context("--q")?;
    let frames = chain.frames(&q)?;
    let violations: Vec<usize> = chain.limit_violations(&q)?.iter().map(|i| i + 1).collect();
    let p = x.translation.vector;
    let r = x.rotation.to_rotation_matrix().into_inner();
    if a.json {
        let mut out = json!({
            "robot": robot.name(),
            "unit": unit(a.deg),
            "q": q.iter().map(|v| out_angle(*v, a.deg)).collect::<Vec<_>>(),
            "position": vec3(&p),
            "rotation": rows3(&r),
            "pose": pose_rows(&x),
            "within_limits": violations.is_empty(),
            "limit_violations": violations,
        });
        if a.frames {
            out["frames"] = json!(
                frames
                    .iter()
                    .zip(chain.joints())
                    .enumerate()
                    .map(|(i, (f, j))| json!({
                        "joint": i + 1,
                        "name": j.name,
                        "position": vec3(&f.translation.vector),
                        "rotation": rows3(&f.rotation.to_rotation_matrix().into_inner()),
                    }))
                    .collect::<Vec<_>>()
            );
        }
        return cli_util::print_json(&out);
    }
    outln!("robot {} — forward kinematics", robot.name());
    outln!(
        "q [{}]: {}",
        unit(a.deg),
        join(q.iter().map(|v| out_angle(*v, a.deg)), 4)
    );
    outln!("position [m]: ({:.5}, {:.5}, {:.5})", p.x, p.y, p.z);
    outln!("rotation [s n a]:");
    for i in 0..3 {
        outln!("  {:>9.5} {:>9.5} {:>9.5}", r[(i, 0)], r[(i, 1)], r[(i, 2)]);
    }
    if a.frames {
        for (i, f) in frames.iter().enumerate() {
            let o = f.translation.vector;
            outln!(
                "frame {}: origin ({:.5}, {:.5}, {:.5}) m",
                i + 1,
                o.x,
                o.y,
                o.z
            );
        }
    }
    if violations.is_empty() {
        outln!("within the joint limits");
    } else {
        outln!("OUTSIDE the limits of joint(s) {violations:?}");
    }
    Ok(())
}

fn join(v: impl Iterator<Item = f64>, digits: usize) -> String {
    v.map(|x| format!("{x:.digits$}"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn ik(a: &IkArgs) -> Result<()> {
    let robot = load(&a.robot, &a.chain)?;
    if a.locked.lock.is_some() {
        return crate::accom_cmd::run_locked_ik(
            &robot,
            &a.position,
            a.pitch,
            a.yaw,
            a.deg,
            a.json,
            &a.locked,
        );
    }
    let p = cli_util::parse_list(&a.position, "--position")?;
    let [px, py, pz] = p[..] else {
        bail!("--position: expected 3 values Px,Py,Pz, got {}", p.len());
    };
    for (name, v) in [("--pitch", a.pitch), ("--yaw", a.yaw)] {
        if !v.is_finite() {
            bail!("{name}: {v} is not finite");
        }
    }
    let arm = Sirts5r::from_robot(&robot).context("closed-form IK")?;
    let position = Vector3::new(px, py, pz);
    let (pitch, yaw) = (
        cli_util::angle(a.pitch, a.deg),
        cli_util::angle(a.yaw, a.deg),
    );
    let sols = arm.ik(&position, pitch, yaw)?;
    print_ik(&robot, a, &sols)
}

fn print_ik(robot: &Robot, a: &IkArgs, sols: &ClosedIkSolutions) -> Result<()> {
    let chosen: Vec<_> = sols
        .solutions
        .iter()
        .filter(|s| !a.paper || s.paper_choice)
        .collect();
    let deg = a.deg;
    if a.json {
        let list: Vec<Value> = chosen
            .iter()
            .map(|s| {
                json!({
                    "q": s.q.iter().map(|v| out_angle(*v, deg)).collect::<Vec<_>>(),
                    "within_limits": s.within_limits,
                    "limit_violations": s.violations.iter().map(|i| i + 1).collect::<Vec<_>>(),
                    "base": s.base,
                    "elbow": s.elbow,
                    "theta3_positive": s.theta3_positive,
                    "paper_choice": s.paper_choice,
                    "pitch": out_angle(wrap_pi(s.q[1] + s.q[2] + s.q[3]), deg),
                    "position_error_m": s.position_error,
                    "orientation_error_rad": s.orientation_error,
                })
            })
            .collect();
        let paper = chosen.iter().position(|s| s.paper_choice);
        return cli_util::print_json(&json!({
            "robot": robot.name(),
            "unit": unit(deg),
            "target": {
                "position": vec3(&sols.target.translation.vector),
                "pitch": a.pitch,
                "yaw": a.yaw,
                "approach": vec3(&(sols.target.rotation * Vector3::z())),
            },
            "solutions": list,
            "paper_choice": paper,
            "theta1_free": sols.theta1_free,
        }));
    }
    let p = sols.target.translation.vector;
    outln!(
        "robot {} — closed-form IK (§4.1) for P = ({:.5}, {:.5}, {:.5}) m, pitch {} {u}, yaw {} {u}",
        robot.name(),
        p.x,
        p.y,
        p.z,
        a.pitch,
        a.yaw,
        u = unit(deg)
    );
    for s in chosen {
        let flag = if s.within_limits {
            "within limits".to_owned()
        } else {
            let v: Vec<usize> = s.violations.iter().map(|i| i + 1).collect();
            format!("OUTSIDE limits of joint(s) {v:?}")
        };
        outln!(
            "  q [{}] = ({})  base {:?}, elbow {:?}{}: {flag}",
            unit(deg),
            join(s.q.iter().map(|v| out_angle(*v, deg)), 4),
            s.base,
            s.elbow,
            if s.paper_choice {
                ", paper's choice"
            } else {
                ""
            }
        );
    }
    if sols.theta1_free {
        outln!("  note: P and the approach vector lie on the base axis: θ1 is free (shown as 0)");
    }
    Ok(())
}

fn parse_lock(text: &str, deg: bool) -> Result<Lock> {
    let (j, v) = text
        .split_once('=')
        .with_context(|| format!("--lock: expected J=ANGLE, got '{text}'"))?;
    let joint: usize = j
        .trim()
        .parse()
        .with_context(|| format!("--lock: joint '{j}' is not a number"))?;
    if joint == 0 {
        bail!("--lock: joints are numbered from 1");
    }
    let angle = cli_util::parse_list(v, "--lock angle")?;
    let [angle] = angle[..] else {
        bail!("--lock: one angle expected, got '{v}'");
    };
    Ok(Lock {
        joint: joint - 1,
        angle: cli_util::angle(angle, deg),
    })
}

fn summary_of(w: &Workspace) -> Value {
    json!({
        "points": w.points.len(),
        "volume_m3": w.volume(),
        "voxels": w.voxels.len(),
        "bbox_min_m": vec3(&w.bbox_min),
        "bbox_max_m": vec3(&w.bbox_max),
        "bbox_volume_m3": w.bbox_volume(),
    })
}

fn points_csv(w: &Workspace) -> Result<Vec<u8>> {
    let mut wr = csv::Writer::from_writer(Vec::new());
    wr.write_record(["x_m", "y_m", "z_m"])?;
    for p in &w.points {
        wr.write_record([p.x.to_string(), p.y.to_string(), p.z.to_string()])?;
    }
    Ok(wr.into_inner()?)
}

fn workspace_cmd(a: &WorkspaceArgs) -> Result<()> {
    let robot = load(&a.robot, &a.chain)?;
    let lock = a
        .lock
        .as_deref()
        .map(|t| parse_lock(t, a.deg))
        .transpose()?;
    let sampling = match a.grid {
        Some(per_joint) => Sampling::Grid { per_joint },
        None => Sampling::Random {
            samples: a.samples,
            seed: a.seed,
        },
    };
    let opts = WorkspaceOptions {
        sampling,
        voxel_size: a.voxel,
    };
    let sampling_json = match sampling {
        Sampling::Random { samples, seed } => json!({"random": {"samples": samples, "seed": seed}}),
        Sampling::Grid { per_joint } => json!({"grid": {"per_joint": per_joint}}),
    };
    let mut summary = json!({
        "robot": robot.name(),
        "sampling": sampling_json,
        "voxel_size_m": a.voxel,
        "method": "tool positions of joint samples inside the limits; volume = occupied voxels x voxel volume; kept = |locked voxels| / |full voxels U locked voxels|",
    });
    let (asked, full) = match lock {
        Some(l) => {
            let cmp = workspace::compare_locked(robot.chain(), &opts, l)?;
            summary["lock"] = json!({"joint": l.joint + 1, "angle": out_angle(l.angle, a.deg), "unit": unit(a.deg)});
            summary["full"] = summary_of(&cmp.full);
            summary["full"]["voxels_with_locked"] = json!(cmp.full_voxels);
            summary["locked"] = summary_of(&cmp.locked);
            summary["kept_fraction"] = json!(cmp.kept_fraction);
            (cmp.locked, Some(cmp.full))
        }
        None => {
            let w = workspace::sample(robot.chain(), &opts, None)?;
            summary["full"] = summary_of(&w);
            (w, None)
        }
    };
    // The run's files as one set: all of them, or none (nothing half-written, no stray
    // temporary file).
    let mut files = vec![("points.csv".to_string(), points_csv(&asked)?)];
    if let Some(f) = &full {
        files.push(("points_full.csv".to_string(), points_csv(f)?));
    }
    let text = serde_json::to_string_pretty(&summary)?;
    files.push(("summary.json".to_string(), text.into_bytes()));
    cli_util::write_set(&a.out, &files)?;
    if a.json {
        return cli_util::print_json(&summary);
    }
    let w = &summary["full"];
    outln!(
        "robot {} — workspace: {} points, volume ≈ {:.4} m³ ({} voxels of {} m), bbox {:?} … {:?} m",
        robot.name(),
        w["points"],
        w["volume_m3"].as_f64().unwrap_or(f64::NAN),
        w["voxels"],
        a.voxel,
        vec3(&full.as_ref().unwrap_or(&asked).bbox_min),
        vec3(&full.as_ref().unwrap_or(&asked).bbox_max),
    );
    if let Some(l) = lock {
        outln!(
            "joint {} locked at {} {}: volume ≈ {:.4} m³, {:.1} % of the workspace kept",
            l.joint + 1,
            out_angle(l.angle, a.deg),
            unit(a.deg),
            asked.volume(),
            100.0 * summary["kept_fraction"].as_f64().unwrap_or(f64::NAN)
        );
    }
    outln!("wrote {}", a.out.display());
    Ok(())
}

fn urdf(a: &UrdfArgs) -> Result<()> {
    let text = if is_urdf(&a.robot) {
        // Validated (Robot::new) before it is written out.
        load(&a.robot, &a.chain)?.to_json_string() + "\n"
    } else {
        load(&a.robot, &a.chain)?.to_urdf()
    };
    match &a.out {
        Some(path) => cli_util::write_file(path, text.as_bytes()),
        None => {
            outp!("{text}");
            Ok(())
        }
    }
}
