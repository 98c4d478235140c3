//! Identification of the dynamic parameters (ftarm-ident) from logs, laid out by the report
//! crate exactly as `ftarm identify` writes it.

use crate::convert::to_py;
use crate::errors::{IdentError as PyIdentError, OrRaise};
use crate::fdi::Log;
use crate::robot::Robot;
use ftarm_ident::identify::{Options, samples_of};
use ftarm_ident::{Columns, IdentError};
use ftarm_log::{NameMap, Table};
use ftarm_report::identify::{NamedLog, identify_outputs};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::{Path, PathBuf};

/// `table` in the robot's joint order: selected by name when every joint of the robot is
/// logged, else taken as it is when the joint counts agree (as `ftarm identify` reads a log).
fn in_robot_order(table: &Table, name: &str, robot: &ftarm_kinematics::Robot) -> PyResult<Table> {
    let names: Vec<&str> = robot
        .chain()
        .joints()
        .iter()
        .map(|j| j.name.as_str())
        .collect();
    if names.iter().all(|n| table.joint_index(n).is_some()) {
        return table
            .select(Path::new(name), &NameMap::new(), &names)
            .or_raise();
    }
    if table.n() != names.len() {
        return Err(PyIdentError::new_err(format!(
            "{name}: {} joints logged, the robot has {}",
            table.n(),
            names.len()
        )));
    }
    Ok(table.clone())
}

/// The logs as named, prepared samples (`role` and their position name them).
fn named(
    logs: &[PyRef<'_, Log>],
    role: &str,
    robot: &ftarm_kinematics::Robot,
    opts: &Options,
) -> PyResult<Vec<NamedLog>> {
    logs.iter()
        .enumerate()
        .map(|(i, log)| {
            let name = format!("{role}#{}", i + 1);
            let table = in_robot_order(log.table(), &name, robot)?;
            let samples = samples_of(&table, &name, &opts.prepare).or_raise()?;
            Ok(NamedLog { name, samples })
        })
        .collect()
}

/// Identifies `robot`'s dynamic parameters from joint-torque `logs` (Logs with q, and a
/// torque input; q̇ where logged): resampled to 1 kHz, a zero-phase Butterworth (order 4,
/// 10 Hz) on q and τ, differentiated, decimated to 100 Hz (Gautier's practice, Khalil &
/// Dombre 2002 §12.6); base parameters by a pivoted QR of the regressor; Gautier's weighted
/// least squares with σ per parameter; the physically consistent fit (Wensing et al. 2017).
/// `validate`: further logs the errors are checked on. `armature`: identify the rotor
/// inertias too. `out`: a folder to write what `ftarm identify` writes (robot.json,
/// report.json, report.md, torque_*.svg), whole or not at all.
///
/// Returns a dict: robot (the identified Robot), report (report.json as a dict: base
/// parameters with least-squares value, σ and consistent value; per-log RMS errors; whether
/// least squares was consistent), headline (the CLI's lines), files (the names, written to
/// `out` if given). Logs are named "#1", …, "validation #1", … in the report.
///
/// No Pinocchio/RTB equivalent (Pinocchio gives the regressor:
/// `computeJointTorqueRegressor`).
#[pyfunction]
#[pyo3(signature = (robot, logs, validate=None, *, armature=false, out=None))]
pub fn identify<'py>(
    py: Python<'py>,
    robot: &Robot,
    logs: Vec<PyRef<'_, Log>>,
    validate: Option<Vec<PyRef<'_, Log>>>,
    armature: bool,
    out: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    if logs.is_empty() {
        return Err(IdentError::Signal {
            reason: "no log to identify from".into(),
        })
        .or_raise();
    }
    let opts = Options {
        columns: Columns {
            armature,
            ..Options::default().columns
        },
        ..Options::default()
    };
    let rs = &robot.robot;
    let fit = named(&logs, "", rs, &opts)?;
    let check = named(&validate.unwrap_or_default(), "validation ", rs, &opts)?;
    let outputs = py
        .detach(|| identify_outputs(rs, &fit, &check, &opts))
        .or_raise()?;
    if let Some(dir) = &out {
        ftarm_report::writer::write_set(dir, &outputs.files).or_raise()?;
    }
    let file = |name: &str| {
        outputs
            .files
            .iter()
            .find(|(f, _)| f == name)
            .map(|(_, b)| String::from_utf8_lossy(b).into_owned())
            .unwrap_or_default()
    };
    let identified = ftarm_kinematics::Robot::from_json_str(&file("robot.json")).or_raise()?;
    let report: serde_json::Value = serde_json::from_str(&file("report.json"))
        .map_err(|e| PyIdentError::new_err(format!("report.json: {e}")))?;
    let d = PyDict::new(py);
    d.set_item("robot", Robot::wrap(identified, None))?;
    d.set_item("report", to_py(py, &report)?)?;
    d.set_item("headline", outputs.headline.clone())?;
    let names: Vec<&str> = outputs.files.iter().map(|(f, _)| f.as_str()).collect();
    d.set_item("files", names)?;
    Ok(d)
}
