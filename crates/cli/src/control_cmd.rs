//! Control subcommands: `linearise` (eqs. 5–6 at an operating point) and `place` (state-feedback
//! and observer gains by pole placement, §4.2, or by LQR and Kalman designs).
//!
//! The operating point is the paper's θe = (60°, −4°, 45°, −31°, 0°) on a 5-joint arm unless `--q` gives joint
//! angles or `--position`/`--pitch`/`--yaw` a Cartesian target (closed-form IK of §4.1). Angles on
//! the command line are radians, or degrees with `--deg`; the JSON output is always SI (rad,
//! rad/s, V) with matrices as row-major nested arrays and poles as `[re, im]` pairs [rad/s].
//! Every error reaches main, which prints it on one line and exits with code 2.

use crate::cli_util;
use anyhow::{Context, Result, bail};
use ftarm_control::{
    Arm, Design, DesignOptions, KalmanWeights, LqrWeights, Method, OperatingPoint, controllability,
    design, linearise, linearise_at, observability, operating_point, poles::to_pairs,
    scenario::rows,
};
use nalgebra::Complex;
use serde::Deserialize;
use serde_json::json;
use std::path::{Path, PathBuf};

/// Subcommands of this module.
#[derive(clap::Subcommand)]
pub enum Cmd {
    /// Linearise the actuated arm (eqs. 5–6, Coulomb term dropped) at an operating point:
    /// A (2n×2n), B (2n×n), C = [I 0]; with --qd/--v at a non-equilibrium point, with the drift
    /// f(x0, v0).
    Linearise(LineariseArgs),
    /// Controller and observer design at an operating point (pole placement, LQR, Kalman):
    /// state feedback v = v_e − K·(x − x_e) and a full-order observer with error dynamics
    /// A − L·C.
    Place(PlaceArgs),
}

/// How the operating point is chosen (shared by both subcommands).
#[derive(clap::Args, Debug)]
pub struct PointArgs {
    /// Robot file (.json) or URDF (.urdf); the linear model needs an actuator on every joint.
    #[arg(long)]
    pub robot: PathBuf,
    /// The chain in a URDF tree.
    #[command(flatten)]
    pub chain: cli_util::ChainArgs,
    /// Joint angles θ1,…,θn of the operating point (comma-separated); default on the paper's
    /// arm (fixtures/sirts.json) its θe (60°, −4°, 45°, −31°, 0°), required on any other.
    #[arg(long, allow_hyphen_values = true, conflicts_with = "position")]
    pub q: Option<String>,
    /// Cartesian target: tool position Px,Py,Pz [m], with --pitch (closed-form IK of §4.1, the
    /// paper's 5R arm) or with --rpy / --quat (the tool pose, numeric IK, any arm).
    #[arg(long, allow_hyphen_values = true)]
    pub position: Option<String>,
    /// Pitch θ234 of the Cartesian target.
    #[arg(long, allow_hyphen_values = true, requires = "position", conflicts_with_all = ["rpy", "quat"])]
    pub pitch: Option<f64>,
    /// Tool orientation as roll,pitch,yaw about the fixed x, y, z axes (URDF's rpy,
    /// R = Rz(y)·Ry(p)·Rx(r)), with --position: the operating point from the tool pose by the
    /// numeric IK.
    #[arg(
        long,
        allow_hyphen_values = true,
        requires = "position",
        conflicts_with = "quat"
    )]
    pub rpy: Option<String>,
    /// Tool orientation as a unit quaternion w,x,y,z (normalised if it is not), with --position.
    #[arg(long, allow_hyphen_values = true, requires = "position")]
    pub quat: Option<String>,
    /// Yaw θ5 of the Cartesian target.
    #[arg(
        long,
        allow_hyphen_values = true,
        requires = "position",
        default_value_t = 0.0
    )]
    pub yaw: f64,
    /// Angles (and speeds) on the command line are in degrees (deg/s).
    #[arg(long)]
    pub deg: bool,
}

