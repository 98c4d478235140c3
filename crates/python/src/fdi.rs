//! Fault detection (ftarm-fdi) and the logs it reads (ftarm-log): the voltage-level
//! `VoltageMonitor` of the simulated arm and its replay, the log readers and the campaign
//! runner. The momentum monitor on measured q, q̇, τ (`Monitor`, `replay`) is in
//! [`crate::momentum`].

use crate::arrays::{In, shape_error, vector};
use crate::convert::{from_py, to_py};
use crate::errors::{FdiError as PyFdiError, OrRaise};
use crate::robot::Robot;
use ftarm_control::Arm;
use ftarm_dynamics::Model;
use ftarm_fdi::campaign::{CampaignSpec, NoiseOptions};
use ftarm_fdi::{CampaignSetup, FdiError, MonitorOptions, MonitorSample, RunnerOptions};
use ftarm_log::{Budget, InputKind, Table};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

fn fdi_err(msg: String) -> PyErr {
    PyFdiError::new_err(msg)
}

fn options_of(
    py: Python<'_>,
    model: &Model,
    options: Option<&Bound<'_, PyAny>>,
    noise: &NoiseOptions,
) -> PyResult<MonitorOptions> {
    match options {
        Some(o) => from_py(py, o, |e| fdi_err(format!("invalid monitor options: {e}"))),
        None => MonitorOptions::for_model(model, noise).or_raise(),
    }
}

fn noise_of(py: Python<'_>, noise: Option<&Bound<'_, PyAny>>) -> PyResult<NoiseOptions> {
    noise.map_or(Ok(NoiseOptions::default()), |n| {
        from_py(py, n, |e| fdi_err(format!("invalid noise options: {e}")))
    })
}

/// The paper's voltage-level fault monitor (ftarm-fdi's `Monitor`): fault-torque observer on
/// the actuated model, decision channels (torque and innovation, per joint), persistent
/// alarms and the GLR isolator. It takes the measured positions and the commanded amplifier
/// voltages; for measured q, q̇ and τ use `Monitor` (the momentum observer).
#[pyclass(module = "ftarm")]
pub struct VoltageMonitor {
    inner: ftarm_fdi::Monitor,
    n: usize,
}

#[pymethods]
impl VoltageMonitor {
    /// A monitor of `robot` (actuated) sampled every `dt` [s]. `options` (a dict or JSON
    /// text of MonitorOptions) default to the model's scales, fixed threshold 1,
    /// persistence 2; `noise` ({"quantise": bool, "gaussian_std_rad": σ}) is what the
    /// encoders add.
    #[new]
    #[pyo3(signature = (robot, dt, options=None, noise=None))]
    fn new(
        py: Python<'_>,
        robot: &Robot,
        dt: f64,
        options: Option<&Bound<'_, PyAny>>,
        noise: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let model = robot.model()?;
        let noise = noise_of(py, noise)?;
        let opts = options_of(py, model, options, &noise)?;
        let inner = ftarm_fdi::Monitor::new(model, dt, &noise, &opts).or_raise()?;
        Ok(Self {
            inner,
            n: model.dof(),
        })
    }

    /// Restarts from q̂ = q0 [rad], q̂̇ = qd0 [rad/s], forgetting alarms and diagnoses.
    fn reset(&mut self, q0: In<'_>, qd0: In<'_>) -> PyResult<()> {
        let q0 = vector("q0", &q0, self.n)?;
        let qd0 = vector("qd0", &qd0, self.n)?;
        self.inner.reset(&q0, &qd0).or_raise()
    }

    /// One sample at time `t` [s]: measured positions `y` (n,) [rad], the voltages `v` (n,)
    /// [V] commanded for the coming period, schedule `s` (0 unless the rule is adaptive).
    /// Returns a dict: tau_f, innovation, q_hat, torque_alarm, innovation_alarm, thresholds,
    /// alarm, raised ((channel, time) or None), diagnosis (dict or None).
    #[pyo3(signature = (t, y, v, s=0.0))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
        y: In<'_>,
        v: In<'_>,
        s: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let y = vector("y", &y, self.n)?;
        let v = vector("v", &v, self.n)?;
        let out = self.inner.step(t, &y, &v, s).or_raise()?.clone();
        sample_dict(py, &out)
    }

    /// Every diagnosis so far (dicts: location, alarm_time, time, onset_estimate, magnitude,
    /// glr, runner_up).
    fn diagnoses(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_py(py, &self.inner.diagnoses())
    }

    /// Every alarm raised so far, as (channel, time, first_exceeded): channel j < n is joint
    /// j+1's torque channel, n + j its innovation channel.
    fn events(&self) -> Vec<(usize, f64, f64)> {
        self.inner
            .events()
            .iter()
            .map(|(c, e)| (*c, e.time, e.first_exceeded))
            .collect()
    }

    /// Number of joints n.
    #[getter]
    fn n(&self) -> usize {
        self.n
    }
}

