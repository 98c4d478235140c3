//! UR RTDE recordings: UR's own `record.py` (space-separated) and ur_rtde's
//! `startFileRecording` (comma-separated). Both write a header of RTDE output names with
//! vectors expanded (`actual_q_0` … `actual_q_5`) and one row per controller cycle;
//! ur_rtde's recorder polls, so a row may repeat (dropped when exactly equal) or be skipped
//! (irregular sampling, normal).
//!
//! Units are those of UR's RTDE guide: `timestamp` [s] since controller start, `actual_q`
//! [rad], `actual_qd` [rad/s], `target_current` and `actual_current` [A],
//! `target_moment` and `actual_current_as_torque` [N·m].

use std::io::Read;
use std::path::Path;

use crate::csvio::CsvStream;
use crate::error::LogError;
use crate::table::{Budget, Builder, InputKind, Row, RowCheck, Table};

/// The joints of a UR arm, base to wrist, as UR's URDF names them; RTDE's vector index k is
/// joint k of this list.
pub const UR_JOINTS: [&str; 6] = [
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
];

/// Which RTDE output is the table's input.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RtdeInput {
    /// No input column.
    #[default]
    None,
    /// `target_current_*` [A].
    TargetCurrent,
    /// `actual_current_*` [A].
    ActualCurrent,
    /// `target_moment_*` [N·m].
    TargetMoment,
    /// `actual_current_as_torque_*` [N·m] (newer controllers).
    ActualCurrentAsTorque,
}

impl RtdeInput {
    /// The column prefix and the kind, or `None` for no input.
    fn column(self) -> Option<(&'static str, InputKind)> {
        match self {
            RtdeInput::None => None,
            RtdeInput::TargetCurrent => Some(("target_current", InputKind::Current)),
            RtdeInput::ActualCurrent => Some(("actual_current", InputKind::Current)),
            RtdeInput::TargetMoment => Some(("target_moment", InputKind::Torque)),
            RtdeInput::ActualCurrentAsTorque => {
                Some(("actual_current_as_torque", InputKind::Torque))
            }
        }
    }
}

