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
use crate::table::{Budget, Builder, InputKind, Row, Table};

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

    /// The next non-empty line's number, or None at the end. `field` is named in errors.
    fn next(&mut self, field: &str) -> Result<Option<f64>, LogError> {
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
            let at = format!("line {}", self.line);
            let v: f64 = text.parse().map_err(|_| LogError::NotANumber {
                file: self.file.clone(),
                at: at.clone(),
                field: field.to_string(),
                text: clip(text),
            })?;
            if !v.is_finite() {
                return Err(LogError::NotFinite {
                    file: self.file.clone(),
                    at,
                    field: field.to_string(),
                    value: v,
                });
            }
            return Ok(Some(v));
        }
    }

    /// 7 values of sample `k`, or None if the file ended exactly before it.
    fn vector(&mut self, field: &str, out: &mut [f64], k: usize) -> Result<Option<()>, LogError> {
        for (j, o) in out.iter_mut().enumerate() {
            match self.next(&format!("{field}[{j}]"))? {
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

/// Reads the files in lockstep, one sample at a time (nothing but the table is held). Every
/// file must hold the same number of samples: one that ends early or runs on is
/// [`LogError::Shape`], naming it. Joints are [`PANDA_JOINTS`].
pub fn read_franka(files: &FrankaFiles, budget: Budget) -> Result<Table, LogError> {
    let mut time = Lines::open(&files.time)?;
    let mut q = Lines::open(&files.q)?;
    let mut dq = files.dq.as_deref().map(Lines::open).transpose()?;
    let mut tau = files.tau.as_deref().map(Lines::open).transpose()?;
    let joints = PANDA_JOINTS.iter().map(|j| (*j).to_string()).collect();
    let kind = tau.as_ref().map(|_| InputKind::Torque);
    let mut b = Builder::new(&files.time, "time", joints, dq.is_some(), kind, budget);
    let mut row = Row::sized(7, dq.is_some(), tau.is_some());
    let tau_name = match files.tau_is {
        FrankaTorque::TauJ => "tau_J",
        FrankaTorque::TauJDesired => "tau_J_d",
    };
    for k in 0.. {
        let t = time.next("time")?;
        let mut present = vec![q.vector("q", &mut row.q, k)?.is_some()];
        if let Some(l) = dq.as_mut() {
            present.push(l.vector("dq", &mut row.qd, k)?.is_some());
        }
        if let Some(l) = tau.as_mut() {
            present.push(l.vector(tau_name, &mut row.input, k)?.is_some());
        }
        match t {
            Some(_) if present.iter().all(|p| *p) => {}
            None if present.iter().all(|p| !*p) => break,
            _ => return Err(shape(files, t.is_some(), &present, k)),
        }
        row.t = t.unwrap_or_default();
        b.push(
            &|| format!("sample {} (time line {})", k + 1, time.line),
            &row,
        )?;
    }
    b.finish()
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
