//! Dynamics subcommand: `dynamics` prints the rigid-body terms H(θ), C(θ, θ̇), C·θ̇, g(θ), the
//! RNEA torque τ = H·θ̈ + C·θ̇ + g for a given θ̈ (`--qdd`), the rigid forward dynamics
//! θ̈_rigid = H⁻¹(τ_applied − C·θ̇ − g) (`--tau`, default 0: the free arm), and — when every joint
//! has an actuator — the actuated arm's accelerations θ̈ (eq. 2 of the paper with the Coulomb
//! term N·Fs·sgn(θ̇), sgn(0) = 0), at one state (`--q`, `--qd`, `--qdd`, `--tau`, `--v`) or at
//! every state of a JSON file (`--states`).
//!
//! `--robot` takes a robot file or a URDF (`--tip`, `--base` choose the chain): a robot without
//! motor data (any URDF) gets the rigid terms, and `qdd` is left out with a `note` saying why.
//!
//! Inputs: θ [rad] (or [deg] with `--deg`), θ̇ [rad/s] (or [deg/s] with `--deg`), θ̈ [rad/s²]
//! (or [deg/s²]), joint torques [N·m], amplifier voltages v [V] as commanded: the amplifier
//! saturation of the simulation (±voltage_limit of each actuator) is applied and the applied
//! voltage is printed beside the commanded one; θ̈ is for the applied voltage. Outputs always SI:
//! H [kg·m²] (rotor inertia not included: M = Ia·N² + H), C [N·m·s/rad], C·θ̇, g and τ [N·m],
//! θ̈ [rad/s²]; matrices as row-major nested arrays. Joints are numbered 1…n. A result that is
//! not finite (θ̇ so large that C·θ̇ overflows, …) is an error naming the quantity, not a `NaN`
//! printed.

use crate::cli_util;
use anyhow::{Context, Result, bail};
use ftarm_dynamics::{
    Data, Model, actuated_forward_dynamics, coriolis_matrix, coriolis_torque, crba,
    forward_dynamics, gravity, rnea,
};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Subcommands of this module.
#[derive(clap::Subcommand)]
pub enum Cmd {
    /// Dynamics terms H, C, C·θ̇, g and the actuated accelerations θ̈ (eq. 2 with Coulomb
    /// friction) at one state or at every state of a file.
    Dynamics(DynArgs),
}

/// Arguments of `dynamics`.
#[derive(clap::Args, Debug)]
pub struct DynArgs {
    /// Robot file (.json) or URDF (.urdf) with link parameters for every joint (actuators
    /// only for the actuated θ̈).
    #[arg(long)]
    pub robot: PathBuf,
    /// The chain in a URDF tree.
    #[command(flatten)]
    pub chain: cli_util::ChainArgs,
    /// Joint angles θ1,…,θn (comma-separated) [rad, or deg with --deg].
    #[arg(long, allow_hyphen_values = true, conflicts_with = "states")]
    pub q: Option<String>,
    /// Joint speeds (comma-separated) [rad/s, or deg/s with --deg]; default zero.
    #[arg(long, allow_hyphen_values = true, conflicts_with = "states")]
    pub qd: Option<String>,
    /// Joint accelerations (comma-separated) [rad/s², or deg/s² with --deg]: adds the RNEA
    /// torque τ = H·θ̈ + C·θ̇ + g.
    #[arg(long, allow_hyphen_values = true, conflicts_with = "states")]
    pub qdd: Option<String>,
    /// Joint torques applied to the rigid arm (comma-separated) [N·m]; default zero.
    #[arg(long, allow_hyphen_values = true, conflicts_with = "states")]
    pub tau: Option<String>,
    /// Amplifier voltages (comma-separated) [V]; default zero. Needs an actuator on every
    /// joint.
    #[arg(long, allow_hyphen_values = true, conflicts_with = "states")]
    pub v: Option<String>,
    /// A JSON file `[{"q": [..], "qd": [..], "qdd": [..], "tau": [..], "v": [..]}, …]` (rad,
    /// rad/s, rad/s², N·m, V; only q required; `--deg` applies to q, qd and qdd); prints a JSON
    /// array of results in the same order.
    #[arg(long)]
    pub states: Option<PathBuf>,
    /// Angles and speeds in degrees (input only; outputs stay SI).
    #[arg(long)]
    pub deg: bool,
    /// One JSON value on stdout.
    #[arg(long)]
    pub json: bool,
}