/// Arguments of `linearise`.
#[derive(clap::Args, Debug)]
pub struct LineariseArgs {
    #[command(flatten)]
    pub point: PointArgs,
    /// Joint speeds θ̇0 for a non-equilibrium linearisation (comma-separated).
    #[arg(long, allow_hyphen_values = true)]
    pub qd: Option<String>,
    /// Voltages v0 [V] for a non-equilibrium linearisation (comma-separated); default v_e.
    #[arg(long, allow_hyphen_values = true)]
    pub v: Option<String>,
    /// One JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `place`.
#[derive(clap::Args, Debug)]
pub struct PlaceArgs {
    #[command(flatten)]
    pub point: PointArgs,
    /// JSON file `{"controller": [[re, im], …], "observer": [[re, im], …], "observer_factor": 4}`
    /// (every key optional; poles [rad/s], joint by joint for the canonical method). Defaults:
    /// joint 1 (−7, −9), joint 2 (−14, −16), joint 3 (−13, −15), joints 4–5 (−30, −40),
    /// observer 4× faster (the (−12, −14) on joints 2–3, made stiffer so that every
    /// Coulomb dead band is below 0.5°; see docs/control.md).
    #[arg(long)]
    pub poles: Option<PathBuf>,
    /// Design method of the controller: `canonical` (the paper's controllability canonical
    /// form), `robust` (Kautsky–Nichols–Van Dooren / Tits–Yang) or `lqr` (linear–quadratic
    /// regulator, with --q-diag and --r-diag).
    #[arg(long, default_value = "canonical")]
    pub method: String,
    /// Design method of the observer: `canonical`, `robust` or `kalman` (steady-state Kalman,
    /// with --w-diag and --v-diag); default: the same as --method (`canonical` with `lqr`).
    #[arg(long, visible_alias = "observer")]
    pub observer_method: Option<String>,
    /// LQR state weights Q = diag(Q1,…,Q2n), ≥ 0 (positions [1/rad²], then speeds [s²/rad²]).
    #[arg(long, allow_hyphen_values = true)]
    pub q_diag: Option<String>,
    /// LQR input weights R = diag(R1,…,Rn), > 0 [1/V²].
    #[arg(long, allow_hyphen_values = true)]
    pub r_diag: Option<String>,
    /// Kalman process-noise intensities W = diag(W1,…,W2n), ≥ 0 (on θ̇ [rad²/s], then θ̈
    /// [rad²/s³]).
    #[arg(long, allow_hyphen_values = true)]
    pub w_diag: Option<String>,
    /// Kalman measurement-noise intensities V = diag(V1,…,Vn), > 0 [rad²·s].
    #[arg(long, allow_hyphen_values = true)]
    pub v_diag: Option<String>,
    /// Sampling period of the digital implementation [s]: the discrete observer gain L_d, and
    /// with `lqr` the sampled regulator K_d (DARE on the ZOH model the closed loop uses).
    #[arg(long, default_value_t = ftarm_control::design::DEFAULT_PERIOD)]
    pub dt: f64,
    /// One JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// A poles file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PolesFile {
    controller: Option<Vec<[f64; 2]>>,
    observer: Option<Vec<[f64; 2]>>,
    observer_factor: Option<f64>,
}

/// Runs one subcommand.
pub fn run(cmd: Cmd) -> Result<()> {
    match cmd {
        Cmd::Linearise(a) => linearise_cmd(&a),
        Cmd::Place(a) => place_cmd(&a),
    }
}

fn load_arm(path: &Path, chain: &cli_util::ChainArgs) -> Result<Arm> {
    let robot = cli_util::load_robot_in(path, chain)?;
    Arm::new(robot).with_context(|| format!("robot file {}", path.display()))
}

fn operating_point(arm: &Arm, p: &PointArgs) -> Result<OperatingPoint> {
    let n = arm.dof();
    if let Some(pos) = &p.position {
        let xyz = cli_util::parse_list(pos, "--position")?;
        let [x, y, z] = xyz[..] else {
            bail!("--position: expected 3 values Px,Py,Pz, got {}", xyz.len());
        };
        if p.rpy.is_some() || p.quat.is_some() {
            let rotation = cli_util::orientation(p.rpy.as_deref(), p.quat.as_deref(), p.deg)?;
            let target =
                nalgebra::Isometry3::from_parts(nalgebra::Translation3::new(x, y, z), rotation);
            let seed = vec![0.0; n];
            return operating_point::from_pose(arm, &target, &seed, &Default::default())
                .context("operating point from the tool pose");
        }
        let pitch = cli_util::angle(
            p.pitch.context(
                "--position needs an orientation: --pitch (the paper's 5R), --rpy or --quat",
            )?,
            p.deg,
        );
        let yaw = cli_util::angle(p.yaw, p.deg);
        return operating_point::from_cartesian(arm, [x, y, z], pitch, yaw)
            .context("operating point");
    }
    let q = match &p.q {
        Some(s) => cli_util::parse_angles(s, "--q", p.deg)?,
        None if ftarm_report::paper::is_paper_arm(arm.robot()) => ftarm_report::paper::q_e(),
        None => bail!(
            "--q (or --position) is required: the default θe is the paper arm's, and this is another arm"
        ),
    };
    operating_point::from_joints(arm, &q).context("operating point")
}

fn deg_list(v: &[f64]) -> Vec<f64> {
    v.iter().map(|x| x.to_degrees()).collect()
}

fn linearise_cmd(a: &LineariseArgs) -> Result<()> {
    let arm = load_arm(&a.point.robot, &a.point.chain)?;
    let op = operating_point(&arm, &a.point)?;
    let n = arm.dof();
    let equilibrium = a.qd.is_none() && a.v.is_none();
    let lin = if equilibrium {
        linearise_at(&arm, &op)?
    } else {
        let qd = match &a.qd {
            Some(s) => cli_util::parse_angles(s, "--qd", a.point.deg)?,
            None => vec![0.0; n],
        };
        let v = match &a.v {
            Some(s) => cli_util::parse_list(s, "--v")?,
            None => op.v_e.as_slice().to_vec(),
        };
        linearise(&arm, op.q_e.as_slice(), &qd, &v).context("linearisation")?
    };
    let opts = ftarm_control::StructureOptions::default();
    let ctrb = controllability(&lin.A, &lin.B, &opts)?;
    let obsv = observability(&lin.A, &lin.C, &opts)?;
    if a.json {
        let mut out = json!({
            "robot": arm.robot().name(),
            "q_e": op.q_e.as_slice(),
            "v_e": op.v_e.as_slice(),
            "A": rows(&lin.A),
            "B": rows(&lin.B),
            "C": rows(&lin.C),
            "equilibrium": equilibrium,
            "controllable_rank": ctrb.rank,
            "observable_rank": obsv.rank,
            "rank_tolerance": opts.rel_tol,
            "source": op.source,
        });
        if !equilibrium {
            out["x0"] = json!(lin.x0.as_slice());
            out["v0"] = json!(lin.v0.as_slice());
            out["drift"] = json!(lin.drift.as_slice());
        }
        return cli_util::print_json(&out);
    }
    outln!(
        "robot {}, operating point θe = {:.4?} deg",
        arm.robot().name(),
        deg_list(op.q_e.as_slice())
    );
    outln!("v_e = {:.4?} V", op.v_e.as_slice());
    if !equilibrium {
        outln!("non-equilibrium point: drift f(x0, v0) = {:.4e}", lin.drift);
    }
    outln!("A_lin = {:.6}", lin.A);
    outln!("B_lin = {:.6}", lin.B);
    outln!(
        "controllable subspace {} of {}, observable {} of {} (tolerance {:e})",
        ctrb.rank,
        ctrb.n,
        obsv.rank,
        obsv.n,
        opts.rel_tol
    );
    Ok(())
}

fn to_complex(v: &[[f64; 2]]) -> Vec<Complex<f64>> {
    v.iter().map(|&[r, i]| Complex::new(r, i)).collect()
}

/// A diagonal weight from `--flag v1,…,vk`: exactly `count` finite entries, each ≥ 0, or > 0
/// when `definite` (R and V must be positive definite).
fn weight_diag(
    text: &str,
    flag: &str,
    count: usize,
    what: &str,
    definite: bool,
) -> Result<Vec<f64>> {
    let v = cli_util::parse_list(text, flag)?;
    if v.len() != count {
        bail!(
            "{flag}: expected {count} values (the diagonal of {what}), got {}",
            v.len()
        );
    }
    for (i, &x) in v.iter().enumerate() {
        if definite && x <= 0.0 {
            bail!(
                "{flag}: entry {} is {x}: {what} must be positive definite (every entry > 0)",
                i + 1
            );
        }
        if x < 0.0 {
            bail!(
                "{flag}: entry {} is {x}: {what} must be positive semi-definite (every entry ≥ 0)",
                i + 1
            );
        }
    }
    Ok(v)
}

/// Both flags of a weight pair, or neither (an error naming the method they belong to).
fn weight_pair<'a>(
    a: &'a Option<String>,
    b: &'a Option<String>,
    used: bool,
    names: [&str; 2],
    method: &str,
) -> Result<Option<(&'a str, &'a str)>> {
    match (a, b, used) {
        (Some(x), Some(y), true) => Ok(Some((x, y))),
        (None, None, false) => Ok(None),
        (_, _, true) => bail!("{method} needs both {} and {}", names[0], names[1]),
        (_, _, false) => bail!("{} and {} are only used with {method}", names[0], names[1]),
    }
}