fn sample_dict<'py>(py: Python<'py>, s: &MonitorSample) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let v = |x: &nalgebra::DVector<f64>| x.as_slice().to_vec();
    d.set_item("t", s.t)?;
    d.set_item("tau_f", v(&s.tau_f).into_pyarray(py))?;
    d.set_item("innovation", v(&s.innovation).into_pyarray(py))?;
    d.set_item("q_hat", v(&s.q_hat).into_pyarray(py))?;
    d.set_item("torque_alarm", s.torque_alarm.clone().into_pyarray(py))?;
    d.set_item(
        "innovation_alarm",
        s.innovation_alarm.clone().into_pyarray(py),
    )?;
    d.set_item("torque_threshold", v(&s.torque_threshold).into_pyarray(py))?;
    d.set_item(
        "innovation_threshold",
        v(&s.innovation_threshold).into_pyarray(py),
    )?;
    d.set_item("alarm", s.alarm)?;
    d.set_item("raised", s.raised.map(|(c, e)| (c, e.time)))?;
    d.set_item("diagnosis", s.diagnosis.map(|x| to_py(py, &x)).transpose()?)?;
    Ok(d)
}

/// A log read by one of the readers: time [s], q [rad], q̇ [rad/s] and the input where
/// logged, one row per sample, time strictly increasing.
#[pyclass(frozen, module = "ftarm")]
pub struct Log {
    table: Table,
}

fn table_rows(table: &Table, f: impl Fn(usize) -> Option<Vec<f64>>) -> Option<Vec<f64>> {
    let mut out = Vec::with_capacity(table.len() * table.n());
    for k in 0..table.len() {
        out.extend(f(k)?);
    }
    Some(out)
}

fn rows_py(py: Python<'_>, data: Vec<f64>, t: usize, n: usize) -> PyResult<Py<PyAny>> {
    let a = Array2::from_shape_vec((t, n), data)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    Ok(a.into_pyarray(py).into_any().unbind())
}

impl Log {
    /// The table read.
    pub fn table(&self) -> &Table {
        &self.table
    }
}

