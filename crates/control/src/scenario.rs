//! The operating-point move of any arm (§4.1–4.2; Fig. 5 is the paper's case): design at the
//! operating point θe of a target, drive the nonlinear arm from θ0 to θe with controller +
//! observer, and report the step-response figures.
//!
//! [`operating_point_scenario`] returns a serialisable [`ScenarioReport`] and the recorded
//! [`Series`]; writing files and plots is the caller's business (the xtask). The caller gives
//! the start and the target ([`ScenarioOptions::new`]): there is no default target. The paper's
//! (P = (0.30, 0.30·tan 60°, 0.80) m, pitch 10°, yaw 0°, from θ0 = 0) is its scenario file
//! `fixtures/scenarios/operating-point.json`.
//!
//! ```
//! use ftarm_control::{Arm, ScenarioOptions, Target, operating_point_scenario};
//! let arm = Arm::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/sirts.json"))
//!     .unwrap();
//! // From the zero posture towards θe = (60°, −4°, 45°, −31°, 0°), 0.3 s at 1 ms.
//! let q_e = [60.0, -4.0, 45.0, -31.0, 0.0].map(f64::to_radians).to_vec();
//! let mut opts = ScenarioOptions::new(vec![0.0; 5], Target::Joints(q_e));
//! opts.duration = 0.3;
//! let run = operating_point_scenario(&arm, &opts).unwrap();
//! assert_eq!(run.series.len(), 300);
//! assert!((run.report.q_e_deg[0] - 60.0).abs() < 1e-9);
//! //! ```

use crate::arm::Arm;
use crate::closed_loop::{ClosedLoop, Implementation, LoopOptions, Series};
use crate::design::{Design, DesignOptions, design};
use crate::error::{ControlError, Result};
use crate::operating_point::{self, OperatingPoint, Source};
use crate::poles::to_pairs;
use crate::step_response::{JointStep, StepOptions, step_figures};
use serde::Serialize;

/// Where the move goes.
#[derive(Debug, Clone, PartialEq)]
pub enum Target {
    /// Joint angles θe [rad].
    Joints(Vec<f64>),
    /// A Cartesian target through the closed-form IK: position [m], pitch and yaw [rad].
    Cartesian {
        /// Tool position [m].
        p: [f64; 3],
        /// Pitch θ234 [rad].
        pitch: f64,
        /// Yaw θ5 [rad].
        yaw: f64,
    },
    /// A tool pose through the numeric IK (any arm), from the initial posture
    /// ([`operating_point::from_pose`]).
    Pose(nalgebra::Isometry3<f64>),
}

impl Target {
    /// The operating point of this target on `arm`; a pose is solved by the numeric IK from
    /// `seed` [rad] (e.g. the initial posture).
    pub fn operating_point(&self, arm: &Arm, seed: &[f64]) -> Result<OperatingPoint> {
        match self {
            Target::Joints(q) => operating_point::from_joints(arm, q),
            Target::Cartesian { p, pitch, yaw } => {
                operating_point::from_cartesian(arm, *p, *pitch, *yaw)
            }
            Target::Pose(x) => operating_point::from_pose(arm, x, seed, &Default::default()),
        }
    }
}

/// Options of the scenario. [`ScenarioOptions::new`] takes the start and the target; the rest
/// has arm-neutral defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioOptions {
    /// Initial joint angles θ0 [rad], one per joint.
    pub q0: Vec<f64>,
    /// The target.
    pub target: Target,
    /// Simulated duration [s]. Default 2 s.
    pub duration: f64,
    /// Record every k-th tick. Default 1.
    pub record_every: usize,
    /// Controller and observer design. Default [`DesignOptions::default`] (the robot file's
    /// poles, or poles derived for the arm).
    pub design: DesignOptions,
    /// Implementation, simulated-arm options, faults.
    pub loop_options: LoopOptions,
    /// Step-response figure tunables.
    pub step: StepOptions,
}

impl ScenarioOptions {
    /// The move from `q0` [rad] to `target`: 2 s recorded at every tick, the default design,
    /// loop and step-figure options.
    pub fn new(q0: Vec<f64>, target: Target) -> Self {
        Self {
            q0,
            target,
            duration: 2.0,
            record_every: 1,
            design: DesignOptions::default(),
            loop_options: LoopOptions::default(),
            step: StepOptions::default(),
        }
    }
}

/// The design, summarised for a report (degrees only in the `_deg` fields).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DesignSummary {
    /// Controller placement method (`canonical` / `robust`).
    pub method: &'static str,
    /// Its variant (`second_order_block`, `knv0_yt`, …).
    pub variant: &'static str,
    /// Observer placement method and variant.
    pub observer_method: &'static str,
    /// Observer variant.
    pub observer_variant: &'static str,
    /// K = [K_p, K_v] (n×2n, row-major) [V/rad, V·s/rad].
    pub k: Vec<Vec<f64>>,
    /// K_i (n×n) [V/(rad·s)] with integral action.
    pub k_i: Option<Vec<Vec<f64>>>,
    /// L (2n×n, row-major), continuous observer.
    pub l: Vec<Vec<f64>>,
    /// Requested controller poles [re, im] [rad/s] (with integral action: the augmented list).
    pub controller_poles: Vec<[f64; 2]>,
    /// Achieved eig(A − B·K) (matched to the requested).
    pub achieved_controller_poles: Vec<[f64; 2]>,
    /// Requested observer poles [rad/s].
    pub observer_poles: Vec<[f64; 2]>,
    /// Achieved eig(A − L·C).
    pub achieved_observer_poles: Vec<[f64; 2]>,
    /// Achieved discrete observer poles eig(Φ − L_d·C).
    pub achieved_observer_poles_z: Vec<[f64; 2]>,
    /// Sampling period [s].
    pub dt: f64,
}