fn place_cmd(a: &PlaceArgs) -> Result<()> {
    let arm = load_arm(&a.point.robot, &a.point.chain)?;
    let op = operating_point(&arm, &a.point)?;
    let mut opts = design_options(a, arm.dof())?;
    if let Some(path) = &a.poles {
        read_poles(path, &mut opts)?;
    }
    let d = design(&arm, &op, &opts).context("controller design")?;
    if a.json {
        return cli_util::print_json(&design_json(&arm, &op, &d));
    }
    print_design(&op, &d);
    Ok(())
}

/// The controller and observer methods and weights of the command line, each checked.
fn design_options(a: &PlaceArgs, n: usize) -> Result<DesignOptions> {
    let method: Method = a.method.parse()?;
    if method == Method::Kalman {
        bail!("--method kalman: the Kalman design is an observer; use --observer kalman");
    }
    let observer_method: Method = match &a.observer_method {
        Some(m) => m.parse()?,
        None if method == Method::Lqr => Method::Canonical,
        None => method,
    };
    if observer_method == Method::Lqr {
        bail!("--observer lqr: the LQR design is a controller; use --observer kalman");
    }
    let lqr = weight_pair(
        &a.q_diag,
        &a.r_diag,
        method == Method::Lqr,
        ["--q-diag", "--r-diag"],
        "--method lqr",
    )?
    .map(|(q, r)| -> Result<LqrWeights> {
        Ok(LqrWeights::diagonal(
            &weight_diag(q, "--q-diag", 2 * n, "Q", false)?,
            &weight_diag(r, "--r-diag", n, "R", true)?,
        )?)
    })
    .transpose()?;
    let kalman = weight_pair(
        &a.w_diag,
        &a.v_diag,
        observer_method == Method::Kalman,
        ["--w-diag", "--v-diag"],
        "--observer kalman",
    )?
    .map(|(w, v)| -> Result<KalmanWeights> {
        Ok(KalmanWeights::diagonal(
            &weight_diag(w, "--w-diag", 2 * n, "W", false)?,
            &weight_diag(v, "--v-diag", n, "V", true)?,
        )?)
    })
    .transpose()?;
    Ok(DesignOptions {
        method,
        observer_method,
        dt: a.dt,
        lqr,
        kalman,
        ..DesignOptions::default()
    })
}

