//! The online momentum monitor of ftarm-fdi ([`ftarm_fdi::MomentumMonitor`]: De Luca & Mattone
//! 2003's generalized-momentum residual and the encoder-consistency channel, fixed thresholds
//! with persistence) on measured q, q̇ and τ: sample by sample (`Monitor.step(q, qd, tau)`)
//! or over a whole log (`replay`), as the `ftarm monitor` command runs it.

use crate::arrays::{In, vector};
use crate::convert::from_py;
use crate::errors::{FdiError as PyFdiError, OrRaise};
use crate::fdi::Log;
use crate::robot::Robot;
use ftarm_dynamics::{Model, TorqueModel};
use ftarm_fdi::momentum::{DEFAULT_ENCODER_HORIZON_S, DEFAULT_GAIN_PER_S};
use ftarm_fdi::{
    FdiError, InputHold, InputLevel, MomentumAlarm, MomentumChannel, MomentumMonitor,
    MomentumObserver, MomentumOptions, MomentumThresholds, ReplaySample,
};
use ftarm_log::{InputKind, Table};
use numpy::IntoPyArray;
use numpy::ndarray::Array2;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;
use std::sync::Arc;

fn fdi_err(msg: String) -> PyErr {
    PyFdiError::new_err(msg)
}

/// The level named `s`.
fn level_named(s: &str) -> PyResult<InputLevel> {
    match s {
        "torque" => Ok(InputLevel::Torque),
        "current" => Ok(InputLevel::Current),
        "voltage" => Ok(InputLevel::Voltage),
        _ => Err(pyo3::exceptions::PyValueError::new_err(format!(
            "input: expected 'torque', 'current' or 'voltage', got '{s}'"
        ))),
    }
}

fn level_of(kind: InputKind) -> InputLevel {
    match kind {
        InputKind::Torque => InputLevel::Torque,
        InputKind::Current => InputLevel::Current,
        InputKind::Voltage => InputLevel::Voltage,
    }
}

fn level_name(level: InputLevel) -> &'static str {
    match level {
        InputLevel::Torque => "torque",
        InputLevel::Current => "current",
        InputLevel::Voltage => "voltage",
    }
}

/// The joint side: a torque-model file (JSON or a URDF's `<dynamics>`), else the robot file's
/// actuators, else none (the rigid body alone), as the `monitor` command picks it.
fn torque_model_of(model: &Model, path: Option<PathBuf>) -> PyResult<TorqueModel> {
    match path {
        Some(p) => TorqueModel::from_file(model, &p)
            .map_err(|e| fdi_err(format!("torque model {}: {e}", p.display()))),
        None if model.is_actuated() => TorqueModel::from_actuators(model).or_raise(),
        None => Ok(TorqueModel::rigid(model.dof())),
    }
}

/// The observer's tunables and the monitor's thresholds, as given from Python.
#[derive(Default)]
pub struct Settings {
    gain_per_s: Option<Vec<f64>>,
    encoder_horizon_s: Option<f64>,
    input_hold: Option<InputHold>,
    persistence: Option<usize>,
}

impl Settings {
    fn new(
        n: usize,
        gain_per_s: Option<&Bound<'_, PyAny>>,
        encoder_horizon_s: Option<f64>,
        input_hold: Option<&str>,
        persistence: Option<usize>,
    ) -> PyResult<Self> {
        let gain_per_s = match gain_per_s {
            None => None,
            Some(g) => Some(match g.extract::<f64>() {
                Ok(k) => vec![k; n],
                Err(_) => {
                    let a: In<'_> = g.extract()?;
                    vector("gain_per_s", &a, n)?
                }
            }),
        };
        let input_hold = match input_hold {
            None => None,
            Some("linear") => Some(InputHold::Linear),
            Some("zero_order") => Some(InputHold::ZeroOrder),
            Some(o) => {
                return Err(pyo3::exceptions::PyValueError::new_err(format!(
                    "input_hold: expected 'linear' or 'zero_order', got '{o}'"
                )));
            }
        };
        Ok(Self {
            gain_per_s,
            encoder_horizon_s,
            input_hold,
            persistence,
        })
    }

    /// Observer options: the thresholds file's when it has them, else these (defaults 50 /s,
    /// 20 ms, linear).
    fn options(&self, n: usize, file: Option<&MomentumThresholds>) -> MomentumOptions {
        if let Some(th) = file {
            return th.observer.clone();
        }
        MomentumOptions {
            gain_per_s: self
                .gain_per_s
                .clone()
                .unwrap_or_else(|| vec![DEFAULT_GAIN_PER_S; n]),
            encoder_horizon_s: self.encoder_horizon_s.unwrap_or(DEFAULT_ENCODER_HORIZON_S),
            input_hold: self.input_hold.unwrap_or_default(),
        }
    }
}

