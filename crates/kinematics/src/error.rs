//! The kinematics crate's error type.

use thiserror::Error;

/// Everything that can go wrong in this crate because of the data it was given.
///
/// Joints and links are numbered from 1 in messages, as in the paper and the robot files.
#[non_exhaustive]
#[derive(Debug, Error, Clone, PartialEq)]
pub enum KinematicsError {
    /// The robot file could not be read.
    #[error("cannot read {path}: {reason}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's reason.
        reason: String,
    },
    /// The robot file is not valid JSON for the format, or has an unknown field.
    #[error("malformed robot description: {reason}")]
    Parse {
        /// serde's message, with line and column.
        reason: String,
    },
    /// A field of a joint, link or actuator holds an invalid value.
    #[error("joint {joint}: field '{field}': {reason}")]
    InvalidField {
        /// The joint (1-based) whose field is invalid.
        joint: usize,
        /// The field's name as in the robot file.
        field: String,
        /// Why it is invalid.
        reason: String,
    },
    /// A robot-level field (name, gravity, tool, …) holds an invalid value.
    #[error("field '{field}': {reason}")]
    InvalidRobot {
        /// The field's name as in the robot file.
        field: String,
        /// Why it is invalid.
        reason: String,
    },
    /// A joint vector of the wrong length.
    #[error("expected {expected} joint values, got {got}")]
    DofMismatch {
        /// The chain's number of joints.
        expected: usize,
        /// The number given.
        got: usize,
    },
    /// A joint value that is NaN or infinite.
    #[error("joint {joint}: value {value} is not finite")]
    NonFinite {
        /// The joint (1-based).
        joint: usize,
        /// The value.
        value: f64,
    },
    /// A joint value outside its limits (eq. 7 of the paper, closed interval).
    #[error("joint {joint}: {value_rad} rad is outside [{min_rad}, {max_rad}] rad")]
    OutOfLimits {
        /// The joint (1-based).
        joint: usize,
        /// The value [rad].
        value_rad: f64,
        /// Lower limit [rad].
        min_rad: f64,
        /// Upper limit [rad].
        max_rad: f64,
    },
    /// The target lies outside what the arm can reach (closed-form IK) — with how far off it is.
    #[error(
        "target unreachable: {reason} (position off by {position_error} m, orientation off by {orientation_error} rad)"
    )]
    Unreachable {
        /// The smallest position error any configuration can have with the requested
        /// orientation, where known (e.g. the distance of the wrist centre outside the annulus
        /// [|D3 − D4|, D3 + D4]) [m]; 0 when the position is not the problem.
        position_error: f64,
        /// The orientation error that cannot be removed [rad]; 0 when the orientation is not
        /// the problem.
        orientation_error: f64,
        /// What cannot be met.
        reason: String,
    },
    /// An iterative IK did not meet its tolerances: the target is unreachable (or lies outside
    /// the joint limits), or the solver gave up. Carries the best configuration it found.
    #[error(
        "IK did not converge after {iterations} iterations: best position error {position_error} m, orientation error {orientation_error} rad"
    )]
    NotConverged {
        /// Iterations run in total (all restarts).
        iterations: usize,
        /// Position error of the best configuration [m].
        position_error: f64,
        /// Orientation error of the best configuration, on the task's orientation axes [rad].
        orientation_error: f64,
        /// The best configuration found (inside the joint limits) [rad].
        best_q: Vec<f64>,
    },
    /// A chain does not have the structure an algorithm needs (e.g. the paper's 5R arm for the
    /// closed forms of eq. 8 and §4.1).
    #[error("not a {structure} chain: {reason}")]
    StructureMismatch {
        /// The structure that was expected.
        structure: String,
        /// What differs.
        reason: String,
    },
    /// A URDF document could not be parsed.
    #[error("malformed URDF: {reason}")]
    UrdfParse {
        /// The parser's message.
        reason: String,
    },
    /// A URDF joint of a kind the models do not support (prismatic, floating, planar, …).
    #[error("URDF joint '{joint}': {kind} joints are not supported ({reason})")]
    UrdfUnsupportedJoint {
        /// The joint's name.
        joint: String,
        /// Its URDF type.
        kind: String,
        /// Why, and what is supported.
        reason: String,
    },
    /// A URDF in which two links, or two joints, share a name. URDF names each uniquely, and a
    /// repeated name makes the tree ambiguous (which joint drives which link).
    #[error("URDF names two {element}s '{name}': each {element} name must be unique")]
    UrdfDuplicateName {
        /// `"link"` or `"joint"`.
        element: &'static str,
        /// The repeated name.
        name: String,
    },
    /// A URDF whose links do not form one tree (an undefined link, several roots without a
    /// chosen base, a link not connected to the others).
    #[error("URDF is not a tree at link '{link}': {reason}")]
    UrdfNotSerial {
        /// The link where the tree breaks.
        link: String,
        /// What is wrong.
        reason: String,
    },
    /// A URDF whose joints close a loop (a link that is the child of two joints, or a chain of
    /// parents that comes back to itself). URDF describes trees only.
    #[error("URDF joints form a cycle: {cycle}")]
    UrdfCycle {
        /// The links (and joints) of the loop, in order.
        cycle: String,
    },
    /// A chain end (`--tip` / `"tip"`, `--base` / `"base"`) that is not a link of the URDF.
    #[error("{role} '{link}' is not a link of the URDF (its links: {links})")]
    UrdfNoSuchLink {
        /// `"tip"` or `"base"`.
        role: String,
        /// The name given.
        link: String,
        /// The URDF's links.
        links: String,
    },
    /// A tip link that does not hang below the chosen base link.
    #[error(
        "tip link '{tip}' is not below the base link '{base}' (the links above the tip: {above})"
    )]
    UrdfTipNotBelowBase {
        /// The tip link.
        tip: String,
        /// The base link.
        base: String,
        /// The tip's ancestors, tip to root.
        above: String,
    },
    /// No tip given and several leaves are reached through the same, largest number of
    /// revolute joints.
    #[error(
        "several tips are reached through {joints} revolute joints: {} — choose one with --tip (robot file: \"tip\")",
        candidates.join(", ")
    )]
    UrdfAmbiguousTip {
        /// The number of revolute joints from the base.
        joints: usize,
        /// The candidate tip links.
        candidates: Vec<String>,
    },
    /// A result that cannot be computed in floating point from the inputs given (it would
    /// overflow or lose all precision); names the input that makes it so.
    #[error("cannot compute {what}: {reason}")]
    NotComputable {
        /// The quantity.
        what: String,
        /// The input that makes it so, and what would work.
        reason: String,
    },
    /// An IK or workspace target that is not usable (NaN, infinite, zero axis, …).
    #[error("invalid target: {reason}")]
    InvalidTarget {
        /// What is wrong.
        reason: String,
    },
}

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, KinematicsError>;
