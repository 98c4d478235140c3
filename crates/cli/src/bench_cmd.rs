//! `cargo xtask bench --robot FILE [--json]`: what the user's arm costs per call.
//!
//! Medians of the per-call time of the dynamics hot paths on seeded states within the robot's
//! limits, so that a user can see, for their own arm, what the criterion benches show for the
//! paper's: ẋ = f(x, v) of the actuated model (eqs. 1–3), rigid forward dynamics
//! (CRBA + RNEA + Cholesky), RNEA and CRBA (Featherstone 2008, chs. 5–6), and, where every joint
//! has an actuator, one 1 ms closed-loop tick (simulated arm + controller + observer) and one
//! 1 ms monitored tick as a detection campaign runs it (the same plus quantised encoders and the
//! fault monitor: fault-torque observer, decisions, isolation). Both loops start at rest at the
//! campaign's default operating point (the middle of the limits) and stay there, where a
//! campaign run spends most of its ticks, with every joint in the stick–slip band.
//!
//! Method: 64 seeded states (θ uniform within the limits, clipped to ±π for continuous joints;
//! 0.05 ≤ |θ̇| ≤ 1 rad/s, so that no joint sits in the stick–slip band; voltages within ±80 % of
//! the amplifier range), cycled through. After a warm-up, the batch size is set so that a batch
//! lasts about 2 ms, and the figure is the median over 31 batches of the batch time divided by
//! its calls. This is a wall-clock measurement: on a loaded machine it reports the load. The
//! criterion benches (`cargo bench -p ftarm-dynamics`) stay the reference for the paper's arm.

use crate::cli_util;
use anyhow::{Context, Result};
use ftarm_control::{Arm, ClosedLoop, Design, DesignOptions, LoopOptions, design, operating_point};
use ftarm_dynamics::{
    Data, DynamicsOptions, FaultEffects, Model, aba, crba, forward_dynamics, rnea, state_derivative,
};
use ftarm_fdi::{MonitorOptions, MonitoredLoop, NoiseOptions, stats};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// Subcommands of this module.
#[derive(clap::Subcommand)]
pub enum Cmd {
    /// Per-call medians of the dynamics hot paths (and of a closed-loop tick) for a robot.
    Bench(BenchArgs),
}

/// Arguments of `bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Robot file (.json) or URDF (.urdf).
    #[arg(long, default_value = ftarm_report::paper::ROBOT)]
    pub robot: PathBuf,
    /// The chain in a URDF tree.
    #[command(flatten)]
    pub chain: cli_util::ChainArgs,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Seeded states cycled through.
const STATES: usize = 64;
/// Batches whose median is reported.
const BATCHES: usize = 31;
/// Target duration of one batch.
const BATCH_TIME: Duration = Duration::from_millis(2);
/// Warm-up before the batch size is chosen.
const WARM_UP: Duration = Duration::from_millis(100);

/// The report: medians [ns per call]; a quantity that does not apply to the robot is absent,
/// with the reason in `notes`.
#[derive(Serialize)]
struct Report {
    robot: String,
    dof: usize,
    /// `fixed-5`, `fixed-6`, `fixed-7` (the fixed-size instance) or `general` (`Dyn`).
    path: &'static str,
    /// The forward dynamics `state_derivative` runs: `aba` or `crba` (by size,
    /// `ftarm_dynamics::ABA_MIN_DOF`).
    forward_algorithm: &'static str,
    /// Which Rust profile built this binary (`release`, or `debug` for an unoptimised build).
    profile: &'static str,
    states: usize,
    batches: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    state_derivative_ns: Option<f64>,
    forward_dynamics_ns: f64,
    /// The rigid articulated-body algorithm (`ftarm_dynamics::aba`), Pinocchio's `aba`.
    aba_ns: f64,
    rnea_ns: f64,
    crba_ns: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    closed_loop_tick_ns: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    monitored_tick_ns: Option<f64>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    notes: Vec<String>,
}

/// Runs one subcommand.
pub fn run(cmd: Cmd) -> Result<()> {
    match cmd {
        Cmd::Bench(a) => bench(&a),
    }
}

/// Median time per call [ns] of `f(i)`, i cycling over the states (see the module doc).
fn median_ns(mut f: impl FnMut(usize)) -> f64 {
    let mut i = 0usize;
    let mut call = |f: &mut dyn FnMut(usize)| {
        f(i % STATES);
        i = i.wrapping_add(1);
    };
    let start = Instant::now();
    let mut warm = 0u64;
    while start.elapsed() < WARM_UP {
        call(&mut f);
        warm += 1;
    }
    let per_call = WARM_UP.as_secs_f64() / warm.max(1) as f64;
    let batch = ((BATCH_TIME.as_secs_f64() / per_call) as u64).clamp(1, 10_000_000);
    let times: Vec<f64> = (0..BATCHES)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..batch {
                call(&mut f);
            }
            t.elapsed().as_secs_f64() * 1e9 / batch as f64
        })
        .collect();
    // The one median of the workspace (fdi's quantile); BATCHES > 0, so there is one.
    stats::quantile(&times, 0.5).unwrap_or(f64::NAN)
}

