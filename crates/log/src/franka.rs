//! Franka logs of `franka::RobotState` fields as plain text, one value per line, 7 lines
//! per sample for the vectors: the layout of Gaz et al.'s Panda log (RA-L 2019,
//! `exciting_traj_{time,positions,velocity,torques}.txt`): time [s], q [rad], dq [rad/s] and
//! the measured link-side joint torque tau_J [N·m].
//!
//! libfranka's `tau_J_d` (the desired torque) excludes gravity, which the robot's controller
//! adds itself; `tau_J` is the measured torque and includes it. A model that predicts
//! `tau_J` from q, q̇, q̈ must add g(q); one compared with `tau_J_d` must not. Give the file of
//! the one you log as [`FrankaFiles::tau`] and say which it is with [`FrankaFiles::tau_is`].

use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};

use crate::error::{LogError, clip};
use crate::table::{Budget, Builder, InputKind, Row, RowCheck, Table};

/// The Panda's 7 joints, as its URDF names them (RobotState's index k is joint k+1).
pub const PANDA_JOINTS: [&str; 7] = [
    "panda_joint1",
    "panda_joint2",
    "panda_joint3",
    "panda_joint4",
    "panda_joint5",
    "panda_joint6",
    "panda_joint7",
];

/// Which RobotState torque the torque file holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrankaTorque {
    /// `tau_J`: measured link-side torque, gravity included.
    TauJ,
    /// `tau_J_d`: desired torque, gravity excluded.
    TauJDesired,
}

/// The files of one Franka log.
#[derive(Debug, Clone, PartialEq)]
pub struct FrankaFiles {
    /// One time [s] per line.
    pub time: PathBuf,
    /// q [rad], 7 lines per sample.
    pub q: PathBuf,
    /// dq [rad/s], 7 lines per sample, if logged.
    pub dq: Option<PathBuf>,
    /// A torque [N·m], 7 lines per sample, if logged.
    pub tau: Option<PathBuf>,
    /// Which torque [`FrankaFiles::tau`] holds.
    pub tau_is: FrankaTorque,
}

impl FrankaFiles {
    /// Gaz et al.'s layout: `{dir}/{prefix}_time.txt`, `_positions`, `_velocity`, `_torques`
    /// (tau_J).
    pub fn gaz(dir: &Path, prefix: &str) -> FrankaFiles {
        let f = |s: &str| dir.join(format!("{prefix}_{s}.txt"));
        FrankaFiles {
            time: f("time"),
            q: f("positions"),
            dq: Some(f("velocity")),
            tau: Some(f("torques")),
            tau_is: FrankaTorque::TauJ,
        }
    }
}

/// One file read a number per line.
struct Lines {
    file: PathBuf,
    reader: Box<dyn BufRead>,
    line: usize,
    buf: String,
}

impl Lines {
    fn open(file: &Path) -> Result<Lines, LogError> {
        let f = std::fs::File::open(file).map_err(|source| LogError::Io {
            file: file.to_path_buf(),
            source,
        })?;
        Ok(Lines {
            file: file.to_path_buf(),
            reader: Box::new(BufReader::new(f)),
            line: 0,
            buf: String::new(),
        })
    }

    /// The next non-empty line's number, or None at the end. `field` (with `[j]` when given)
    /// is named in errors; nothing is allocated otherwise.
    fn next(&mut self, field: &str, j: Option<usize>) -> Result<Option<f64>, LogError> {
        let name = || match j {
            Some(j) => format!("{field}[{j}]"),
            None => field.to_string(),
        };
        loop {
            self.buf.clear();
            // A line is a number: 256 bytes is plenty, and a file without newlines is not
            // read whole into memory.
            let n = (&mut self.reader)
                .take(256)
                .read_line(&mut self.buf)
                .map_err(|source| LogError::Io {
                    file: self.file.clone(),
                    source,
                })?;
            if n == 0 {
                return Ok(None);
            }
            self.line += 1;
            let text = self.buf.trim();
            if text.is_empty() {
                continue;
            }
            let Some(v) = crate::fastnum::parse(text.as_bytes()) else {
                return Err(LogError::NotANumber {
                    file: self.file.clone(),
                    at: format!("line {}", self.line),
                    field: name(),
                    text: clip(text),
                });
            };
            if !v.is_finite() {
                return Err(LogError::NotFinite {
                    file: self.file.clone(),
                    at: format!("line {}", self.line),
                    field: name(),
                    value: v,
                });
            }
            return Ok(Some(v));
        }
    }

    /// 7 values of sample `k`, or None if the file ended exactly before it.
    fn vector(&mut self, field: &str, out: &mut [f64], k: usize) -> Result<Option<()>, LogError> {
        for (j, o) in out.iter_mut().enumerate() {
            match self.next(field, Some(j))? {
                Some(v) => *o = v,
                None if j == 0 => return Ok(None),
                None => {
                    return Err(LogError::Truncated {
                        file: self.file.clone(),
                        at: format!("sample {}", k + 1),
                        detail: format!("{j} of 7 values of `{field}`"),
                    });
                }
            }
        }
        Ok(Some(()))
    }
}