/// Thresholds as given: a thresholds file (path, or its JSON as a dict) from `ftarm monitor
/// calibrate`, or 2n values (torque channels [N·m] then encoder channels [rad]).
// One value per constructor call: the variants' sizes cost nothing worth an indirection.
#[allow(clippy::large_enum_variant)]
enum Thresholds {
    File(MomentumThresholds),
    Values(Vec<f64>),
}

fn thresholds_of(
    py: Python<'_>,
    obj: Option<&Bound<'_, PyAny>>,
    model: &Model,
    level: InputLevel,
) -> PyResult<Option<Thresholds>> {
    let Some(obj) = obj else { return Ok(None) };
    let n = model.dof();
    let file = if obj.is_instance_of::<PyDict>() {
        let th: MomentumThresholds =
            from_py(py, obj, |e| fdi_err(format!("invalid thresholds: {e}")))?;
        th.validate().or_raise()?;
        ("thresholds".to_string(), th)
    } else if let Ok(path) = obj.extract::<PathBuf>() {
        let th = MomentumThresholds::read(&path)
            .map_err(|e| fdi_err(format!("thresholds {}: {e}", path.display())))?;
        (format!("thresholds {}", path.display()), th)
    } else {
        let a: In<'_> = obj.extract()?;
        return Ok(Some(Thresholds::Values(vector("thresholds", &a, 2 * n)?)));
    };
    let (what, th) = file;
    let joints = model.joint_names();
    if th.joints != joints {
        return Err(fdi_err(format!(
            "{what}: its joints [{}] are not the model's [{}]",
            th.joints.join(", "),
            joints.join(", ")
        )));
    }
    if th.input != level {
        return Err(fdi_err(format!(
            "{what}: calibrated on {:?} inputs, but the monitor's input is a {level:?}",
            th.input
        )));
    }
    Ok(Some(Thresholds::File(th)))
}

/// The observer alone (no thresholds: residuals only) or the whole monitor.
// One per Python `Monitor`: the variants' sizes cost nothing worth a further indirection.
#[allow(clippy::large_enum_variant)]
enum Inner {
    Observer(MomentumObserver),
    Monitor(Box<MomentumMonitor>),
}

impl Inner {
    fn build(
        model: &Arc<Model>,
        torque: TorqueModel,
        level: InputLevel,
        settings: &Settings,
        th: Option<Thresholds>,
    ) -> PyResult<Self> {
        let n = model.dof();
        let file = match &th {
            Some(Thresholds::File(t)) => Some(t),
            _ => None,
        };
        let opts = settings.options(n, file);
        let obs = MomentumObserver::new(model.clone(), torque, level, &opts).or_raise()?;
        let (channels, persistence) = match th {
            None => return Ok(Inner::Observer(obs)),
            Some(Thresholds::File(t)) => {
                (t.channels(), settings.persistence.unwrap_or(t.persistence))
            }
            Some(Thresholds::Values(v)) => (v, settings.persistence.unwrap_or(3)),
        };
        let mon = MomentumMonitor::new(obs, &channels, persistence).or_raise()?;
        Ok(Inner::Monitor(Box::new(mon)))
    }

    fn observer(&self) -> &MomentumObserver {
        match self {
            Inner::Observer(o) => o,
            Inner::Monitor(m) => m.observer(),
        }
    }

    /// One sample: whether an alarm is up, and every alarm raised at it.
    fn step(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        u: &[f64],
        raised: &mut Vec<MomentumAlarm>,
    ) -> Result<bool, FdiError> {
        match self {
            Inner::Observer(o) => {
                o.step(t, q, qd, u)?;
                Ok(false)
            }
            Inner::Monitor(m) => {
                let d = m.step(t, q, qd, u)?;
                raised_alarms(m, raised);
                Ok(d.alarm_up)
            }
        }
    }

    fn reset(&mut self) {
        match self {
            Inner::Observer(o) => o.reset(),
            Inner::Monitor(m) => m.reset(),
        }
    }

    fn thresholds(&self) -> Option<Vec<f64>> {
        match self {
            Inner::Observer(_) => None,
            Inner::Monitor(m) => Some(m.thresholds().to_vec()),
        }
    }
}