/// Reads an RTDE recording at `path` into a table; see [`read_rtde_from`].
pub fn read_rtde(path: &Path, input: RtdeInput, budget: Budget) -> Result<Table, LogError> {
    let f = std::fs::File::open(path).map_err(|source| LogError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    read_rtde_from(path, f, input, budget)
}

/// Reads an RTDE recording from `reader` (`name` is named in errors). Joints are
/// `actual_q_0` … up to the first missing index (6 on a UR), named [`UR_JOINTS`] when there
/// are 6 and `joint_k` otherwise. `actual_qd_*` is read when the file has it, for every
/// joint or none. Other columns are ignored (RTDE has many outputs). The whole log is held;
/// to replay it one sample at a time instead, [`RtdeSamples`].
pub fn read_rtde_from<R: Read>(
    name: &Path,
    reader: R,
    input: RtdeInput,
    budget: Budget,
) -> Result<Table, LogError> {
    let mut s = CsvStream::open(name, reader, None)?;
    let cols = RtdeCols::resolve(&s, input)?;
    let mut b = Builder::new(
        name,
        "timestamp",
        cols.joints.clone(),
        cols.qd.is_some(),
        input.column().map(|(_, k)| k),
        budget,
    );
    let mut row = cols.row();
    while s.next()? {
        cols.fill(&s, &mut row)?;
        b.push(&|| s.at(), &row)?;
    }
    b.finish()
}

/// The header's columns of an RTDE recording (see [`read_rtde_from`]).
struct RtdeCols {
    t: usize,
    q: Vec<(usize, String)>,
    qd: Option<Vec<(usize, String)>>,
    input: Option<Vec<(usize, String)>>,
    joints: Vec<String>,
}

impl RtdeCols {
    fn resolve<R: Read>(s: &CsvStream<R>, input: RtdeInput) -> Result<RtdeCols, LogError> {
        let t = s.need("timestamp")?;
        let q = vector(s, "actual_q", None)?;
        let n = q.len();
        let qd = if s.columns.contains_key("actual_qd_0") {
            Some(vector(s, "actual_qd", Some(n))?)
        } else {
            None
        };
        let input = match input.column() {
            Some((prefix, _)) => Some(vector(s, prefix, Some(n))?),
            None => None,
        };
        let joints: Vec<String> = if n == UR_JOINTS.len() {
            UR_JOINTS.iter().map(|j| (*j).to_string()).collect()
        } else {
            (0..n).map(|k| format!("joint_{k}")).collect()
        };
        Ok(RtdeCols {
            t,
            q,
            qd,
            input,
            joints,
        })
    }

    fn row(&self) -> Row {
        Row::sized(self.q.len(), self.qd.is_some(), self.input.is_some())
    }

    /// The current record of `s` into `row`.
    fn fill<R: Read>(&self, s: &CsvStream<R>, row: &mut Row) -> Result<(), LogError> {
        row.t = s.number(self.t, "timestamp")?;
        fill(s, &self.q, &mut row.q)?;
        if let Some(c) = &self.qd {
            fill(s, c, &mut row.qd)?;
        }
        if let Some(c) = &self.input {
            fill(s, c, &mut row.input)?;
        }
        Ok(())
    }
}

/// An RTDE recording read one sample at a time ([`crate::Samples`]): the log is never held,
/// whatever its length. The columns, joints and checks are [`read_rtde_from`]'s.
pub struct RtdeSamples<R: Read> {
    s: CsvStream<R>,
    cols: RtdeCols,
    kind: Option<InputKind>,
    check: RowCheck,
    row: Row,
}

impl RtdeSamples<std::fs::File> {
    /// Opens the recording at `path`; see [`RtdeSamples::from_reader`].
    pub fn open(path: &Path, input: RtdeInput) -> Result<Self, LogError> {
        let f = std::fs::File::open(path).map_err(|source| LogError::Io {
            file: path.to_path_buf(),
            source,
        })?;
        RtdeSamples::from_reader(path, f, input)
    }
}

impl<R: Read> RtdeSamples<R> {
    /// Reads the header of `reader` (named `name` in errors) and resolves its columns.
    pub fn from_reader(name: &Path, reader: R, input: RtdeInput) -> Result<Self, LogError> {
        let s = CsvStream::open(name, reader, None)?;
        let cols = RtdeCols::resolve(&s, input)?;
        Ok(RtdeSamples {
            check: RowCheck::new(name, "timestamp", cols.joints.clone()),
            row: cols.row(),
            kind: input.column().map(|(_, k)| k),
            cols,
            s,
        })
    }
}

impl<R: Read> crate::Samples for RtdeSamples<R> {
    fn file(&self) -> &Path {
        &self.s.file
    }
    fn joints(&self) -> &[String] {
        &self.cols.joints
    }
    fn has_qd(&self) -> bool {
        self.cols.qd.is_some()
    }
    fn input_kind(&self) -> Option<InputKind> {
        self.kind
    }
    fn next_sample(&mut self) -> Result<Option<&Row>, LogError> {
        loop {
            if !self.s.next()? {
                return Ok(None);
            }
            self.cols.fill(&self.s, &mut self.row)?;
            let s = &self.s;
            if self.check.accept(&|| s.at(), &self.row)? {
                return Ok(Some(&self.row));
            }
        }
    }
    fn at(&self) -> String {
        self.s.at()
    }
    fn repeats_dropped(&self) -> usize {
        self.check.repeats
    }
}

/// Column indices and names of `prefix_0`, `prefix_1`, …: `n` of them when given (a gap is
/// [`LogError::MissingColumn`]), else up to the first missing one (at least one).
fn vector<R: Read>(
    s: &CsvStream<R>,
    prefix: &str,
    n: Option<usize>,
) -> Result<Vec<(usize, String)>, LogError> {
    let mut cols = Vec::new();
    loop {
        let name = format!("{prefix}_{}", cols.len());
        match (s.columns.get(&name), n) {
            (Some(&c), _) => cols.push((c, name)),
            (None, Some(n)) if cols.len() < n => return Err(s.need(&name).unwrap_err()),
            (None, None) if cols.is_empty() => return Err(s.need(&name).unwrap_err()),
            (None, _) => break,
        }
        if Some(cols.len()) == n {
            break;
        }
    }
    Ok(cols)
}

fn fill<R: Read>(
    s: &CsvStream<R>,
    cols: &[(usize, String)],
    out: &mut [f64],
) -> Result<(), LogError> {
    for (o, (c, name)) in out.iter_mut().zip(cols) {
        *o = s.number(*c, name)?;
    }
    Ok(())
}