/// The files of one log read in lockstep, a sample at a time.
struct Lockstep {
    files: FrankaFiles,
    time: Lines,
    q: Lines,
    dq: Option<Lines>,
    tau: Option<Lines>,
    tau_name: &'static str,
    row: Row,
    /// Samples read.
    k: usize,
}

impl Lockstep {
    fn open(files: &FrankaFiles) -> Result<Lockstep, LogError> {
        let time = Lines::open(&files.time)?;
        let q = Lines::open(&files.q)?;
        let dq = files.dq.as_deref().map(Lines::open).transpose()?;
        let tau = files.tau.as_deref().map(Lines::open).transpose()?;
        let row = Row::sized(7, dq.is_some(), tau.is_some());
        let tau_name = match files.tau_is {
            FrankaTorque::TauJ => "tau_J",
            FrankaTorque::TauJDesired => "tau_J_d",
        };
        Ok(Lockstep {
            files: files.clone(),
            time,
            q,
            dq,
            tau,
            tau_name,
            row,
            k: 0,
        })
    }

    fn kind(&self) -> Option<InputKind> {
        self.tau.as_ref().map(|_| InputKind::Torque)
    }

    /// The next sample into `row`; false when every file ended together.
    fn next(&mut self) -> Result<bool, LogError> {
        let k = self.k;
        let t = self.time.next("time", None)?;
        let mut present = [true; 3];
        present[0] = self.q.vector("q", &mut self.row.q, k)?.is_some();
        if let Some(l) = self.dq.as_mut() {
            present[1] = l.vector("dq", &mut self.row.qd, k)?.is_some();
        }
        if let Some(l) = self.tau.as_mut() {
            present[2] = l.vector(self.tau_name, &mut self.row.input, k)?.is_some();
        }
        let present = [
            Some(present[0]),
            self.dq.as_ref().map(|_| present[1]),
            self.tau.as_ref().map(|_| present[2]),
        ];
        let present: Vec<bool> = present.into_iter().flatten().collect();
        match t {
            Some(_) if present.iter().all(|p| *p) => {}
            None if present.iter().all(|p| !*p) => return Ok(false),
            _ => return Err(shape(&self.files, t.is_some(), &present, k)),
        }
        self.row.t = t.unwrap_or_default();
        self.k += 1;
        Ok(true)
    }

    /// Where the last sample came from.
    fn at(&self) -> String {
        format!("sample {} (time line {})", self.k, self.time.line)
    }
}

/// Reads the files in lockstep, one sample at a time (nothing but the table is held). Every
/// file must hold the same number of samples: one that ends early or runs on is
/// [`LogError::Shape`], naming it. Joints are [`PANDA_JOINTS`]. To replay a log without
/// holding it, [`FrankaSamples`].
pub fn read_franka(files: &FrankaFiles, budget: Budget) -> Result<Table, LogError> {
    let mut l = Lockstep::open(files)?;
    let joints = PANDA_JOINTS.iter().map(|j| (*j).to_string()).collect();
    let (qd, kind) = (l.dq.is_some(), l.kind());
    let mut b = Builder::new(&files.time, "time", joints, qd, kind, budget);
    while l.next()? {
        b.push(&|| l.at(), &l.row)?;
    }
    b.finish()
}

/// A Franka log read one sample at a time ([`crate::Samples`]): the files are never held,
/// whatever their length. The checks are [`read_franka`]'s.
pub struct FrankaSamples {
    l: Lockstep,
    joints: Vec<String>,
    check: RowCheck,
}

impl FrankaSamples {
    /// Opens the files of one log.
    pub fn open(files: &FrankaFiles) -> Result<FrankaSamples, LogError> {
        let joints: Vec<String> = PANDA_JOINTS.iter().map(|j| (*j).to_string()).collect();
        Ok(FrankaSamples {
            l: Lockstep::open(files)?,
            check: RowCheck::new(&files.time, "time", joints.clone()),
            joints,
        })
    }
}

impl crate::Samples for FrankaSamples {
    fn file(&self) -> &Path {
        &self.l.files.time
    }
    fn joints(&self) -> &[String] {
        &self.joints
    }
    fn has_qd(&self) -> bool {
        self.l.dq.is_some()
    }
    fn input_kind(&self) -> Option<InputKind> {
        self.l.kind()
    }
    fn next_sample(&mut self) -> Result<Option<&Row>, LogError> {
        loop {
            if !self.l.next()? {
                return Ok(None);
            }
            let l = &self.l;
            if self.check.accept(&|| l.at(), &l.row)? {
                return Ok(Some(&self.l.row));
            }
        }
    }
    fn at(&self) -> String {
        self.l.at()
    }
    fn repeats_dropped(&self) -> usize {
        self.check.repeats
    }
}

/// The error for files that end at different samples: names the first that ended.
fn shape(files: &FrankaFiles, time: bool, present: &[bool], k: usize) -> LogError {
    let others = [Some(&files.q), files.dq.as_ref(), files.tau.as_ref()];
    let mut all = vec![(&files.time, time)];
    all.extend(others.into_iter().flatten().zip(present.iter().copied()));
    let ended = all
        .iter()
        .find(|(_, p)| !p)
        .map(|(f, _)| f.display().to_string())
        .unwrap_or_default();
    LogError::Shape {
        file: files.time.clone(),
        detail: format!(
            "{ended} ends at sample {} while the other files go on",
            k + 1
        ),
    }
}