/// Seeded states within the limits: (θ, θ̇, v, τ).
type State = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>);

fn states(model: &Model) -> Vec<State> {
    let n = model.dof();
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    let pi = std::f64::consts::PI;
    (0..STATES)
        .map(|_| {
            let q = model
                .limits()
                .iter()
                .map(|l| {
                    let (lo, hi) = (l.min.max(-pi), l.max.min(pi));
                    if hi > lo {
                        rng.random_range(lo..hi)
                    } else {
                        lo
                    }
                })
                .collect();
            let qd = (0..n)
                .map(|_| {
                    let s: f64 = rng.random_range(0.05..1.0);
                    if rng.random_bool(0.5) { s } else { -s }
                })
                .collect();
            let v = (0..n)
                .map(|j| {
                    let lim = model.voltage_limit()[j];
                    rng.random_range(-0.8 * lim..=0.8 * lim)
                })
                .collect();
            let tau = (0..n).map(|_| rng.random_range(-5.0..5.0)).collect();
            (q, qd, v, tau)
        })
        .collect()
}

/// The medians of the rigid-body recursions (and of the actuated state derivative, when every
/// joint has an actuator) [ns].
struct Medians {
    state_derivative_ns: Option<f64>,
    forward_dynamics_ns: f64,
    aba_ns: f64,
    rnea_ns: f64,
    crba_ns: f64,
}

fn bench(a: &BenchArgs) -> Result<()> {
    let robot = cli_util::load_robot_in(&a.robot, &a.chain)?;
    let name = robot.name().to_string();
    let arm = Arm::new(robot).with_context(|| format!("robot {}", a.robot.display()))?;
    let model = arm.model().clone();
    let actuated = model.check_actuated();
    let st = states(&model);
    let mut notes = Vec::new();
    check_states(&model, &st, actuated.is_ok())?;
    if let Err(e) = &actuated {
        notes.push(format!(
            "state_derivative and the loop ticks need an actuator on every joint: {e}"
        ));
    }
    let m = time_recursions(&model, &st, actuated.is_ok());
    let (closed_loop_tick_ns, monitored_tick_ns) = if actuated.is_ok() {
        (
            time_loop("closed_loop_tick", closed_loop(&arm), &mut notes, |cl| {
                cl.tick().map(|_| ()).map_err(|e| e.to_string())
            }),
            time_loop("monitored_tick", monitored_loop(&arm), &mut notes, |ml| {
                ml.tick().map(|_| ()).map_err(|e| e.to_string())
            }),
        )
    } else {
        (None, None)
    };
    let report = Report {
        robot: name,
        dof: model.dof(),
        path: model.instance_name(),
        forward_algorithm: model.forward_algorithm_name(),
        profile: if cfg!(debug_assertions) {
            "debug"
        } else {
            "release"
        },
        states: STATES,
        batches: BATCHES,
        state_derivative_ns: m.state_derivative_ns,
        forward_dynamics_ns: m.forward_dynamics_ns,
        aba_ns: m.aba_ns,
        rnea_ns: m.rnea_ns,
        crba_ns: m.crba_ns,
        closed_loop_tick_ns,
        monitored_tick_ns,
        notes,
    };
    if a.json {
        return cli_util::print_json(&report);
    }
    print_report(&report);
    Ok(())
}

/// Every state is checked once before timing, so that a failure is an error, not a figure.
fn check_states(model: &Model, st: &[State], actuated: bool) -> Result<()> {
    let n = model.dof();
    let mut data = Data::new(model);
    let opts = DynamicsOptions::default();
    let effects = FaultEffects::nominal(n);
    let mut xd = vec![0.0; 2 * n];
    for (k, (q, qd, v, tau)) in st.iter().enumerate() {
        if actuated {
            let x = [&q[..], &qd[..]].concat();
            state_derivative(model, &mut data, &opts, &x, v, &effects, &mut xd)
                .with_context(|| format!("state_derivative on seeded state {k}"))?;
        }
        forward_dynamics(model, &mut data, q, qd, tau)
            .with_context(|| format!("forward dynamics on seeded state {k}"))?;
        aba(model, &mut data, q, qd, tau).with_context(|| format!("aba on seeded state {k}"))?;
    }
    Ok(())
}