#[pymethods]
impl Log {
    /// A log from arrays (e.g. a pandas DataFrame's columns): `t` (T,) [s], `q` (T, n) [rad],
    /// `qd` (T, n) [rad/s] or None, `input` (T, n) or None, in the unit of `input_kind`
    /// ("torque" [N·m], "current" [A], "voltage" [V]); `joints` the n joint names (default
    /// joint1…jointn; the monitor and `identify` need the robot's). Checked as the readers
    /// check a file: finite values, time strictly increasing (an exact repeat is dropped).
    #[staticmethod]
    #[pyo3(signature = (t, q, qd=None, input=None, input_kind="torque", joints=None))]
    fn from_arrays(
        t: In<'_>,
        q: In<'_>,
        qd: Option<In<'_>>,
        input: Option<In<'_>>,
        input_kind: &str,
        joints: Option<Vec<String>>,
    ) -> PyResult<Log> {
        let [len] = *t.shape() else {
            return Err(shape_error("t", "(T,)", t.shape()));
        };
        let t = t.as_array().iter().copied().collect::<Vec<f64>>();
        let n = match (&joints, q.shape()) {
            (Some(j), _) => j.len(),
            (None, [_, w]) => *w,
            (None, s) => return Err(shape_error("q", "(T, n)", s)),
        };
        let want = format!("({len}, {n})");
        let cols = |name: &str, a: &In<'_>| -> PyResult<Vec<f64>> {
            if a.shape() != [len, n] {
                return Err(shape_error(name, &want, a.shape()));
            }
            Ok(a.as_array().iter().copied().collect())
        };
        let q = cols("q", &q)?;
        let qd = qd.map(|a| cols("qd", &a)).transpose()?;
        let inp = input.map(|a| cols("input", &a)).transpose()?;
        let kind = inp.as_ref().map(|_| kind_of(input_kind)).transpose()?;
        let joints = joints.unwrap_or_else(|| (1..=n).map(|j| format!("joint{j}")).collect());
        let mut b = ftarm_log::Builder::new(
            std::path::Path::new("arrays"),
            "t",
            joints,
            qd.is_some(),
            kind,
            Budget::default(),
        );
        b.reserve(len);
        let mut row = ftarm_log::Row::sized(n, qd.is_some(), kind.is_some());
        for k in 0..len {
            let r = k * n..(k + 1) * n;
            row.t = t[k];
            row.q.copy_from_slice(&q[r.clone()]);
            if let Some(v) = &qd {
                row.qd.copy_from_slice(&v[r.clone()]);
            }
            if let Some(v) = &inp {
                row.input.copy_from_slice(&v[r]);
            }
            b.push(&|| format!("sample {k}"), &row).or_raise()?;
        }
        Ok(Log {
            table: b.finish().or_raise()?,
        })
    }

    /// Joint names, in column order.
    #[getter]
    fn joints(&self) -> Vec<String> {
        self.table.joints().to_vec()
    }
    /// Number of joints.
    #[getter]
    fn n(&self) -> usize {
        self.table.n()
    }
    /// Number of samples.
    fn __len__(&self) -> usize {
        self.table.len()
    }
    /// Exact repeats the reader dropped.
    #[getter]
    fn repeats_dropped(&self) -> usize {
        self.table.repeats_dropped()
    }
    /// What the input is: "torque" [N·m], "current" [A], "voltage" [V], or None.
    #[getter]
    fn input_kind(&self) -> Option<&'static str> {
        self.table.input_kind().map(kind_name)
    }
    /// Time (T,) [s].
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        self.table.time().to_vec().into_pyarray(py)
    }
    /// Positions (T, n) [rad].
    #[getter]
    fn q(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let d = table_rows(&self.table, |k| Some(self.table.q(k).to_vec())).unwrap_or_default();
        rows_py(py, d, self.table.len(), self.table.n())
    }
    /// Velocities (T, n) [rad/s], or None when not logged.
    #[getter]
    fn qd(&self, py: Python<'_>) -> PyResult<Option<Py<PyAny>>> {
        table_rows(&self.table, |k| self.table.qd(k).map(<[f64]>::to_vec))
            .map(|d| rows_py(py, d, self.table.len(), self.table.n()))
            .transpose()
    }
    /// The input (T, n) in SI units of `input_kind`, or None when not logged.
    #[getter]
    fn input(&self, py: Python<'_>) -> PyResult<Option<Py<PyAny>>> {
        table_rows(&self.table, |k| self.table.input(k).map(<[f64]>::to_vec))
            .map(|d| rows_py(py, d, self.table.len(), self.table.n()))
            .transpose()
    }
    /// The log as a dict of 1-D arrays, one per column (`t`, `q_<joint>`, `qd_<joint>`,
    /// `input_<joint>`): `pandas.DataFrame(log.to_dict())`.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let t = &self.table;
        d.set_item("t", t.time().to_vec().into_pyarray(py))?;
        for (j, name) in t.joints().iter().enumerate() {
            let col = |f: &dyn Fn(usize) -> Option<f64>| -> Option<Vec<f64>> {
                (0..t.len()).map(f).collect()
            };
            d.set_item(
                format!("q_{name}"),
                col(&|k| Some(t.q(k)[j]))
                    .unwrap_or_default()
                    .into_pyarray(py),
            )?;
            if let Some(c) = col(&|k| t.qd(k).map(|r| r[j])) {
                d.set_item(format!("qd_{name}"), c.into_pyarray(py))?;
            }
            if let Some(c) = col(&|k| t.input(k).map(|r| r[j])) {
                d.set_item(format!("input_{name}"), c.into_pyarray(py))?;
            }
        }
        Ok(d)
    }
    fn __repr__(&self) -> String {
        format!(
            "Log({} samples, joints {}, input {})",
            self.table.len(),
            self.table.joints().join(", "),
            self.input_kind().unwrap_or("none")
        )
    }
}

fn kind_name(k: InputKind) -> &'static str {
    match k {
        InputKind::Torque => "torque",
        InputKind::Current => "current",
        InputKind::Voltage => "voltage",
    }
}

fn kind_of(s: &str) -> PyResult<InputKind> {
    match s {
        "torque" => Ok(InputKind::Torque),
        "current" => Ok(InputKind::Current),
        "voltage" => Ok(InputKind::Voltage),
        _ => Err(pyo3::exceptions::PyValueError::new_err(format!(
            "input kind: expected 'torque', 'current' or 'voltage', got '{s}'"
        ))),
    }
}