/// One state of a `--states` file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StateIn {
    q: Vec<f64>,
    #[serde(default)]
    qd: Option<Vec<f64>>,
    #[serde(default)]
    qdd: Option<Vec<f64>>,
    #[serde(default)]
    tau: Option<Vec<f64>>,
    #[serde(default)]
    v: Option<Vec<f64>>,
}

/// One state, in SI.
struct State {
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Option<Vec<f64>>,
    tau: Vec<f64>,
    v: Option<Vec<f64>>,
}

/// The terms at one state (SI).
#[derive(Debug, Serialize)]
#[allow(non_snake_case)]
struct Terms {
    H: Vec<Vec<f64>>,
    C: Vec<Vec<f64>>,
    Cqd: Vec<f64>,
    g: Vec<f64>,
    /// RNEA τ = H·θ̈ + C·θ̇ + g, when θ̈ is given.
    #[serde(skip_serializing_if = "Option::is_none")]
    tau: Option<Vec<f64>>,
    /// Rigid forward dynamics under the applied torque.
    qdd_rigid: Vec<f64>,
    /// The actuated θ̈ (eq. 2), when every joint has an actuator.
    #[serde(skip_serializing_if = "Option::is_none")]
    qdd: Option<Vec<f64>>,
    /// The commanded voltages [V], when every joint has an actuator.
    #[serde(skip_serializing_if = "Option::is_none")]
    v: Option<Vec<f64>>,
    /// The voltages the amplifiers output: the commanded ones clamped to ±voltage_limit [V].
    #[serde(skip_serializing_if = "Option::is_none")]
    v_applied: Option<Vec<f64>>,
    /// Why `qdd` is left out.
    #[serde(skip_serializing_if = "Option::is_none")]
    note: Option<String>,
}

/// Budget of the ∂H/∂θ the Christoffel form of C needs: n³ values of 8 bytes, allocated before
/// anything is computed. 256 MiB allows 322 joints; a larger robot is refused with the figures.
const DH_BUDGET_BYTES: usize = 256 << 20;

/// Refuses a robot whose n³ ∂H/∂θ would exceed [`DH_BUDGET_BYTES`].
fn check_budget(n: usize) -> Result<()> {
    let bytes = n
        .checked_pow(3)
        .and_then(|c| c.checked_mul(std::mem::size_of::<f64>()));
    if bytes.is_none_or(|b| b > DH_BUDGET_BYTES) {
        let max = (1..)
            .take_while(|k: &usize| k.pow(3) * 8 <= DH_BUDGET_BYTES)
            .last()
            .unwrap_or(0);
        bail!(
            "the robot has {n} joints: C(θ, θ̇) needs ∂H/∂θ, {n}³ values ({:.3e} bytes), over the budget of {DH_BUDGET_BYTES} bytes (at most {max} joints)",
            (n as f64).powi(3) * 8.0
        );
    }
    Ok(())
}

/// Refuses a result that is not finite, naming the quantity and the entry.
fn finite(what: &str, v: &[f64], cols: usize) -> Result<()> {
    if let Some(k) = v.iter().position(|x| !x.is_finite()) {
        let at = if cols > 1 {
            format!("[{}][{}]", k / cols + 1, k % cols + 1)
        } else {
            format!("[{}]", k + 1)
        };
        bail!(
            "{what}{at} = {} is not finite at this state (inputs too large for f64)",
            v[k]
        );
    }
    Ok(())
}

fn rows(m: &nalgebra::DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| m.row(i).iter().copied().collect())
        .collect()
}