/// The median call of each recursion over the seeded states.
fn time_recursions(model: &Model, st: &[State], actuated: bool) -> Medians {
    let n = model.dof();
    let mut data = Data::new(model);
    let opts = DynamicsOptions::default();
    let effects = FaultEffects::nominal(n);
    let mut x = vec![0.0; 2 * n];
    let mut xd = vec![0.0; 2 * n];
    let xs: Vec<Vec<f64>> = st
        .iter()
        .map(|(q, qd, _, _)| [&q[..], &qd[..]].concat())
        .collect();
    let state_derivative_ns = actuated.then(|| {
        median_ns(|k| {
            x.copy_from_slice(&xs[k]);
            state_derivative(
                model,
                &mut data,
                &opts,
                black_box(&x),
                black_box(&st[k].2),
                &effects,
                &mut xd,
            )
            .ok();
            black_box(xd[n]);
        })
    });
    let forward_dynamics_ns = median_ns(|k| {
        let (q, qd, _, tau) = &st[k];
        black_box(forward_dynamics(model, &mut data, black_box(q), black_box(qd), tau).is_ok());
    });
    let aba_ns = median_ns(|k| {
        let (q, qd, _, tau) = &st[k];
        black_box(aba(model, &mut data, black_box(q), black_box(qd), tau).is_ok());
    });
    let rnea_ns = median_ns(|k| {
        let (q, qd, v, _) = &st[k];
        // The voltages stand in for accelerations [rad/s²] of the same size.
        black_box(rnea(model, &mut data, black_box(q), black_box(qd), black_box(v))[0]);
    });
    let crba_ns = median_ns(|k| {
        black_box(crba(model, &mut data, black_box(&st[k].0))[(0, 0)]);
    });
    Medians {
        state_derivative_ns,
        forward_dynamics_ns,
        aba_ns,
        rnea_ns,
        crba_ns,
    }
}

/// The report as a table for the terminal.
fn print_report(report: &Report) {
    outln!(
        "{} ({} joints, {} path, {} forward dynamics, {} build): medians per call over {} \
         batches of {} seeded states",
        report.robot,
        report.dof,
        report.path,
        report.forward_algorithm,
        report.profile,
        BATCHES,
        STATES
    );
    let row = |what: &str, ns: Option<f64>| match ns {
        Some(t) => outln!("  {what:<42} {t:>10.0} ns"),
        None => outln!("  {what:<42} {:>10}", "-"),
    };
    row(
        "state_derivative (actuated model, eqs. 1-3)",
        report.state_derivative_ns,
    );
    row(
        "forward dynamics (rigid, CRBA + LDLT)",
        Some(report.forward_dynamics_ns),
    );
    row("aba (rigid, articulated body)", Some(report.aba_ns));
    row("rnea", Some(report.rnea_ns));
    row("crba", Some(report.crba_ns));
    row(
        "closed-loop tick (arm + controller + observer)",
        report.closed_loop_tick_ns,
    );
    row(
        "monitored tick (the same + monitor, as campaigns)",
        report.monitored_tick_ns,
    );
    for note in &report.notes {
        outln!("  note: {note}");
    }
}

/// The median tick of a loop built by `make` (`None`, with the reason in `notes`, when it
/// cannot be built or fails while timed).
fn time_loop<L>(
    what: &str,
    make: Result<L>,
    notes: &mut Vec<String>,
    mut tick: impl FnMut(&mut L) -> std::result::Result<(), String>,
) -> Option<f64> {
    let mut l = match make {
        Ok(l) => l,
        Err(e) => {
            notes.push(format!("{what}: no loop for this arm ({e:#})"));
            return None;
        }
    };
    let mut failed = None;
    let t = median_ns(|_| {
        if let Err(e) = tick(&mut l) {
            failed.get_or_insert(e);
        }
    });
    match failed {
        None => Some(t),
        Some(e) => {
            notes.push(format!("{what}: the loop failed while timed ({e})"));
            None
        }
    }
}

/// The design both loops run: the arm's default (its own servo poles, or poles derived from
/// its linear model) at the campaign's default operating point
/// ([`ftarm_fdi::campaign_sim::default_operating_point`]). The tick's cost does not depend on
/// the pole values (the same matrix products), only on n and on the friction regime.
fn default_design(arm: &Arm) -> Result<Design> {
    let q_e = ftarm_fdi::campaign_sim::default_operating_point(arm);
    let op = operating_point::from_joints(arm, &q_e).context("operating point")?;
    design(arm, &op, &DesignOptions::default()).context("design")
}

/// The closed loop (arm + controller + observer), from rest at the operating point.
fn closed_loop(arm: &Arm) -> Result<ClosedLoop> {
    let d = default_design(arm)?;
    let q_e = d.op.q_e.clone();
    ClosedLoop::new(
        d,
        arm.model().clone(),
        q_e.as_slice(),
        &LoopOptions::default(),
    )
    .context("closed loop")
}

/// The monitored loop as a campaign builds it: quantised encoders and the monitor's defaults
/// for the model, from rest at the operating point.
fn monitored_loop(arm: &Arm) -> Result<MonitoredLoop> {
    let d = default_design(arm)?;
    let q_e = d.op.q_e.clone();
    let noise = NoiseOptions::default();
    let monitor = MonitorOptions::for_model(arm.model(), &noise).context("monitor")?;
    let opts = ftarm_fdi::LoopOptions {
        noise,
        ..Default::default()
    };
    MonitoredLoop::new(d, arm.model().clone(), q_e.as_slice(), &opts, &monitor)
        .context("monitored loop")
}
