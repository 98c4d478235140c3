//! The crate's error type: every way a detector, a calibration or a campaign can be refused.

use std::path::PathBuf;

/// Everything that can go wrong in fault detection and isolation.
///
/// Joints in messages are numbered from 1, as on the command line and in files.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FdiError {
    /// A fault magnitude is negative (magnitudes are sizes; the sign is a separate choice).
    #[error("fault family {family} ({kind}): magnitude {magnitude} is negative")]
    NegativeMagnitude {
        /// Index of the fault family in the campaign spec, from 0.
        family: usize,
        /// The fault kind, as written in the spec.
        kind: String,
        /// The offending magnitude.
        magnitude: f64,
    },
    /// A fault magnitude is outside what the fault kind allows (a gain loss above 1, a stuck
    /// voltage beyond the amplifier's range, …).
    #[error("fault family {family} ({kind}): magnitude {magnitude} is outside [{min}, {max}]")]
    MagnitudeOutOfRange {
        /// Index of the fault family in the campaign spec, from 0.
        family: usize,
        /// The fault kind, as written in the spec.
        kind: String,
        /// The offending magnitude.
        magnitude: f64,
        /// Smallest allowed value.
        min: f64,
        /// Largest allowed value.
        max: f64,
    },
    /// A joint number that the arm does not have.
    #[error("joint {joint} does not exist: the arm has joints 1 to {dof}")]
    JointOutOfRange {
        /// The joint as written (from 1).
        joint: usize,
        /// Number of joints of the arm.
        dof: usize,
    },
    /// A fault onset at or after the end of the run, so the fault would never act.
    #[error("fault onset {onset_s} s is not before the end of the run ({duration_s} s)")]
    OnsetPastEnd {
        /// Onset time [s].
        onset_s: f64,
        /// Run duration [s].
        duration_s: f64,
    },
    /// A field of a spec or options struct is invalid (NaN, empty, zero where a positive
    /// number is required, min above max, …).
    #[error("invalid {field}: {reason}")]
    Invalid {
        /// The field, e.g. `"runs"` or `"families[2].onset_s"`.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A residual or schedule sequence carries a value that is not finite.
    #[error("{what}: sample {index} is not finite ({value})")]
    NotFinite {
        /// Which sequence.
        what: String,
        /// Position of the sample, from 0.
        index: usize,
        /// The value.
        value: f64,
    },
    /// Too little fault-free data to calibrate a threshold.
    #[error("calibration needs at least {needed} blocks of fault-free data, got {got}")]
    NotEnoughData {
        /// Blocks available.
        got: usize,
        /// Blocks needed.
        needed: usize,
    },
    /// The measured false-alarm statistics cannot give a threshold (e.g. all block maxima equal
    /// and infinite, or a target rate that no threshold can meet).
    #[error("calibration failed: {reason}")]
    Calibration {
        /// Why.
        reason: String,
    },
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        #[source]
        source: std::io::Error,
    },
    /// A line of a campaign file is not a valid record.
    #[error("{}:{line}: {source}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// Line number, from 1.
        line: usize,
        /// The parser's reason.
        #[source]
        source: serde_json::Error,
    },
    /// `resume` was asked for, but the directory holds a different campaign.
    #[error(
        "{}: the directory holds a different campaign spec; use another --out or drop --resume",
        path.display()
    )]
    SpecMismatch {
        /// The spec file found in the directory.
        path: PathBuf,
    },
    /// The output directory already holds runs and `resume` was not asked for.
    #[error("{} already holds {runs} runs; pass --resume to continue it, or use another --out", path.display())]
    AlreadyStarted {
        /// The runs file.
        path: PathBuf,
        /// Complete runs found in it.
        runs: usize,
    },
    /// Shard folders that are not exactly one campaign, or a resumed shard that is another one.
    #[error("{}: {reason}", dir.display())]
    ShardMismatch {
        /// The shard folder at fault.
        dir: PathBuf,
        /// What does not fit.
        reason: String,
    },
    /// The parallel runner could not start its thread pool.
    #[error("cannot start {jobs} worker threads: {reason}")]
    ThreadPool {
        /// Threads asked for.
        jobs: usize,
        /// The pool builder's reason.
        reason: String,
    },
    /// The dynamics crate refused a model, a state or a fault.
    #[error("dynamics: {0}")]
    Dynamics(#[from] ftarm_dynamics::DynamicsError),
    /// The control crate refused a design or a run.
    #[error("control: {0}")]
    Control(#[from] ftarm_control::ControlError),
    /// A log could not be read (a streamed replay: the file, the line and the field).
    #[error("{0}")]
    Log(#[from] ftarm_log::LogError),
}

/// Result with [`FdiError`].
pub type Result<T> = std::result::Result<T, FdiError>;

/// `Invalid { field, reason }` from anything printable.
pub(crate) fn invalid(field: impl Into<String>, reason: impl Into<String>) -> FdiError {
    FdiError::Invalid {
        field: field.into(),
        reason: reason.into(),
    }
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(field: &str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(invalid(field, format!("{value} must be finite and > 0")))
    }
}

/// Checks that `value` is finite and ≥ 0.
pub(crate) fn non_negative(field: &str, value: f64) -> Result<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(invalid(field, format!("{value} must be finite and >= 0")))
    }
}