fn check(what: &str, v: &[f64], n: usize) -> Result<()> {
    if v.len() != n {
        bail!(
            "{what}: expected {n} values (one per joint), got {}",
            v.len()
        );
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        bail!("{what}: value {} of joint {} is not finite", v[i], i + 1);
    }
    Ok(())
}

fn terms(model: &Model, data: &mut Data, s: &State) -> Result<Terms> {
    let (q, qd) = (&s.q[..], &s.qd[..]);
    let n = model.dof();
    let hm = crba(model, data, q);
    finite("H", hm.transpose().as_slice(), n)?;
    let h = rows(hm);
    let cm = coriolis_matrix(model, data, q, qd);
    finite("C", cm.transpose().as_slice(), n)?;
    let c = rows(cm);
    let cqd = coriolis_torque(model, data, q, qd).as_slice().to_vec();
    finite("C·qd", &cqd, 1)?;
    let g = gravity(model, data, q).as_slice().to_vec();
    finite("g", &g, 1)?;
    let tau = s
        .qdd
        .as_ref()
        .map(|qdd| rnea(model, data, q, qd, qdd).as_slice().to_vec());
    if let Some(t) = &tau {
        finite("tau", t, 1)?;
    }
    let qdd_rigid = forward_dynamics(model, data, q, qd, &s.tau)?
        .as_slice()
        .to_vec();
    finite("qdd_rigid", &qdd_rigid, 1)?;
    let (qdd, v, v_applied, note) = match model.check_actuated() {
        Ok(()) => {
            let zero = vec![0.0; n];
            let v = s.v.as_deref().unwrap_or(&zero);
            // The amplifier saturation the simulation applies (derivative::applied_voltage
            // without faults): θ̈ is the arm's response to what the motors actually get.
            let lim = model.voltage_limit();
            let v_applied: Vec<f64> = v
                .iter()
                .zip(lim.iter())
                .map(|(x, l)| x.clamp(-l, *l))
                .collect();
            let qdd = actuated_forward_dynamics(model, data, q, qd, &v_applied, true)?
                .as_slice()
                .to_vec();
            finite("qdd", &qdd, 1)?;
            (Some(qdd), Some(v.to_vec()), Some(v_applied), None)
        }
        Err(e) if s.v.is_some() => return Err(e).context("--v"),
        Err(e) => (
            None,
            None,
            None,
            Some(format!("qdd (eq. 2, actuated) left out: {e}")),
        ),
    };
    Ok(Terms {
        H: h,
        C: c,
        Cqd: cqd,
        g,
        tau,
        qdd_rigid,
        qdd,
        v,
        v_applied,
        note,
    })
}

/// Checks every vector of a state; `prefix` is `"--"` for the command line, `""` for a file.
fn check_state(s: &State, n: usize, prefix: &str) -> Result<()> {
    check(&format!("{prefix}q"), &s.q, n)?;
    check(&format!("{prefix}qd"), &s.qd, n)?;
    if let Some(qdd) = &s.qdd {
        check(&format!("{prefix}qdd"), qdd, n)?;
    }
    check(&format!("{prefix}tau"), &s.tau, n)?;
    if let Some(v) = &s.v {
        check(&format!("{prefix}v"), v, n)?;
    }
    Ok(())
}

fn to_rad(mut v: Vec<f64>, deg: bool) -> Vec<f64> {
    if deg {
        v.iter_mut().for_each(|a| *a = a.to_radians());
    }
    v
}

