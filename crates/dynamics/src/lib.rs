//! ftarm-dynamics: the dynamic model of a revolute serial arm driven by DC motors through gears
//! (§3 of Noureddine, Larroque & Rotella 2009), fault injection, and simulation.
//!
//! # The model
//! - Rigid body: [`rnea`] (inverse dynamics, Khalil–Dombre / Featherstone 2008 ch. 5),
//!   [`crba`] (H(θ), Featherstone ch. 6), [`coriolis_matrix`] (C(θ, θ̇) in Christoffel form from
//!   the analytic ∂H/∂θ, so Ḣ − 2C is skew), [`gravity`] (g(θ)), [`nonlinear_effects`]
//!   (C·θ̇ + g), [`forward_dynamics`] (CRBA + LDLᵀ) and [`aba`] (Featherstone's
//!   articulated-body algorithm, O(n); [`state_derivative`] runs it from [`ABA_MIN_DOF`] joints,
//!   [`ForwardAlgorithm`]). A fixed-size fast path ([`FixedModel`], `SVector<f64,
//!   5>`) is used automatically for 5-joint arms about z.
//! - Actuated arm, eq. 1 with the Coulomb term (paper-notes #2), joint side:
//!   N·Kc·K·v = (Ia·N² + H)·θ̈ + (N²·Fv + C)·θ̇ + N·Fs·sgn(θ̇) + g — see [`actuated`]:
//!   [`mass_matrix_actuated`], [`Model::viscous_joint`], [`Model::coulomb_joint`],
//!   [`Model::input_gain`], [`voltage_to_torque`], [`actuated_forward_dynamics`] (eq. 2),
//!   [`state_space`] (eq. 3's A, B, G; eq. 4's K_d·f_d and y = C·x + K_m·f_m).
//! - Coulomb treatments (smooth tanh, Karnopp stick–slip) and mechanical stops: [`friction`].
//! - Momentum form ([`momentum`]): p = M·θ̇, Cᵀ·θ̇ = ∂T/∂θ and g in one O(n) pass
//!   ([`momentum_terms`]), for ṗ = τ + Cᵀθ̇ − g (the momentum observer of ftarm-fdi).
//! - The torque-level arm ([`torque_model`]): joint-side friction (viscous, Coulomb, offset,
//!   Gaz et al.'s sigmoid) and armature, from the actuators, a URDF's `<dynamics>` or a
//!   torque-model file, with the drive gains of a current input ([`TorqueModel`]).
//! - Faults as values with onset and end times: [`fault`].
//! - The hot path ẋ = f(x, v): [`state_derivative`]`(model, data, options: &DynamicsOptions,
//!   x: &[f64] (θ then θ̇, 2n), v: &[f64] (commanded volts), effects: &FaultEffects, xdot: &mut
//!   [f64])` — no allocation; [`FaultEffects::nominal`] for no fault, [`FaultSet::effects_at`]
//!   to resolve scheduled faults at a time; [`state_derivative_vec`] returns a new vector (for
//!   finite differences).
//!
//! # Simulation: the stepping API
//! [`SimulatedArm`] is what a discrete controller drives:
//! - [`SimulatedArm::new`]`(model: Arc<Model>, q0, qd0, faults: FaultSet, options: SimOptions)`;
//! - [`SimulatedArm::advance`]`(&mut self, v_command: &[f64], dt)` integrates from t to t + dt
//!   holding the commanded voltage (zero-order hold), with amplifier saturation and the faults
//!   active in the interval (the step is split at every onset and end), substepping by RK4
//!   (default, substeps ≤ 0.5 ms) or adaptive Dormand–Prince 5(4) as [`SimOptions`] say;
//! - [`SimulatedArm::q`], [`SimulatedArm::qd`], [`SimulatedArm::t`] (true state),
//!   [`SimulatedArm::measured_q`] (encoders: θ + sensor faults, quantised to 2π/(counts·N) when
//!   [`SimOptions::quantize_encoders`]), [`SimulatedArm::applied_voltage`] (after saturation and
//!   faults), [`SimulatedArm::joint_torque`] (motor torque at the joint),
//!   [`SimulatedArm::locked_reaction`] (holding torque of locked joints);
//! - [`SimulatedArm::add_fault`] during a run (e.g. the accommodation engaging a brake).
//!
//! [`simulate`] records a [`TimeSeries`] (t, θ, θ̇, v, τ, active faults) at a chosen output
//! rate; [`integrate`] holds the fixed-step RK4 and adaptive Dormand–Prince integrators;
//! [`scenario::free_fall`] is the free-fall analysis of any arm with a friction fault on one
//! joint (§3.2, Fig. 3 for the paper's).
//!
//! ```
//! use ftarm_dynamics::{Data, Model, crba, gravity};
//! use ftarm_kinematics::Robot;
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/sirts.json");
//! let robot = Robot::from_file(path).unwrap();
//! let model = Model::new(&robot).unwrap();
//! let mut data = Data::new(&model);
//! let q = [0.0; 5];
//! // At θ = 0 the arm is stretched out horizontally: joint 2 carries the whole reach.
//! let g = gravity(&model, &mut data, &q).clone();
//! assert!(g[1] > 20.0 && g[0].abs() < 1e-12);
//! // H is symmetric positive definite.
//! let h = crba(&model, &mut data, &q);
//! assert!((h - h.transpose()).norm() < 1e-12 && h.clone().cholesky().is_some());
//! ```

#![allow(non_snake_case)]

pub mod aba;
pub mod actuated;
pub mod coriolis;
pub mod crba;
pub mod derivative;
pub mod energy;
pub mod error;
pub mod fault;
pub mod fixed;
pub mod forward;
pub mod friction;
pub mod gravity;
pub mod integrate;
pub mod kernel;
pub mod model;
pub mod momentum;
pub mod rnea;
pub mod scenario;
pub mod sim;
pub mod torque_model;

pub use aba::aba;
pub use actuated::{
    StateSpace, actuated_forward_dynamics, actuated_terms, coulomb_sign_torque,
    equilibrium_voltage, factor_mass_matrix, input_matrix, mass_matrix_actuated, output,
    output_matrix, solve_factored_mass_matrix, solve_mass_matrix, state_space, viscous_matrix,
    voltage_to_torque,
};
pub use coriolis::{coriolis_matrix, inertia_derivatives};
pub use crba::crba;
pub use derivative::{applied_voltage, state_derivative, state_derivative_vec};
pub use energy::{kinetic_energy, potential_energy, total_energy};
pub use error::{DynamicsError, Result};
pub use fault::{Fault, FaultEffects, FaultKind, FaultSet};
pub use fixed::{FixedData, FixedModel};
pub use forward::forward_dynamics;
pub use friction::{CoulombFriction, DynamicsOptions, StickSlipOptions, StopOptions};
pub use gravity::gravity;
pub use integrate::{DormandPrince, DormandPrinceOptions, Integrator, Rk4, StepStats};
pub use model::{ABA_MIN_DOF, Data, FIXED_SIZES, ForwardAlgorithm, Model};
pub use momentum::{MomentumTerms, momentum_terms};
pub use rnea::{coriolis_torque, nonlinear_effects, rnea, rnea_rows};
pub use sim::{RK4_STABILITY_LIMIT, Sample, SimOptions, SimulatedArm, TimeSeries, simulate};
pub use torque_model::{JointFriction, JointTorqueFile, TorqueModel, TorqueModelFile};