fn budget(max_samples: Option<usize>) -> Budget {
    max_samples.map_or_else(Budget::default, |m| Budget { max_samples: m })
}

/// Reads a UR RTDE recording (UR's record.py or ur_rtde's recorder). `input`: None,
/// "target_current", "actual_current" [A], "target_moment" or "actual_current_as_torque"
/// [N·m].
#[pyfunction]
#[pyo3(signature = (path, input=None, max_samples=None))]
pub fn read_rtde(
    py: Python<'_>,
    path: PathBuf,
    input: Option<&str>,
    max_samples: Option<usize>,
) -> PyResult<Log> {
    use ftarm_log::rtde::RtdeInput;
    let input = match input {
        None => RtdeInput::None,
        Some("target_current") => RtdeInput::TargetCurrent,
        Some("actual_current") => RtdeInput::ActualCurrent,
        Some("target_moment") => RtdeInput::TargetMoment,
        Some("actual_current_as_torque") => RtdeInput::ActualCurrentAsTorque,
        Some(o) => {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "input: expected None, 'target_current', 'actual_current', 'target_moment' or 'actual_current_as_torque', got '{o}'"
            )));
        }
    };
    let table = py
        .detach(|| ftarm_log::rtde::read_rtde(&path, input, budget(max_samples)))
        .or_raise()?;
    Ok(Log { table })
}

/// Reads any CSV through a column map (its text form, docs/logs.md: time column and unit, a
/// pattern and unit per signal).
#[pyfunction]
#[pyo3(signature = (path, column_map, max_samples=None))]
pub fn read_csv(
    py: Python<'_>,
    path: PathBuf,
    column_map: &str,
    max_samples: Option<usize>,
) -> PyResult<Log> {
    let map = ftarm_log::columns::ColumnMap::parse(std::path::Path::new("column map"), column_map)
        .or_raise()?;
    let table = py
        .detach(|| ftarm_log::columns::read_csv(&path, &map, budget(max_samples)))
        .or_raise()?;
    Ok(Log { table })
}

/// Reads a Franka RobotState log in Gaz et al.'s layout `{dir}/{prefix}_time.txt`,
/// `_positions`, `_velocity`, `_torques` (tau_J).
#[pyfunction]
#[pyo3(signature = (dir, prefix, max_samples=None))]
pub fn read_franka(
    py: Python<'_>,
    dir: PathBuf,
    prefix: &str,
    max_samples: Option<usize>,
) -> PyResult<Log> {
    let files = ftarm_log::franka::FrankaFiles::gaz(&dir, prefix);
    let table = py
        .detach(|| ftarm_log::franka::read_franka(&files, budget(max_samples)))
        .or_raise()?;
    Ok(Log { table })
}

/// Reads a ROS 2 bag (sqlite3, a .db3 or a bag folder) of sensor_msgs/msg/JointState.
/// `joints`: the model's joints in order (default: the first message's); `effort`: read the
/// effort field as "torque", "current" or "voltage" (the unit is your statement).
#[pyfunction]
#[pyo3(signature = (path, topic=None, joints=None, effort=None, max_samples=None))]
pub fn read_ros2(
    py: Python<'_>,
    path: PathBuf,
    topic: Option<String>,
    joints: Option<Vec<String>>,
    effort: Option<&str>,
    max_samples: Option<usize>,
) -> PyResult<Log> {
    let opts = ftarm_log::ros2::Ros2Options {
        topic,
        joints: joints.unwrap_or_default(),
        names: ftarm_log::NameMap::new(),
        effort: effort.map(kind_of).transpose()?,
        budget: budget(max_samples),
    };
    let table = py
        .detach(|| ftarm_log::ros2::read_ros2(&path, &opts))
        .or_raise()?;
    Ok(Log { table })
}

/// The amplifier voltage [V] for a logged input: itself, current/K, or torque/(N·Kc·K).
fn voltage_of(model: &Model, kind: InputKind, input: &[f64], out: &mut [f64]) {
    for j in 0..input.len() {
        out[j] = match kind {
            InputKind::Voltage => input[j],
            InputKind::Current => {
                input[j] / model.actuator(j).map_or(f64::NAN, |a| a.amplifier_gain)
            }
            InputKind::Torque => input[j] / model.input_gain()[j],
        };
    }
}

