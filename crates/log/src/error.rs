//! The crate's one error type: every way a log is refused, each naming the file, the row or
//! message, and the field, so that the message alone is enough to find the bad line.

use std::path::PathBuf;

/// Everything that can go wrong when reading a log.
///
/// `file` is the path the reader was given (or the name given to an in-memory reader); `at` is
/// a location inside it such as `row 12` (1-based data row, the header not counted) or
/// `message 5`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LogError {
    /// The file could not be opened or read.
    #[error("{}: cannot read: {source}", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// The operating system's reason.
        #[source]
        source: std::io::Error,
    },
    /// The CSV reader refused the file (bad UTF-8, a broken quote).
    #[error("{}: {at}: {source}", file.display())]
    Csv {
        /// The file.
        file: PathBuf,
        /// Where.
        at: String,
        /// The csv crate's reason.
        #[source]
        source: csv::Error,
    },
    /// The file ends inside a record: a row with fewer fields than the header, or a
    /// message cut short.
    #[error("{}: {at}: truncated: {detail}", file.display())]
    Truncated {
        /// The file.
        file: PathBuf,
        /// Where.
        at: String,
        /// What was expected and what was found.
        detail: String,
    },
    /// The file holds no sample.
    #[error("{}: no sample in the log", file.display())]
    Empty {
        /// The file.
        file: PathBuf,
    },
    /// A field is not a number.
    #[error("{}: {at}: field `{field}`: not a number: {text:?}", file.display())]
    NotANumber {
        /// The file.
        file: PathBuf,
        /// Where.
        at: String,
        /// The column or message field.
        field: String,
        /// The text found (cut to 40 characters).
        text: String,
    },
    /// A field is NaN or infinite.
    #[error("{}: {at}: field `{field}`: not finite ({value})", file.display())]
    NotFinite {
        /// The file.
        file: PathBuf,
        /// Where.
        at: String,
        /// The column or message field.
        field: String,
        /// The value read.
        value: f64,
    },
    /// Time went back.
    #[error("{}: {at}: field `{field}`: time goes back from {previous} s to {time} s", file.display())]
    TimeBack {
        /// The file.
        file: PathBuf,
        /// Where.
        at: String,
        /// The time column or field.
        field: String,
        /// The previous sample's time [s].
        previous: f64,
        /// This sample's time [s].
        time: f64,
    },
    /// Two samples carry the same time stamp but different values (an exact repeat of a
    /// sample is dropped, see [`crate::Table::repeats_dropped`]).
    #[error(
        "{}: {at}: field `{field}`: duplicate time stamp {time} s with different values",
        file.display()
    )]
    DuplicateStamp {
        /// The file.
        file: PathBuf,
        /// Where.
        at: String,
        /// The time column or field.
        field: String,
        /// The repeated stamp [s].
        time: f64,
    },
    /// A column that the reader needs is not in the header.
    #[error("{}: header: missing column `{column}`", file.display())]
    MissingColumn {
        /// The file.
        file: PathBuf,
        /// The column.
        column: String,
    },
    /// A column map names a column that the file does not have, or the header repeats a
    /// column name.
    #[error("{}: header: {detail} column `{column}`", file.display())]
    UnknownColumn {
        /// The file.
        file: PathBuf,
        /// The column.
        column: String,
        /// "unknown" or "repeated".
        detail: &'static str,
    },
    /// A joint asked for is not in the log (after the name map).
    #[error("{}: {at}: joint `{joint}` is not in the log (it has: {found})", file.display())]
    MissingJoint {
        /// The file.
        file: PathBuf,
        /// Where.
        at: String,
        /// The joint asked for.
        joint: String,
        /// The names the log has, comma-separated.
        found: String,
    },
    /// A quantity needs a unit and none was given (ftarm does not guess one).
    #[error("{}: field `{field}`: no unit given ({hint})", file.display())]
    UnitNotGiven {
        /// The file.
        file: PathBuf,
        /// The field.
        field: String,
        /// The units accepted.
        hint: String,
    },
    /// A column map or name map could not be read.
    #[error("{}: column map: {detail}", file.display())]
    BadMap {
        /// The file the map is for (or the map's own file).
        file: PathBuf,
        /// What is wrong.
        detail: String,
    },
    /// Files that must hold the same samples differ in length or layout.
    #[error("{}: {detail}", file.display())]
    Shape {
        /// The file.
        file: PathBuf,
        /// What is wrong.
        detail: String,
    },
    /// A message's CDR bytes do not decode as the expected type.
    #[error("{}: {at}: field `{field}`: bad CDR: {detail}", file.display())]
    Cdr {
        /// The bag.
        file: PathBuf,
        /// Which message.
        at: String,
        /// The message field being read.
        field: String,
        /// What is wrong.
        detail: String,
    },
    /// The bag's sqlite database could not be read.
    #[error("{}: sqlite: {source}", file.display())]
    Sqlite {
        /// The bag file.
        file: PathBuf,
        /// rusqlite's reason.
        #[source]
        source: rusqlite::Error,
    },
    /// The bag's schema (message definition) of the JointState topic cannot be followed.
    #[error("{}: topic `{topic}`: schema: {detail}", file.display())]
    Schema {
        /// The bag.
        file: PathBuf,
        /// The topic.
        topic: String,
        /// What is wrong.
        detail: String,
    },
    /// The MCAP reader refused the file's records (a bad CRC, an unknown channel, a bad
    /// record, an unsupported compression).
    #[error("{}: {at}: mcap: {source}", file.display())]
    Mcap {
        /// The bag file.
        file: PathBuf,
        /// Where: after which message.
        at: String,
        /// The mcap crate's reason.
        #[source]
        source: mcap::McapError,
    },
    /// The bag has no topic of joint states (or not the one asked for).
    #[error("{}: no sensor_msgs/msg/JointState topic{asked}; the bag has: {found}", file.display())]
    NoJointStates {
        /// The bag.
        file: PathBuf,
        /// " named `…`" when a topic was asked for, else empty.
        asked: String,
        /// Its topics and their types.
        found: String,
    },
    /// Reading on would exceed the memory budget.
    #[error(
        "{}: {at}: over the budget of {limit} samples (raise Budget::max_samples or stream the log)",
        file.display()
    )]
    Budget {
        /// The file.
        file: PathBuf,
        /// Where.
        at: String,
        /// The budget [samples].
        limit: usize,
    },
}

/// Cuts `text` to at most 40 characters for an error message.
pub(crate) fn clip(text: &str) -> String {
    text.chars().take(40).collect()
}
