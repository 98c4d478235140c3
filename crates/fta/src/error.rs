//! The one error type of the crate.

use std::path::PathBuf;

/// Everything that can go wrong loading or analysing a fault tree. Each variant names the
/// element (gate, event, parameter, XML element) at fault; I/O, XML and JSON errors keep
/// the underlying error (in the message, with its position).
#[derive(Debug, thiserror::Error)]
pub enum FtaError {
    /// A file could not be read.
    #[error("cannot read {}: {error}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason (part of the message, so not also a `source`).
        error: std::io::Error,
    },
    /// The XML is not well formed.
    #[error("{file}: malformed XML: {error}")]
    Xml {
        /// The file (or the name given to a string input).
        file: String,
        /// The parser's error, with its position (part of the message, so not a `source`).
        error: roxmltree::Error,
    },
    /// The JSON form is not valid.
    #[error("{file}: {error}")]
    Json {
        /// The file (or the name given to a string input).
        file: String,
        /// The parser's error, with its position (part of the message, so not a `source`).
        error: serde_json::Error,
    },
    /// An element of the MEF is malformed or outside the supported subset.
    #[error("{file}:{line}: <{element}>{name}: {reason}")]
    Element {
        /// The file.
        file: String,
        /// 1-based line of the element.
        line: u32,
        /// The element's tag.
        element: String,
        /// ` name="…"` when the element (or its definition) has one, else empty.
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// A gate, event or parameter is referred to but never defined.
    #[error("{referrer} refers to undefined {kind} `{name}`")]
    Undefined {
        /// What kind of thing was looked for (`event`, `gate`, `basic event`, `parameter`).
        kind: &'static str,
        /// The name referred to.
        name: String,
        /// The definition that refers to it (`gate \`g1\``).
        referrer: String,
    },
    /// Two definitions share a name.
    #[error("{kind} `{name}` is defined twice")]
    Duplicate {
        /// `gate`, `basic event`, `house event` or `parameter`.
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// A name is both a gate and an event and a reference does not say which it means.
    #[error("{referrer} refers to `{name}`, which is defined as more than one kind of event")]
    Ambiguous {
        /// The name.
        name: String,
        /// The definition that refers to it.
        referrer: String,
    },
    /// Gates (or parameters) that refer to themselves through a chain of definitions.
    #[error("{kind} cycle: {}", .path.join(" → "))]
    Cycle {
        /// `gate` or `parameter`.
        kind: &'static str,
        /// The chain, first element repeated at the end.
        path: Vec<String>,
    },
    /// A basic event's probability, or a parameter of its expression, is out of range.
    #[error("basic event `{event}`: {what} = {value} is outside {range}")]
    Value {
        /// The basic event.
        event: String,
        /// What was evaluated (`probability at t = 8760`, `rate λ`).
        what: String,
        /// The value.
        value: f64,
        /// The allowed range, e.g. `[0, 1]`.
        range: &'static str,
    },
    /// An FMECA figure (t, λp, α, β) is out of range.
    #[error("{who}: {what} = {value} is outside {range}")]
    Fmeca {
        /// The item or item / mode.
        who: String,
        /// The figure.
        what: String,
        /// Its value.
        value: f64,
        /// The allowed range.
        range: &'static str,
    },
    /// A gate's arity does not fit its connective (k > n in k-of-n, a NOT with two args …).
    #[error("gate `{gate}`: {reason}")]
    Arity {
        /// The gate.
        gate: String,
        /// What is wrong.
        reason: String,
    },
    /// The top gate asked for does not exist, or none / several candidates exist.
    #[error("top event: {0}")]
    Top(String),
    /// A resource budget would be exceeded; the work was refused before allocating it.
    #[error(
        "budget exceeded: {what} needs more than {limit} (raise the budget or simplify the tree)"
    )]
    Budget {
        /// What ran out (`BDD nodes`, `ZBDD nodes`, `enumerated products`, `input size`).
        what: &'static str,
        /// The limit in force.
        limit: u64,
    },
    /// An analysis cannot be carried out on this tree (for example an MTTF that is
    /// infinite because the top event's unavailability does not tend to 1).
    #[error("{0}")]
    Unsupported(String),
}
