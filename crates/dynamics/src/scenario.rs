//! The free-fall analysis of any arm (§3.2 and Fig. 3 are the paper's case): every amplifier
//! input at 0 V from an initial posture, the nominal arm against the arm whose Coulomb
//! coefficient on one joint is scaled, for each friction treatment asked for. The xtask writes
//! the files and plots; the paper's numbers (θ0 = 0, joint 2, × 100, 5 s) are its scenario file
//! `fixtures/scenarios/free-fall.json`, not defaults here.
//!
//! A case near the stick limit depends on the friction treatment: on the paper's arm at θ0 = 0
//! the gravity torque on joint 2 (≈ 29 N·m) barely exceeds the faulty friction level
//! (100·N·Fs = 24 N·m), which is why both the smooth and the stick–slip models are reported by
//! default. The joint limits are ignored unless mechanical stops are switched on (paper-notes
//! #8: hanging down lies outside the paper's joint-2 range −15°…80°).
//!
//! ```
//! use ftarm_dynamics::Model;
//! use ftarm_dynamics::scenario::{FreeFallOptions, free_fall};
//! use ftarm_kinematics::Robot;
//! use std::sync::Arc;
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/sirts.json");
//! let model = Arc::new(Model::new(&Robot::from_file(path).unwrap()).unwrap());
//! // Joint 2 (index 1) with its Coulomb friction × 100, 0.2 s from the zero posture.
//! let mut options = FreeFallOptions::new(vec![0.0; 5], 1, 100.0, 0.2);
//! options.treatments = vec![ftarm_dynamics::CoulombFriction::StickSlip];
//! let report = free_fall(&model, &options).unwrap();
//! assert_eq!(report.faulty_joint, 2);
//! assert_eq!(report.cases.len(), 2); // nominal, faulty
//! ```

use crate::error::Result;
use crate::fault::{Fault, FaultKind, FaultSet};
use crate::friction::{CoulombFriction, StopOptions};
use crate::integrate::Integrator;
use crate::model::{Data, Model};
use crate::sim::{SimOptions, SimulatedArm, TimeSeries, simulate};
use crate::{gravity, kinetic_energy};
use serde::Serialize;
use std::sync::Arc;

/// Options of the free-fall analysis. [`FreeFallOptions::new`] takes what is the caller's case
/// (posture, faulty joint, factor, duration); the rest has arm-neutral defaults.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FreeFallOptions {
    /// Duration [s].
    pub duration: f64,
    /// Output sample period [s]. Default 0.01.
    pub output_dt: f64,
    /// Initial posture [rad], one angle per joint.
    pub q0: Vec<f64>,
    /// The faulty joint (0-based).
    pub faulty_joint: usize,
    /// Coulomb factor of the fault.
    pub coulomb_factor: f64,
    /// The friction treatments to report. Default: smooth (σ = 0.01 rad/s) and stick–slip.
    pub treatments: Vec<CoulombFriction>,
    /// Mechanical stops at the joint limits. Default none (paper-notes #8).
    pub stops: Option<StopOptions>,
    /// Integrator. Default RK4 with 0.5 ms substeps.
    pub integrator: Integrator,
}

impl FreeFallOptions {
    /// The free fall from `q0` [rad] for `duration` [s], with the Coulomb coefficient of
    /// `faulty_joint` (0-based) scaled by `coulomb_factor` in the faulty case; output every
    /// 0.01 s, smooth and stick–slip friction, no stops, RK4 at 0.5 ms.
    pub fn new(q0: Vec<f64>, faulty_joint: usize, coulomb_factor: f64, duration: f64) -> Self {
        Self {
            duration,
            output_dt: 0.01,
            q0,
            faulty_joint,
            coulomb_factor,
            treatments: vec![CoulombFriction::smooth(), CoulombFriction::StickSlip],
            stops: None,
            integrator: Integrator::default(),
        }
    }
}