/// Every channel's alarm raised at the monitor's last sample.
fn raised_alarms(m: &MomentumMonitor, out: &mut Vec<MomentumAlarm>) {
    let obs = m.observer();
    let n = obs.dof();
    let h = m.thresholds();
    for (c, o) in m.channel_outputs().iter().enumerate() {
        if let Some(e) = o.raised {
            let (joint, channel, x) = if c < n {
                (c, MomentumChannel::Torque, obs.residual()[c])
            } else {
                (c - n, MomentumChannel::Encoder, obs.encoder()[c - n])
            };
            out.push(MomentumAlarm {
                time: e.time,
                first_exceeded: e.first_exceeded,
                joint,
                channel,
                ratio: x.abs() / h[c],
            });
        }
    }
}

/// An alarm as a dict; `joint` numbered from 1, as everywhere a joint is named.
fn alarm_dict<'py>(
    py: Python<'py>,
    a: &MomentumAlarm,
    names: &[String],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("time", a.time)?;
    d.set_item("first_exceeded", a.first_exceeded)?;
    d.set_item("joint", a.joint + 1)?;
    d.set_item("joint_name", &names[a.joint])?;
    let channel = match a.channel {
        MomentumChannel::Torque => "torque",
        MomentumChannel::Encoder => "encoder",
    };
    d.set_item("channel", channel)?;
    d.set_item("ratio", a.ratio)?;
    Ok(d)
}

fn alarm_list<'py>(
    py: Python<'py>,
    alarms: &[MomentumAlarm],
    names: &[String],
) -> PyResult<Bound<'py, PyList>> {
    let items = alarms
        .iter()
        .map(|a| alarm_dict(py, a, names))
        .collect::<PyResult<Vec<_>>>()?;
    PyList::new(py, items)
}

/// The online fault monitor on measured joint signals: the generalized-momentum residual r
/// (a first-order estimate of the torque on each joint the model does not explain: an
/// actuator fault, a collision, a model error; De Luca & Mattone 2003) and the
/// encoder-consistency channel e (q against the integrated q̇), each against its threshold
/// with persistence. ftarm-fdi's `MomentumMonitor`, what `ftarm monitor` runs.
///
/// No Pinocchio/RTB equivalent (Pinocchio gives the terms: `computeCoriolisMatrix`,
/// `computeGeneralizedGravity`, `crba`).
#[pyclass(module = "ftarm")]
pub struct Monitor {
    inner: Inner,
    n: usize,
    names: Vec<String>,
    dt: Option<f64>,
    last_t: Option<f64>,
    alarms: Vec<MomentumAlarm>,
    raised: Vec<MomentumAlarm>,
}