/// The sampling period of `t`: its median step, refused when any step is off by more than
/// half of it (the observer is discrete at a fixed period).
fn period_of(t: &[f64]) -> Result<f64, FdiError> {
    let mut d: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    if d.is_empty() {
        return Err(FdiError::Invalid {
            field: "log".into(),
            reason: "needs at least 2 samples".into(),
        });
    }
    d.sort_by(f64::total_cmp);
    let dt = d[d.len() / 2];
    if let Some(k) = t
        .windows(2)
        .position(|w| ((w[1] - w[0]) - dt).abs() > 0.5 * dt)
    {
        return Err(FdiError::Invalid {
            field: "log".into(),
            reason: format!(
                "the step from sample {k} to {} is {} s, the log's period is {dt} s: the monitor needs a fixed period (resample first)",
                k + 1,
                t[k + 1] - t[k]
            ),
        });
    }
    Ok(dt)
}

struct Replayed {
    dt: f64,
    tau_f: Vec<f64>,
    innovation: Vec<f64>,
    torque_alarm: Vec<bool>,
    innovation_alarm: Vec<bool>,
    torque_threshold: Vec<f64>,
    innovation_threshold: Vec<f64>,
    alarm: Vec<bool>,
}

fn run_replay(
    model: &Model,
    table: &Table,
    noise: &NoiseOptions,
    opts: &MonitorOptions,
) -> Result<Replayed, FdiError> {
    let n = model.dof();
    let kind = table.input_kind().ok_or_else(|| FdiError::Invalid {
        field: "log".into(),
        reason: "has no input column (torque, current or voltage): the monitor needs the input"
            .into(),
    })?;
    let dt = period_of(table.time())?;
    let mut mon = ftarm_fdi::Monitor::new(model, dt, noise, opts)?;
    let qd0 = table.qd(0).map_or(vec![0.0; n], <[f64]>::to_vec);
    mon.reset(table.q(0), &qd0)?;
    let t_len = table.len();
    let mut r = Replayed {
        dt,
        tau_f: Vec::with_capacity(t_len * n),
        innovation: Vec::with_capacity(t_len * n),
        torque_alarm: Vec::with_capacity(t_len * n),
        innovation_alarm: Vec::with_capacity(t_len * n),
        torque_threshold: Vec::with_capacity(t_len * n),
        innovation_threshold: Vec::with_capacity(t_len * n),
        alarm: Vec::with_capacity(t_len),
    };
    let mut v = vec![0.0; n];
    let mut s = MonitorSample::zeros(n);
    for k in 0..t_len {
        voltage_of(model, kind, table.input(k).unwrap_or(&[]), &mut v);
        mon.step_into(table.time()[k], table.q(k), &v, 0.0, &mut s)?;
        r.tau_f.extend_from_slice(s.tau_f.as_slice());
        r.innovation.extend_from_slice(s.innovation.as_slice());
        r.torque_alarm.extend_from_slice(&s.torque_alarm);
        r.innovation_alarm.extend_from_slice(&s.innovation_alarm);
        r.torque_threshold
            .extend_from_slice(s.torque_threshold.as_slice());
        r.innovation_threshold
            .extend_from_slice(s.innovation_threshold.as_slice());
        r.alarm.push(s.alarm);
    }
    Ok(r)
}

/// Replays a whole log through the `VoltageMonitor` (GIL released): the logged input is turned into
/// the amplifier voltage by the robot's actuator model (torque/(N·Kc·K), current/K), the
/// period is the log's median step. The log's joints must be the robot's, in order.
/// Returns a dict of arrays (pandas-friendly): t (T,), tau_f, innovation, torque_alarm,
/// innovation_alarm, torque_threshold, innovation_threshold (T, n), alarm (T,), plus dt,
/// diagnoses and events.
#[pyfunction]
#[pyo3(signature = (robot, log, options=None, noise=None))]
pub fn replay_voltage<'py>(
    py: Python<'py>,
    robot: &Robot,
    log: &Log,
    options: Option<&Bound<'_, PyAny>>,
    noise: Option<&Bound<'_, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let model = robot.model()?;
    let table = &log.table;
    let names: Vec<String> = model.joint_names().to_vec();
    if table.joints() != names.as_slice() {
        return Err(fdi_err(format!(
            "invalid log: its joints {:?} are not the robot's {names:?}",
            table.joints()
        )));
    }
    let noise = noise_of(py, noise)?;
    let opts = options_of(py, model, options, &noise)?;
    let r = py
        .detach(|| run_replay(model, table, &noise, &opts))
        .or_raise()?;
    let (t, n) = (table.len(), model.dof());
    let d = PyDict::new(py);
    d.set_item("t", table.time().to_vec().into_pyarray(py))?;
    d.set_item("dt", r.dt)?;
    d.set_item("tau_f", rows_py(py, r.tau_f, t, n)?)?;
    d.set_item("innovation", rows_py(py, r.innovation, t, n)?)?;
    let bools = |v: Vec<bool>| -> PyResult<Py<PyAny>> {
        let a = Array2::from_shape_vec((t, n), v)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
        Ok(a.into_pyarray(py).into_any().unbind())
    };
    d.set_item("torque_alarm", bools(r.torque_alarm)?)?;
    d.set_item("innovation_alarm", bools(r.innovation_alarm)?)?;
    d.set_item("torque_threshold", rows_py(py, r.torque_threshold, t, n)?)?;
    d.set_item(
        "innovation_threshold",
        rows_py(py, r.innovation_threshold, t, n)?,
    )?;
    d.set_item("alarm", r.alarm.into_pyarray(py))?;
    Ok(d)
}