fn print_human(t: &Terms, label: &str) {
    let fmt = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:11.5}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    outln!("{label}");
    outln!("  H [kg·m²]:");
    for r in &t.H {
        outln!("    {}", fmt(r));
    }
    outln!("  C [N·m·s/rad]:");
    for r in &t.C {
        outln!("    {}", fmt(r));
    }
    outln!("  C·qd [N·m]:   {}", fmt(&t.Cqd));
    outln!("  g [N·m]:      {}", fmt(&t.g));
    if let Some(tau) = &t.tau {
        outln!("  tau [N·m]:    {}", fmt(tau));
    }
    outln!("  qdd rigid [rad/s²]: {}", fmt(&t.qdd_rigid));
    if let (Some(v), Some(va)) = (&t.v, &t.v_applied) {
        outln!("  v [V]:        {} (commanded)", fmt(v));
        let saturated: Vec<String> = (0..v.len())
            .filter(|&i| va[i] != v[i])
            .map(|i| (i + 1).to_string())
            .collect();
        if saturated.is_empty() {
            outln!("  v [V]:        {} (applied)", fmt(va));
        } else {
            outln!(
                "  v [V]:        {} (applied: saturated on joint(s) {})",
                fmt(va),
                saturated.join(", ")
            );
        }
    }
    match (&t.qdd, &t.note) {
        (Some(qdd), _) => outln!("  qdd [rad/s²]: {}", fmt(qdd)),
        (None, Some(note)) => outln!("  {note}"),
        (None, None) => {}
    }
}

fn dynamics(a: DynArgs) -> Result<()> {
    let robot = cli_util::load_robot_in(&a.robot, &a.chain)?;
    let model = Model::new(&robot).with_context(|| format!("robot {}", a.robot.display()))?;
    let n = model.dof();
    check_budget(n)?;
    let mut data = Data::new(&model);
    if let Some(path) = &a.states {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let states: Vec<StateIn> = serde_json::from_str(&text).with_context(|| {
            format!(
                "{}: expected [{{\"q\": [..], \"qd\": [..], \"qdd\": [..], \"tau\": [..], \"v\": [..]}}, …]",
                path.display()
            )
        })?;
        let mut out = Vec::with_capacity(states.len());
        for (k, s) in states.into_iter().enumerate() {
            let ctx = || format!("{} state {}", path.display(), k + 1);
            let st = State {
                q: to_rad(s.q, a.deg),
                qd: to_rad(s.qd.unwrap_or_else(|| vec![0.0; n]), a.deg),
                qdd: s.qdd.map(|v| to_rad(v, a.deg)),
                tau: s.tau.unwrap_or_else(|| vec![0.0; n]),
                v: s.v,
            };
            check_state(&st, n, "").with_context(ctx)?;
            out.push(terms(&model, &mut data, &st).with_context(ctx)?);
        }
        if a.json {
            cli_util::print_json(&out)?;
        } else {
            for (k, t) in out.iter().enumerate() {
                print_human(t, &format!("state {}", k + 1));
            }
        }
        return Ok(());
    }
    let Some(q) = &a.q else {
        bail!("give the state with --q (and --qd, --v), or a file with --states");
    };
    let q = cli_util::parse_angles(q, "--q", a.deg)?;
    let qd = match &a.qd {
        Some(s) => cli_util::parse_angles(s, "--qd", a.deg)?,
        None => vec![0.0; n],
    };
    let st = State {
        q,
        qd,
        qdd: a
            .qdd
            .as_deref()
            .map(|s| cli_util::parse_angles(s, "--qdd", a.deg))
            .transpose()?,
        tau: match &a.tau {
            Some(s) => cli_util::parse_list(s, "--tau")?,
            None => vec![0.0; n],
        },
        v: a.v
            .as_deref()
            .map(|s| cli_util::parse_list(s, "--v"))
            .transpose()?,
    };
    check_state(&st, n, "--")?;
    let (q, qd, v) = (&st.q, &st.qd, st.v.clone().unwrap_or_else(|| vec![0.0; n]));
    let t = terms(&model, &mut data, &st)?;
    if a.json {
        cli_util::print_json(&t)
    } else {
        print_human(
            &t,
            &format!(
                "{} at q = {q:?} rad, qd = {qd:?} rad/s, v = {v:?} V",
                model.name()
            ),
        );
        Ok(())
    }
}

/// Runs one subcommand.
pub fn run(cmd: Cmd) -> Result<()> {
    match cmd {
        Cmd::Dynamics(a) => dynamics(a),
    }
}
