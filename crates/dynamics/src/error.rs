//! The dynamics crate's error type.

use thiserror::Error;

/// Everything that can go wrong in this crate because of the data it was given.
///
/// Joints are numbered from 1 in messages (as in the paper and the robot files); the Rust APIs
/// index them from 0.
#[non_exhaustive]
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DynamicsError {
    /// The robot file gives no inertial parameters for a link.
    #[error("joint {joint}: the robot file gives no link inertial parameters")]
    MissingLink {
        /// The joint (1-based) whose link is missing.
        joint: usize,
    },
    /// An actuated quantity (eq. 1–3, the simulator) asked of a robot with a joint that has no
    /// actuator. Rigid-body dynamics (H, C, g, RNEA, rigid forward dynamics) need none.
    #[error(
        "joint {joint} ('{name}') has no actuator: the actuated model (eq. 1-3, simulation) needs motor and gear data on every joint (a robot file over the URDF can add them by joint name); rigid-body dynamics need none"
    )]
    MissingActuator {
        /// The first joint (1-based) without an actuator.
        joint: usize,
        /// Its name.
        name: String,
    },
    /// A vector of the wrong length (from a file, a command line, a controller).
    #[error("{what}: expected {expected} values, got {got}")]
    DofMismatch {
        /// What the vector is (`"q"`, `"voltage"`, …).
        what: String,
        /// The expected length.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// An input value that is NaN or infinite.
    #[error("{what}[{index}] = {value} is not finite")]
    NonFiniteInput {
        /// What the vector is.
        what: String,
        /// The entry (0-based).
        index: usize,
        /// The value.
        value: f64,
    },
    /// The simulated state became NaN or infinite.
    #[error("state became non-finite at t = {t} s (entry {index} of x = (q, q̇))")]
    NonFiniteState {
        /// Time [s].
        t: f64,
        /// The first non-finite entry of the state x = (q, q̇) (0-based).
        index: usize,
    },
    /// The adaptive integrator's step fell below its minimum.
    #[error(
        "step size underflow at t = {t} s: h = {step} s < h_min = {min_step} s (error ratio {error_ratio})"
    )]
    StepUnderflow {
        /// Time [s].
        t: f64,
        /// The step that would be needed [s].
        step: f64,
        /// The minimum allowed step [s].
        min_step: f64,
        /// The error ratio of the last rejected step (1 = tolerance).
        error_ratio: f64,
    },
    /// The smooth Coulomb model is too stiff for the fixed integration step: the step would give
    /// a wrong trajectory (see [`crate::SimulatedArm::new`]).
    #[error(
        "joint {joint}: the smooth Coulomb friction is too stiff for the RK4 step {step} s (its damping decays speeds at {rate:.4e} 1/s; RK4 is stable up to a step of {max_step:.3e} s): use a smaller step, the stick–slip model or the adaptive integrator"
    )]
    TooStiff {
        /// The joint (1-based).
        joint: usize,
        /// The RK4 step asked for [s].
        step: f64,
        /// The longest stable step [s].
        max_step: f64,
        /// Decay rate (M⁻¹)_jj·N·Fs/σ of the joint's speed [1/s].
        rate: f64,
    },
    /// The mass matrix is not positive definite (Cholesky found a non-positive pivot).
    #[error("mass matrix is not positive definite (pivot {pivot} = {value})")]
    NotPositiveDefinite {
        /// The pivot (0-based) where the factorisation failed.
        pivot: usize,
        /// Its value.
        value: f64,
    },
    /// The fixed-size fast path does not apply to this chain.
    #[error("fixed-size model does not apply: {reason}")]
    FixedModelMismatch {
        /// Why (number of joints, an axis that is not z).
        reason: String,
    },
    /// A fault description that cannot be applied.
    #[error("invalid fault: {reason}")]
    InvalidFault {
        /// What is wrong.
        reason: String,
    },
    /// A torque model (friction, armature, drive gain) that cannot be read or used. The
    /// parser's or the operating system's reason is kept as text: this enum is `Clone` and
    /// `PartialEq`, which their error types are not.
    #[error("{file}: {field}: {reason}")]
    TorqueModel {
        /// The source: a file, or what the values came from.
        file: String,
        /// The field, e.g. `joints.panda_joint3.sigmoid`.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// An option outside its valid range.
    #[error("invalid option '{field}': {reason}")]
    InvalidOption {
        /// The option's name.
        field: String,
        /// Why it is invalid.
        reason: String,
    },
}

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, DynamicsError>;

/// Checks a vector's length and finiteness.
pub(crate) fn check_vec(what: &str, v: &[f64], expected: usize) -> Result<()> {
    if v.len() != expected {
        return Err(DynamicsError::DofMismatch {
            what: what.to_owned(),
            expected,
            got: v.len(),
        });
    }
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(DynamicsError::NonFiniteInput {
            what: what.to_owned(),
            index,
            value: v[index],
        }),
        None => Ok(()),
    }
}