#[pymethods]
impl Monitor {
    /// A monitor of `robot`. `thresholds`: a thresholds file from `ftarm monitor calibrate`
    /// (a path, or its JSON as a dict: its observer gains and persistence are used), 2n values
    /// (torque thresholds [N·m] for joints 1…n, then encoder thresholds [rad]), or None
    /// (residuals only, never an alarm). `input`: what `tau` is ("torque" [N·m], "current"
    /// [A] through the torque model's drive gains, "voltage" [V] through the actuators).
    /// `torque_model`: friction, armature, drive gains (a torque-model JSON or URDF; default
    /// the robot file's actuators, else none). `gain_per_s` K [1/s] (a number or n values,
    /// default 50), `encoder_horizon_s` (default 0.02), `input_hold` ("linear" or
    /// "zero_order"), `persistence` (samples, default the file's or 3). `dt` [s]: the period
    /// when `step` is called without `t`.
    #[new]
    #[pyo3(signature = (robot, thresholds=None, *, input="torque", torque_model=None,
        gain_per_s=None, encoder_horizon_s=None, input_hold=None, persistence=None, dt=None))]
    fn new(
        py: Python<'_>,
        robot: &Robot,
        thresholds: Option<&Bound<'_, PyAny>>,
        input: &str,
        torque_model: Option<PathBuf>,
        gain_per_s: Option<&Bound<'_, PyAny>>,
        encoder_horizon_s: Option<f64>,
        input_hold: Option<&str>,
        persistence: Option<usize>,
        dt: Option<f64>,
    ) -> PyResult<Self> {
        let model = robot.model()?;
        let n = model.dof();
        let level = level_named(input)?;
        if let Some(d) = dt
            && !(d.is_finite() && d > 0.0)
        {
            return Err(fdi_err(format!(
                "invalid dt: {d} s is not a finite period > 0"
            )));
        }
        let settings = Settings::new(n, gain_per_s, encoder_horizon_s, input_hold, persistence)?;
        let torque = torque_model_of(model, torque_model)?;
        let th = thresholds_of(py, thresholds, model, level)?;
        let inner = Inner::build(model, torque, level, &settings, th)?;
        Ok(Self {
            inner,
            n,
            names: model.joint_names().to_vec(),
            dt,
            last_t: None,
            alarms: Vec::new(),
            raised: Vec::new(),
        })
    }

    /// One sample: positions `q` [rad], velocities `qd` [rad/s] and the input `tau` (n,) in
    /// the monitor's unit, at time `t` [s] (default: the last sample's time + `dt`, the first
    /// at 0). The first sample (and the first after `reset`) starts the observer: r = 0 there.
    /// Returns a dict: t, residual (n,) [N·m], encoder (n,) [rad], alarm (whether any channel's
    /// alarm is up), raised (the alarms raised at this sample: a list of dicts with time,
    /// first_exceeded, joint (from 1), joint_name, channel ("torque"/"encoder"), ratio).
    #[pyo3(signature = (q, qd, tau, t=None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        q: In<'_>,
        qd: In<'_>,
        tau: In<'_>,
        t: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let q = vector("q", &q, self.n)?;
        let qd = vector("qd", &qd, self.n)?;
        let tau = vector("tau", &tau, self.n)?;
        let t = match (t, self.last_t, self.dt) {
            (Some(t), _, _) => t,
            (None, None, Some(_)) => 0.0,
            (None, Some(t0), Some(dt)) => t0 + dt,
            (None, _, None) => {
                return Err(fdi_err(
                    "step: give the sample's time t, or the period dt when building the Monitor"
                        .into(),
                ));
            }
        };
        self.raised.clear();
        let alarm = self
            .inner
            .step(t, &q, &qd, &tau, &mut self.raised)
            .or_raise()?;
        self.last_t = Some(t);
        self.alarms.extend_from_slice(&self.raised);
        let obs = self.inner.observer();
        let d = PyDict::new(py);
        d.set_item("t", t)?;
        d.set_item("residual", obs.residual().to_vec().into_pyarray(py))?;
        d.set_item("encoder", obs.encoder().to_vec().into_pyarray(py))?;
        d.set_item("alarm", alarm)?;
        d.set_item("raised", alarm_list(py, &self.raised, &self.names)?)?;
        Ok(d)
    }

    /// Forgets the past: the next sample starts the observer again; the alarms are cleared.
    fn reset(&mut self) {
        self.inner.reset();
        self.last_t = None;
        self.alarms.clear();
    }

    /// Every alarm raised since the start (or the last `reset`), in time order (dicts as in
    /// `step`'s `raised`).
    fn alarms<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        alarm_list(py, &self.alarms, &self.names)
    }

    /// The 2n thresholds (torque channels then encoder channels), or None (residuals only).
    #[getter]
    fn thresholds<'py>(&self, py: Python<'py>) -> Option<Bound<'py, numpy::PyArray1<f64>>> {
        self.inner.thresholds().map(|v| v.into_pyarray(py))
    }

    /// The observer's options: gain_per_s, encoder_horizon_s, input_hold.
    fn options(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        crate::convert::to_py(py, &self.inner.observer().options())
    }

    /// What `tau` is: "torque", "current" or "voltage".
    #[getter]
    fn input(&self) -> &'static str {
        level_name(self.inner.observer().level())
    }

    /// Number of joints n.
    #[getter]
    fn n(&self) -> usize {
        self.n
    }
}

/// Per-sample columns of a replay.
struct Columns {
    residual: Vec<f64>,
    encoder: Vec<f64>,
    alarm: Vec<bool>,
}

/// A replay's columns, its alarms, and its peaks per channel (with thresholds only).
type Replayed = (Columns, Vec<MomentumAlarm>, Option<[Vec<f64>; 2]>);