/// One simulated case of the free fall.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FreeFallCase {
    /// `nominal` or `coulomb_x100_joint2` (etc.).
    pub label: String,
    /// Whether the Coulomb fault is on.
    pub faulty: bool,
    /// The Coulomb treatment.
    pub friction: CoulombFriction,
    /// Posture at the end [rad].
    pub final_q_rad: Vec<f64>,
    /// Posture at the end [deg].
    pub final_q_deg: Vec<f64>,
    /// Speeds at the end [rad/s].
    pub final_qd: Vec<f64>,
    /// Kinetic energy at the end [J].
    pub final_kinetic_energy: f64,
    /// The recorded time series.
    pub series: TimeSeries,
}

/// The free-fall report (serialisable).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FreeFallReport {
    /// The robot's name.
    pub robot: String,
    /// Duration [s].
    pub duration: f64,
    /// Initial posture [rad].
    pub q0: Vec<f64>,
    /// The faulty joint (1-based, as in the paper).
    pub faulty_joint: usize,
    /// Coulomb factor of the fault.
    pub coulomb_factor: f64,
    /// Gravity torque on the faulty joint at θ0 [N·m].
    pub gravity_torque_at_start: f64,
    /// Nominal Coulomb level N·Fs of the faulty joint [N·m].
    pub nominal_coulomb_level: f64,
    /// Faulty Coulomb level factor·N·Fs [N·m].
    pub faulty_coulomb_level: f64,
    /// Whether the joint limits act (mechanical stops on).
    pub stops: bool,
    /// Cases: for each treatment, nominal then faulty.
    pub cases: Vec<FreeFallCase>,
}

impl FreeFallReport {
    /// The case with this treatment name (`smooth`, `stick_slip`, …) and fault flag.
    pub fn case(&self, friction: &str, faulty: bool) -> Option<&FreeFallCase> {
        self.cases
            .iter()
            .find(|c| c.friction.name() == friction && c.faulty == faulty)
    }
}

/// Runs the free-fall analysis (§3.2 for the paper's arm): all inputs 0 V, nominal vs Coulomb
/// × factor on one joint, for each friction treatment.
pub fn free_fall(model: &Arc<Model>, options: &FreeFallOptions) -> Result<FreeFallReport> {
    let n = model.dof();
    let q0 = options.q0.clone();
    let fault = Fault::new(
        FaultKind::CoulombScale {
            joint: options.faulty_joint,
            factor: options.coulomb_factor,
        },
        0.0,
    );
    fault.validate(n)?;
    let mut data = Data::new(model);
    crate::error::check_vec("q0", &q0, n)?;
    let g0 = gravity(model, &mut data, &q0)[options.faulty_joint];
    let level = model.coulomb_joint()[options.faulty_joint];
    let mut cases = Vec::new();
    for &friction in &options.treatments {
        for faulty in [false, true] {
            let faults = if faulty {
                FaultSet::new().with(fault)
            } else {
                FaultSet::new()
            };
            let mut sim = SimOptions {
                integrator: options.integrator,
                ..Default::default()
            };
            sim.dynamics.coulomb = friction;
            sim.dynamics.stops = options.stops;
            let mut arm = SimulatedArm::new(model.clone(), &q0, &vec![0.0; n], faults, sim)?;
            let series = simulate(&mut arm, options.duration, options.output_dt, |_, _| {
                vec![0.0; n]
            })?;
            let q = arm.q().to_vec();
            cases.push(FreeFallCase {
                label: if faulty {
                    format!(
                        "coulomb_x{}_joint{}",
                        options.coulomb_factor,
                        options.faulty_joint + 1
                    )
                } else {
                    "nominal".into()
                },
                faulty,
                friction,
                final_q_deg: q.iter().map(|a| a.to_degrees()).collect(),
                final_kinetic_energy: kinetic_energy(model, &mut data, &q, arm.qd()),
                final_qd: arm.qd().to_vec(),
                final_q_rad: q,
                series,
            });
        }
    }
    Ok(FreeFallReport {
        robot: model.name().to_owned(),
        duration: options.duration,
        q0,
        faulty_joint: options.faulty_joint + 1,
        coulomb_factor: options.coulomb_factor,
        gravity_torque_at_start: g0,
        nominal_coulomb_level: level,
        faulty_coulomb_level: level * options.coulomb_factor,
        stops: options.stops.is_some(),
        cases,
    })
}