/// Converts a matrix to row-major nested vectors.
pub fn rows(m: &nalgebra::DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| m.row(i).iter().copied().collect())
        .collect()
}

impl DesignSummary {
    /// Summarises `d`.
    pub fn of(d: &Design) -> Self {
        Self {
            method: d.controller.method.name(),
            variant: d.controller.variant,
            observer_method: d.observer.method.name(),
            observer_variant: d.observer.variant,
            k: rows(&d.k()),
            k_i: d.k_i().map(|m| rows(&m)),
            l: rows(&d.observer.k),
            controller_poles: to_pairs(&d.controller.requested),
            achieved_controller_poles: d.controller.achieved.matched.clone(),
            observer_poles: to_pairs(&d.observer_poles),
            achieved_observer_poles: d.observer.achieved.matched.clone(),
            achieved_observer_poles_z: d.digital.observer_placement.achieved.matched.clone(),
            dt: d.digital.model.dt,
        }
    }
}

/// The scenario's summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScenarioReport {
    /// Initial angles [deg].
    pub q0_deg: Vec<f64>,
    /// Operating point θe [deg].
    pub q_e_deg: Vec<f64>,
    /// Holding voltages v_e [V].
    pub v_e: Vec<f64>,
    /// Where θe came from.
    pub source: Source,
    /// The design.
    pub design: DesignSummary,
    /// Digital or continuous, and the friction model of the simulated arm.
    pub implementation: Implementation,
    /// The simulated arm's Coulomb model (`stick_slip`, `sign`, …).
    pub coulomb_model: &'static str,
    /// Whether the encoders were quantised.
    pub quantized_encoders: bool,
    /// Simulated duration [s].
    pub duration_s: f64,
    /// Per-joint step-response figures.
    pub joints: Vec<JointStep>,
    /// The latest settling time (fixed band) over the joints [s]; `None` if one never settles.
    pub settling_time_abs_s: Option<f64>,
    /// The largest steady-state error over the joints [deg].
    pub max_steady_state_error_deg: f64,
    /// Coulomb friction's dead band per joint under plain state feedback through the observer
    /// ([`Design::coulomb_dead_band`]) [deg]: the largest rest offset static friction can hold.
    /// `None` with integral action (which removes the offset) or a singular model.
    pub coulomb_dead_band_deg: Option<Vec<f64>>,
    /// The joints (1-based) whose command exceeded the amplifier range.
    pub saturated_joints: Vec<usize>,
}

/// A run of the scenario: summary and time series.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioRun {
    /// The summary.
    pub report: ScenarioReport,
    /// The recorded ticks.
    pub series: Series,
    /// The full design.
    pub design: Design,
}

/// Runs the operating-point scenario on `arm` (see the module docs).
pub fn operating_point_scenario(arm: &Arm, opts: &ScenarioOptions) -> Result<ScenarioRun> {
    let n = arm.dof();
    let q0 = opts.q0.clone();
    if q0.len() != n {
        return Err(ControlError::Dimension {
            what: "q0".to_owned(),
            expected_rows: n,
            expected_cols: 1,
            rows: q0.len(),
            cols: 1,
        });
    }
    let op: OperatingPoint = opts.target.operating_point(arm, &q0)?;
    let d = design(arm, &op, &opts.design)?;
    let mut cl = ClosedLoop::new(d.clone(), arm.model().clone(), &q0, &opts.loop_options)?;
    let series = cl.run(opts.duration, opts.record_every)?;
    let joints = step_figures(
        &series,
        op.q_e.as_slice(),
        op.v_limit.as_slice(),
        &opts.step,
    );
    let dead_band = if d.integral.is_some() {
        None
    } else {
        d.coulomb_dead_band(arm.model().coulomb_joint().as_slice())
            .map(|b| b.iter().map(|v| v.to_degrees()).collect())
    };
    let settling = joints
        .iter()
        .map(|j| j.settling_time_abs_s)
        .try_fold(0.0_f64, |acc, t| t.map(|t| acc.max(t)));
    let report = ScenarioReport {
        q0_deg: q0.iter().map(|v| v.to_degrees()).collect(),
        q_e_deg: op.q_e.iter().map(|v| v.to_degrees()).collect(),
        v_e: op.v_e.as_slice().to_vec(),
        source: op.source.clone(),
        design: DesignSummary::of(&d),
        implementation: opts.loop_options.implementation,
        coulomb_model: opts.loop_options.sim.dynamics.coulomb.name(),
        quantized_encoders: opts.loop_options.sim.quantize_encoders,
        duration_s: opts.duration,
        settling_time_abs_s: settling,
        max_steady_state_error_deg: joints
            .iter()
            .map(|j| j.steady_state_error_deg)
            .fold(0.0, f64::max),
        coulomb_dead_band_deg: dead_band,
        saturated_joints: joints
            .iter()
            .filter(|j| j.time_saturated_s > 0.0)
            .map(|j| j.joint)
            .collect(),
        joints,
    };
    Ok(ScenarioRun {
        report,
        series,
        design: d,
    })
}