/// Replays `table` from a fresh state: with thresholds through ftarm-fdi's `replay` (its
/// checks, its alarms and peaks), without through the observer alone.
fn run_replay(inner: &mut Inner, table: &Table) -> Result<Replayed, FdiError> {
    let (t, n) = (table.len(), table.n());
    let mut cols = Columns {
        residual: Vec::with_capacity(t * n),
        encoder: Vec::with_capacity(t * n),
        alarm: Vec::with_capacity(t),
    };
    match inner {
        Inner::Monitor(mon) => {
            let summary = ftarm_fdi::replay(table, mon, &mut |s: &ReplaySample<'_>| {
                cols.residual.extend_from_slice(s.residual);
                cols.encoder.extend_from_slice(s.encoder);
                cols.alarm.push(s.decision.alarm_up);
            })?;
            let peaks = [summary.peak_torque_ratio, summary.peak_encoder_ratio];
            Ok((cols, summary.alarms, Some(peaks)))
        }
        Inner::Observer(obs) => {
            ftarm_fdi::replay::check_table(table, obs)?;
            obs.reset();
            for k in 0..t {
                let (qd, u) = (table.qd(k).unwrap_or(&[]), table.input(k).unwrap_or(&[]));
                obs.step(table.time()[k], table.q(k), qd, u)
                    .map_err(|e| FdiError::Invalid {
                        field: format!("log row {k}"),
                        reason: e.to_string(),
                    })?;
                cols.residual.extend_from_slice(obs.residual());
                cols.encoder.extend_from_slice(obs.encoder());
                cols.alarm.push(false);
            }
            Ok((cols, Vec::new(), None))
        }
    }
}

fn rows_py<T: numpy::Element>(
    py: Python<'_>,
    data: Vec<T>,
    t: usize,
    n: usize,
) -> PyResult<Py<PyAny>> {
    let a = Array2::from_shape_vec((t, n), data)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    Ok(a.into_pyarray(py).into_any().unbind())
}

/// Replays a whole log through the momentum `Monitor` (GIL released), as `ftarm monitor`
/// does: the log's joints must be the robot's in order, with q̇ and an input logged; the
/// input's kind (torque, current, voltage) is the monitor's unless `input` says otherwise.
/// `thresholds` and the keywords as for `Monitor`. Returns a dict of arrays (pandas-friendly:
/// `pandas.DataFrame({k: v for k, v in r.items() if np.ndim(v) == 1})`): t (T,), residual
/// (T, n) [N·m], encoder (T, n) [rad], alarm (T,) (any alarm up), plus alarms (list of dicts,
/// as `Monitor.alarms()`), thresholds (2n,) or None, and peak_torque_ratio,
/// peak_encoder_ratio (n,) (largest |r|/threshold, |e|/threshold) or None.
#[pyfunction]
#[pyo3(signature = (robot, log, thresholds=None, *, input=None, torque_model=None,
    gain_per_s=None, encoder_horizon_s=None, input_hold=None, persistence=None))]
pub fn replay<'py>(
    py: Python<'py>,
    robot: &Robot,
    log: &Log,
    thresholds: Option<&Bound<'_, PyAny>>,
    input: Option<&str>,
    torque_model: Option<PathBuf>,
    gain_per_s: Option<&Bound<'_, PyAny>>,
    encoder_horizon_s: Option<f64>,
    input_hold: Option<&str>,
    persistence: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let model = robot.model()?;
    let table = log.table();
    let level = match (input, table.input_kind()) {
        (Some(s), _) => level_named(s)?,
        (None, Some(k)) => level_of(k),
        (None, None) => {
            return Err(fdi_err(
                "invalid log input: the log has no input (torque, current or voltage)".into(),
            ));
        }
    };
    let settings = Settings::new(
        model.dof(),
        gain_per_s,
        encoder_horizon_s,
        input_hold,
        persistence,
    )?;
    let torque = torque_model_of(model, torque_model)?;
    let th = thresholds_of(py, thresholds, model, level)?;
    let mut inner = Inner::build(model, torque, level, &settings, th)?;
    let (cols, alarms, peaks) = py.detach(|| run_replay(&mut inner, table)).or_raise()?;
    let (t, n) = (table.len(), table.n());
    let names = model.joint_names();
    let d = PyDict::new(py);
    d.set_item("t", table.time().to_vec().into_pyarray(py))?;
    d.set_item("residual", rows_py(py, cols.residual, t, n)?)?;
    d.set_item("encoder", rows_py(py, cols.encoder, t, n)?)?;
    d.set_item("alarm", cols.alarm.into_pyarray(py))?;
    d.set_item("alarms", alarm_list(py, &alarms, names)?)?;
    d.set_item("thresholds", inner.thresholds().map(|v| v.into_pyarray(py)))?;
    let [pt, pe] = peaks.map_or([None, None], |[a, b]| [Some(a), Some(b)]);
    d.set_item("peak_torque_ratio", pt.map(|v| v.into_pyarray(py)))?;
    d.set_item("peak_encoder_ratio", pe.map(|v| v.into_pyarray(py)))?;
    Ok(d)
}
