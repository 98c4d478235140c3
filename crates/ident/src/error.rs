//! The crate's one error type.

use thiserror::Error;

/// What can go wrong in identification.
#[derive(Debug, Error)]
pub enum IdentError {
    /// A joint without link parameters where the standard parameters are read from the robot.
    #[error("joint {joint}: the robot file gives no link parameters (mass, com, inertia)")]
    MissingLink {
        /// The joint (1-based).
        joint: usize,
    },
    /// A state or torque vector of the wrong length.
    #[error("{what}: {got} values for {expected} joints")]
    Length {
        /// Which vector.
        what: String,
        /// Its length.
        got: usize,
        /// The number of joints.
        expected: usize,
    },
    /// A NaN or infinite value in the data.
    #[error("{what}: sample {sample}{} is {value}, not finite", joint_part(.joint))]
    NonFinite {
        /// Which signal.
        what: String,
        /// The sample (0-based; for a stacked regressor, its row).
        sample: usize,
        /// The joint (1-based), where the signal has one per joint.
        joint: Option<usize>,
        /// The value.
        value: f64,
    },
    /// Data that does not excite the base parameters enough to identify them.
    #[error(
        "the data do not identify the {base} base parameters: the stacked regressor has rank \
         {rank} and condition number {condition:.3e} (tolerance {tolerance:e}); excite every \
         joint (more motion, longer logs)"
    )]
    NotExciting {
        /// Numerical rank of the data's base regressor.
        rank: usize,
        /// Number of base parameters.
        base: usize,
        /// Its condition number.
        condition: f64,
        /// The relative rank tolerance.
        tolerance: f64,
    },
    /// Too few samples for the number of parameters.
    #[error(
        "{samples} torque samples for {parameters} parameters: at least as many samples as parameters plus one are needed"
    )]
    TooShort {
        /// Scalar equations (samples × joints).
        samples: usize,
        /// Parameters to estimate.
        parameters: usize,
    },
    /// A filter or differentiation that cannot be done on the signal given.
    #[error("signal processing: {reason}")]
    Signal {
        /// What is wrong, with the figures.
        reason: String,
    },
    /// A request over a stated budget, refused before allocating.
    #[error("{what}: {value} is over the limit of {limit}")]
    Budget {
        /// What is sized.
        what: String,
        /// The size asked.
        value: usize,
        /// The limit.
        limit: usize,
    },
    /// A log that cannot be identified from (no joint torque, too short, NaN, …).
    #[error("log {log}: {reason}")]
    Input {
        /// The log.
        log: String,
        /// Why.
        reason: String,
    },
    /// An error in one log's samples, with the log named.
    #[error("log {log}")]
    InLog {
        /// The log.
        log: String,
        /// What is wrong in it.
        #[source]
        source: Box<IdentError>,
    },
    /// A joint that never moves: its parameters cannot be seen.
    #[error(
        "joint {joint} never moves: its position spans {range:.3e} rad over the logs, at least \
         {needed} rad is needed"
    )]
    Still {
        /// The joint (1-based).
        joint: usize,
        /// Its position range [rad].
        range: f64,
        /// The least range accepted [rad].
        needed: f64,
    },
    /// Drive gains asked where they cannot be identified.
    #[error("{reason}")]
    DriveGains {
        /// Why.
        reason: String,
    },
    /// A request this crate does not serve.
    #[error("{reason}")]
    Unsupported {
        /// What and why.
        reason: String,
    },
}

fn joint_part(joint: &Option<usize>) -> String {
    joint.map(|j| format!(", joint {j}")).unwrap_or_default()
}

/// `Result` with [`IdentError`].
pub type Result<T> = std::result::Result<T, IdentError>;