/// The poles of a `--poles` file into `opts`.
fn read_poles(path: &std::path::Path, opts: &mut DesignOptions) -> Result<()> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("poles file {}", path.display()))?;
    let file: PolesFile =
        serde_json::from_str(&text).with_context(|| format!("poles file {}", path.display()))?;
    if let Some(c) = &file.controller {
        opts.controller_poles = to_complex(c);
    }
    if let Some(o) = &file.observer {
        opts.observer_poles = Some(to_complex(o));
    }
    if let Some(f) = file.observer_factor {
        opts.observer_factor = f;
    }
    Ok(())
}

/// The design as one JSON object (`--json`).
fn design_json(arm: &Arm, op: &OperatingPoint, d: &Design) -> serde_json::Value {
    let mut out = json!({
        "robot": arm.robot().name(),
        "q_e": op.q_e.as_slice(),
        "v_e": op.v_e.as_slice(),
        "method": d.controller.method.name(),
        "variant": d.controller.variant,
        "K": rows(&d.k()),
        "K_i": d.k_i().map(|m| rows(&m)),
        "controller_poles": to_pairs(&d.controller.requested),
        "pole_source": d.controller_pole_source,
        "integral_source": d.integral_source,
        "integral_band_deg": d.integral.as_ref().map(|i| i.band.to_degrees()),
        "achieved_poles": d.controller.achieved.matched,
        "max_rel_error": d.controller.achieved.max_rel_error,
        "eigenvector_condition": d.controller.eigenvector_condition,
        "observer_method": d.observer.method.name(),
        "observer_variant": d.observer.variant,
        "L": rows(&d.observer.k),
        "observer_poles": to_pairs(&d.observer_poles),
        "achieved_observer_poles": d.observer.achieved.matched,
        "observer_max_rel_error": d.observer.achieved.max_rel_error,
        "dt": d.digital.model.dt,
        "L_d": rows(&d.digital.observer_placement.k),
        "achieved_observer_poles_z": d.digital.observer_placement.achieved.matched,
    });
    // The sampled regulator (LQR only): the gain the digital loop runs, and its poles.
    if let Some(kd) = &d.digital.controller_placement {
        out["K_d"] = json!(rows(&kd.k));
        out["controller_poles_z"] = json!(to_pairs(&kd.requested));
        out["achieved_poles_z"] = json!(kd.achieved.matched);
        out["max_rel_error_z"] = json!(kd.achieved.max_rel_error);
    }
    out
}

/// The design for the terminal.
fn print_design(op: &OperatingPoint, d: &Design) {
    outln!(
        "operating point θe = {:.4?} deg, v_e = {:.4?} V",
        deg_list(op.q_e.as_slice()),
        op.v_e.as_slice()
    );
    outln!(
        "controller: {} ({}), v = v_e − K·(x − x_e)",
        d.controller.method.name(),
        d.controller.variant
    );
    outln!("K = {:.6}", d.k());
    outln!(
        "achieved poles {:.4?} (largest relative error {:.2e})",
        d.controller.achieved.matched,
        d.controller.achieved.max_rel_error
    );
    outln!(
        "observer: {} ({}), error dynamics A − L·C",
        d.observer.method.name(),
        d.observer.variant
    );
    outln!("L = {:.6}", d.observer.k);
    outln!(
        "achieved observer poles {:.4?} (largest relative error {:.2e})",
        d.observer.achieved.matched,
        d.observer.achieved.max_rel_error
    );
}
