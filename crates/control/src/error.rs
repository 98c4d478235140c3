//! The control crate's error type.

use thiserror::Error;

/// Everything that can go wrong in this crate because of the data it was given.
///
/// Joints are numbered from 1 in messages, as in the paper and the robot files; poles are
/// printed as `re ± im·i` [rad/s] (or dimensionless for discrete-time poles).
#[non_exhaustive]
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ControlError {
    /// A matrix or vector has the wrong shape.
    #[error("{what}: expected {expected_rows}×{expected_cols}, got {rows}×{cols}")]
    Dimension {
        /// Which argument.
        what: String,
        /// Expected number of rows.
        expected_rows: usize,
        /// Expected number of columns.
        expected_cols: usize,
        /// Rows given.
        rows: usize,
        /// Columns given.
        cols: usize,
    },
    /// A value that must be finite is NaN or infinite.
    #[error("{what}: value {value} is not finite")]
    NonFinite {
        /// Which argument (and entry).
        what: String,
        /// The value.
        value: f64,
    },
    /// The pair (A, B) is not controllable: the controllable subspace has dimension `rank` < `n`.
    #[error(
        "the system is not controllable: controllable subspace of dimension {rank} < {n} \
         (uncontrollable modes {modes}; tolerance {tolerance:e})"
    )]
    NotControllable {
        /// Dimension of the controllable subspace (the numerical rank of the controllability
        /// matrix, from the staircase form).
        rank: usize,
        /// State dimension.
        n: usize,
        /// The uncontrollable modes (eigenvalues of the uncontrollable block), as text.
        modes: String,
        /// Relative rank tolerance used.
        tolerance: f64,
    },
    /// The pair (A, C) is not observable: the observable subspace has dimension `rank` < `n`.
    #[error(
        "the system is not observable: observable subspace of dimension {rank} < {n} \
         (unobservable modes {modes}; tolerance {tolerance:e})"
    )]
    NotObservable {
        /// Dimension of the observable subspace.
        rank: usize,
        /// State dimension.
        n: usize,
        /// The unobservable modes, as text.
        modes: String,
        /// Relative rank tolerance used.
        tolerance: f64,
    },
    /// The number of requested poles differs from the state dimension.
    #[error("{expected} poles are needed, {got} were given")]
    PoleCount {
        /// The state dimension.
        expected: usize,
        /// Number given.
        got: usize,
    },
    /// A complex pole without its conjugate (the gain would not be real).
    #[error("pole {re} + {im}i has no complex conjugate in the list")]
    UnpairedPole {
        /// Real part.
        re: f64,
        /// Imaginary part.
        im: f64,
    },
    /// A pole requested more often than the method can place it.
    #[error(
        "pole {re} + {im}i is requested {multiplicity} times but can be placed at most {max} \
         times: {reason}"
    )]
    PoleMultiplicity {
        /// Real part.
        re: f64,
        /// Imaginary part.
        im: f64,
        /// How often it was requested.
        multiplicity: usize,
        /// How often the method can place it.
        max: usize,
        /// Why.
        reason: String,
    },
    /// The system does not have the structure a method needs.
    #[error("{method} placement does not apply: {reason}")]
    Structure {
        /// The method.
        method: String,
        /// What is missing.
        reason: String,
    },
    /// A matrix that must be inverted is singular (or numerically so).
    #[error("{what} is singular (reciprocal condition estimate {rcond:e})")]
    Singular {
        /// Which matrix.
        what: String,
        /// Estimate of 1/cond (0 when exactly singular).
        rcond: f64,
    },
    /// The requested poles could not be placed (the eigenvector matrix is singular).
    #[error("the poles could not be placed: {reason}")]
    PlacementFailed {
        /// Why.
        reason: String,
    },
    /// An eigenvalue or singular value computation did not converge.
    #[error("{what} did not converge")]
    NoConvergence {
        /// Which decomposition.
        what: String,
    },
    /// The equilibrium needs a voltage beyond the amplifier's range.
    #[error(
        "joint {joint}: holding the operating point needs {voltage:.4e} V, beyond the amplifier \
         range ±{limit} V"
    )]
    EquilibriumSaturates {
        /// The joint (1-based).
        joint: usize,
        /// The voltage v_e [V].
        voltage: f64,
        /// The amplifier limit [V].
        limit: f64,
    },
    /// A joint has no actuator (or link) description, which the control model needs.
    #[error("joint {joint}: the robot file gives no {what}")]
    MissingParameter {
        /// The joint (1-based).
        joint: usize,
        /// What is missing.
        what: String,
    },
    /// An option holds an invalid value.
    #[error("option '{name}': {reason}")]
    InvalidOption {
        /// The option.
        name: String,
        /// Why it is invalid.
        reason: String,
    },
    /// A weight or noise matrix that must be symmetric is not.
    #[error("{what} is not symmetric (‖{what} − {what}ᵀ‖_F = {asymmetry:e})")]
    NotSymmetric {
        /// Which matrix (Q, R, W, V).
        what: String,
        /// ‖M − Mᵀ‖_F.
        asymmetry: f64,
    },
    /// A state weight or process-noise covariance that must be positive semi-definite has a
    /// negative eigenvalue.
    #[error("{what} is not positive semi-definite (smallest eigenvalue {min_eigenvalue:e})")]
    NotPositiveSemiDefinite {
        /// Which matrix (Q or W).
        what: String,
        /// Its smallest eigenvalue.
        min_eigenvalue: f64,
    },
    /// An input weight or measurement-noise covariance that must be positive definite is not.
    #[error("{what} is not positive definite (smallest eigenvalue {min_eigenvalue:e})")]
    NotPositiveDefinite {
        /// Which matrix (R or V).
        what: String,
        /// Its smallest eigenvalue.
        min_eigenvalue: f64,
    },
    /// A pair is not stabilisable: a mode the input (or noise) cannot reach is not stable.
    #[error("the pair {pair} is not stabilisable: unreachable modes {modes} are not stable")]
    NotStabilisable {
        /// The pair, e.g. `(A, B)` or `(A, W)`.
        pair: String,
        /// The unreachable modes that are not stable, as text.
        modes: String,
    },
    /// A pair is not detectable: a mode the output (or weight) cannot see is not stable.
    #[error("the pair {pair} is not detectable: unobservable modes {modes} are not stable")]
    NotDetectable {
        /// The pair, e.g. `(A, C)` or `(A, Q)`.
        pair: String,
        /// The unobservable modes that are not stable, as text.
        modes: String,
    },
    /// The Hamiltonian matrix of a continuous Riccati equation has an eigenvalue on the imaginary
    /// axis (or the symplectic pencil of a discrete one an eigenvalue on the unit circle): there is
    /// no stabilising solution.
    #[error(
        "the {what} has an eigenvalue {eigenvalue} on the {boundary} (relative distance \
         {margin:e}): no stabilising Riccati solution"
    )]
    HamiltonianOnBoundary {
        /// `Hamiltonian matrix` or `symplectic pencil`.
        what: String,
        /// `imaginary axis` or `unit circle`.
        boundary: String,
        /// The offending eigenvalue, as text.
        eigenvalue: String,
        /// Its distance to the boundary, relative to the matrix norm.
        margin: f64,
    },
    /// An error from the kinematics crate (IK, limits, lengths).
    #[error(transparent)]
    Kinematics(#[from] ftarm_kinematics::KinematicsError),
    /// An error from the dynamics crate (model, simulation).
    #[error(transparent)]
    Dynamics(#[from] ftarm_dynamics::DynamicsError),
}

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, ControlError>;

/// Formats a list of complex numbers as `a ± bi, …` for messages.
pub(crate) fn format_poles(poles: &[nalgebra::Complex<f64>]) -> String {
    if poles.is_empty() {
        return "none".to_owned();
    }
    poles
        .iter()
        .map(|p| {
            if p.im == 0.0 {
                format!("{:.6}", p.re)
            } else {
                format!("{:.6}{:+.6}i", p.re, p.im)
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}