/// Runs (or resumes) a fault-detection campaign (GIL released): `spec` a dict, JSON text or
/// path of a campaign spec (fixtures/campaigns/), on `robot` (actuated), writing
/// `out`/runs.jsonl. Thresholds are calibrated first when the spec asks for it
/// (`calibration.runs` > 0). `jobs` worker threads (default one per core); `progress`
/// prints done/total to stderr. Returns a dict of stats (the campaign summary's figures)
/// and records (one dict per run).
#[pyfunction]
#[pyo3(signature = (robot, spec, out, jobs=None, resume=false, progress=true))]
pub fn campaign<'py>(
    py: Python<'py>,
    robot: &Robot,
    spec: &Bound<'_, PyAny>,
    out: PathBuf,
    jobs: Option<usize>,
    resume: bool,
    progress: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let spec: CampaignSpec = spec_of(py, spec)?;
    let arm = Arm::new(robot.robot.clone()).or_raise()?;
    let limits = CampaignSetup::limits(&arm);
    spec.validate(&limits).or_raise()?;
    ftarm_fdi::runner::check_jobs(jobs).or_raise()?;
    let outcome = py
        .detach(|| -> Result<_, FdiError> {
            let pool = jobs.map(rayon_pool).transpose()?;
            let run = || -> Result<_, FdiError> {
                let mut setup = CampaignSetup::new(&arm, &spec, None)?;
                if spec.calibration.runs > 0 {
                    let (_, monitor) = setup.calibrate(&spec.calibration)?;
                    setup = setup.with_monitor(monitor);
                }
                let opts = RunnerOptions {
                    jobs,
                    resume,
                    shard: None,
                };
                let report = |done: usize, total: usize| {
                    if progress && done > 0 && (done == total || done.is_multiple_of(50)) {
                        eprint!("\rcampaign: {done}/{total}");
                        if done == total {
                            eprintln!();
                        }
                    }
                };
                ftarm_fdi::run_campaign(&spec, &limits, &out, &opts, |r| setup.simulate(r), &report)
            };
            match &pool {
                Some(p) => p.install(run),
                None => run(),
            }
        })
        .or_raise()?;
    let stats = ftarm_fdi::summarise(&outcome.records, spec.deadline_s);
    let d = PyDict::new(py);
    d.set_item("stats", to_py(py, &stats)?)?;
    d.set_item("records", to_py(py, &outcome.records)?)?;
    d.set_item("executed", outcome.executed)?;
    d.set_item("skipped", outcome.skipped)?;
    d.set_item("runs_file", outcome.runs_path.display().to_string())?;
    Ok(d)
}

fn rayon_pool(jobs: usize) -> Result<rayon::ThreadPool, FdiError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| FdiError::Invalid {
            field: "jobs".into(),
            reason: format!("cannot start {jobs} worker threads: {e}"),
        })
}

fn spec_of(py: Python<'_>, spec: &Bound<'_, PyAny>) -> PyResult<CampaignSpec> {
    let json_text = spec
        .extract::<String>()
        .is_ok_and(|s| s.trim_start().starts_with('{'));
    let path = if json_text {
        None
    } else {
        spec.extract::<PathBuf>().ok()
    };
    let Some(path) = path else {
        return from_py(py, spec, |e| fdi_err(format!("campaign spec: {e}")));
    };
    let text = std::fs::read_to_string(&path)
        .map_err(|e| fdi_err(format!("cannot read {}: {e}", path.display())))?;
    serde_json::from_str(&text)
        .map_err(|e| fdi_err(format!("campaign spec {}: {e}", path.display())))
}
