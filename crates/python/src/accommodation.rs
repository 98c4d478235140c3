//! Accommodation (ftarm-accommodation): the locked-joint IK, and the `Supervisor` of the
//! fault-tolerant loop (detect, cut power and brake, lock, reconfigure, re-plan, resume)
//! stepped from Python over the simulated arm under the control crate's controller.

use crate::arrays::{In, matrix, vector};
use crate::convert::{from_py, to_py};
use crate::errors::OrRaise;
use crate::robot::Robot;
use ftarm_accommodation::supervisor::{ControlLoop, Supervisor as RsSupervisor, SupervisorOptions};
use ftarm_accommodation::{Lock, LockMode, Priority, Target};
use ftarm_accommodation::{LockedIk, LockedIkOptions, LockedIkRequest};
use ftarm_control::{
    Arm, ClosedLoop, DesignOptions, Implementation, LoopOptions, design, operating_point,
};
use ftarm_dynamics::SimOptions;
use ftarm_fdi::{Monitor, MonitorOptions, NoiseOptions};
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion};
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;

fn priority_of(p: &str) -> PyResult<Priority> {
    match p {
        "pose" => Ok(Priority::Pose),
        "position" => Ok(Priority::PositionFirst),
        "orientation" => Ok(Priority::OrientationFirst),
        _ => Err(pyo3::exceptions::PyValueError::new_err(format!(
            "priority: expected 'pose', 'position' or 'orientation', got '{p}'"
        ))),
    }
}

/// A (4, 4) target as a rigid pose (rotation block orthonormalised by its quaternion).
fn target_of(a: &In<'_>) -> PyResult<Isometry3<f64>> {
    let m = matrix("target", a, Some(4), Some(4))?;
    let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    Ok(Isometry3::from_parts(
        Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]),
        rot,
    ))
}

fn lock_of(lock: (usize, f64)) -> PyResult<Lock> {
    match lock {
        (0, _) => Err(pyo3::exceptions::PyValueError::new_err(
            "lock: joints are numbered from 1",
        )),
        (j, angle) => Ok(Lock {
            joint: j - 1,
            angle,
        }),
    }
}

/// Locked-joint inverse kinematics: joint `lock[0]` (1-based) held at `lock[1]` [rad], the
/// other joints solving for the tool pose `target` (4, 4) under `priority` ("pose": the exact
/// pose or AccommodationError; "position" or "orientation" first, the other as close as the
/// freedom left allows). `approach_only` counts only the tool z axis of the orientation.
/// Returns the solution as a dict (q, position_error, orientation_error, met, active_limits,
/// …).
#[pyfunction]
#[pyo3(signature = (robot, target, lock, priority="pose", *, approach_only=false, tolerance=None, start=None))]
pub fn locked_ik<'py>(
    py: Python<'py>,
    robot: &Robot,
    target: In<'_>,
    lock: (usize, f64),
    priority: &str,
    approach_only: bool,
    tolerance: Option<f64>,
    start: Option<In<'_>>,
) -> PyResult<Bound<'py, PyDict>> {
    let pose = target_of(&target)?;
    let mut tgt = Target::from_pose(&pose);
    if approach_only {
        tgt = Target::approach(
            pose.translation.vector,
            nalgebra::Unit::new_normalize(pose.rotation * nalgebra::Vector3::z()),
        );
    }
    let req = LockedIkRequest {
        target: tgt,
        lock: lock_of(lock)?,
        priority: priority_of(priority)?,
        tolerance,
        start: start
            .map(|s| vector("start", &s, robot.dof()))
            .transpose()?,
    };
    let chain = robot.robot.chain();
    let sol = py
        .detach(|| LockedIk::new(chain, LockedIkOptions::default())?.solve(&req))
        .or_raise()?;
    solution_dict(py, &sol)
}

/// The solution as a dict, joints numbered from 1 as everywhere in the Python API.
fn solution_dict<'py>(
    py: Python<'py>,
    sol: &ftarm_accommodation::LockedIkSolution,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("q", sol.q.clone().into_pyarray(py))?;
    d.set_item("position_error", sol.position_error)?;
    d.set_item("orientation_error", sol.orientation_error)?;
    d.set_item("position_met", sol.position_met)?;
    d.set_item("orientation_met", sol.orientation_met)?;
    d.set_item("met", to_py(py, &sol.met)?)?;
    let limits: Vec<(usize, Py<PyAny>, f64)> = sol
        .active_limits
        .iter()
        .map(|l| Ok((l.joint + 1, to_py(py, &l.side)?, l.value)))
        .collect::<PyResult<_>>()?;
    d.set_item("active_limits", limits)?;
    d.set_item("iterations", sol.iterations)?;
    d.set_item("start", to_py(py, &sol.start)?)?;
    d.set_item("starts", sol.starts)?;
    d.set_item("priority", sol.priority.name())?;
    d.set_item("lock", (sol.lock.joint + 1, sol.lock.angle))?;
    Ok(d)
}

/// The fault-tolerant loop of §5 on a simulated arm: the control crate's controller at the
/// operating point `q_e`, the fdi Monitor watching it, `faults` injected into the simulated
/// arm (dicts as in `simulate`), and the Supervisor acting on the first alarm. Call `step()`
/// once per control period (or `run(duration)`).
#[pyclass(module = "ftarm", unsendable)]
pub struct Supervisor {
    sup: RsSupervisor<Monitor>,
    user: ControlLoop,
    dt: f64,
}

#[pymethods]
impl Supervisor {
    /// `lock_mode`: "where_braked" (default) or an angle [rad] to bring the joint back to;
    /// `priority`/`fallback` as in `locked_ik`; `target` (4, 4) the tool pose to keep
    /// (default the pose at q_e); `dt` the control period [s] (default the design's).
    #[new]
    #[pyo3(signature = (robot, q_e, faults=None, *, target=None, lock_mode=None, priority="pose",
                        fallback="position", dt=None, noise=None, monitor_options=None))]
    fn new(
        py: Python<'_>,
        robot: &Robot,
        q_e: In<'_>,
        faults: Option<&Bound<'_, PyAny>>,
        target: Option<In<'_>>,
        lock_mode: Option<f64>,
        priority: &str,
        fallback: &str,
        dt: Option<f64>,
        noise: Option<&Bound<'_, PyAny>>,
        monitor_options: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let n = robot.dof();
        let q_e = vector("q_e", &q_e, n)?;
        let arm = Arm::new(robot.robot.clone()).or_raise()?;
        let op = operating_point::from_joints(&arm, &q_e).or_raise()?;
        let mut dopts = DesignOptions::default();
        if let Some(dt) = dt {
            dopts.dt = dt;
        }
        let d = design(&arm, &op, &dopts).or_raise()?;
        let noise: NoiseOptions = match noise {
            Some(x) => from_py(py, x, |e| {
                crate::errors::FdiError::new_err(format!("invalid noise options: {e}"))
            })?,
            None => NoiseOptions::default(),
        };
        let loop_opts = LoopOptions {
            implementation: Implementation::Discrete,
            sim: SimOptions {
                quantize_encoders: noise.quantise,
                ..SimOptions::default()
            },
            faults: crate::dynamics::faults_of(py, faults)?,
        };
        let cl = ClosedLoop::new(d, arm.model().clone(), &q_e, &loop_opts).or_raise()?;
        let dt = cl.dt();
        let user = ControlLoop::new(cl, &q_e);
        let model = arm.model().clone();
        let mopts: MonitorOptions = match monitor_options {
            Some(x) => from_py(py, x, |e| {
                crate::errors::FdiError::new_err(format!("invalid monitor options: {e}"))
            })?,
            None => MonitorOptions::for_model_at(&model, &noise, dt).or_raise()?,
        };
        let mut monitor = Monitor::new(&model, dt, &noise, &mopts).or_raise()?;
        monitor.reset(&q_e, &vec![0.0; n]).or_raise()?;
        let pose = match target {
            Some(t) => target_of(&t)?,
            None => robot.robot.chain().forward(&q_e).or_raise()?,
        };
        let opts = SupervisorOptions {
            lock_mode: lock_mode
                .map_or(LockMode::WhereBraked, |angle| LockMode::Original { angle }),
            priority: priority_of(priority)?,
            fallback: priority_of(fallback)?,
            design: dopts,
            ..SupervisorOptions::default()
        };
        let sup = RsSupervisor::new(&robot.robot, Target::from_pose(&pose), dt, monitor, opts)
            .or_raise()?;
        Ok(Self { sup, user, dt })
    }

    /// One control period: returns a dict of t, mode, q_ref, v_command, alarm.
    fn step<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let tick = self.sup.step(&mut self.user).or_raise()?;
        let d = PyDict::new(py);
        d.set_item("t", tick.t)?;
        d.set_item("mode", to_py(py, &tick.mode)?)?;
        d.set_item("q_ref", tick.q_ref.clone().into_pyarray(py))?;
        d.set_item("v_command", tick.v_command.clone().into_pyarray(py))?;
        d.set_item("alarm", tick.alarm)?;
        Ok(d)
    }

    /// Steps for `duration` [s] (or until the arm has arrived at the alternative
    /// configuration when `until_arrived`); returns the number of periods run.
    #[pyo3(signature = (duration, until_arrived=true))]
    fn run(&mut self, duration: f64, until_arrived: bool) -> PyResult<usize> {
        let steps = (duration / self.dt).ceil().max(0.0) as usize;
        for k in 0..steps {
            self.sup.step(&mut self.user).or_raise()?;
            if until_arrived && self.sup.events().iter().any(|e| e.name() == "arrived") {
                return Ok(k + 1);
            }
        }
        Ok(steps)
    }

    /// The control period [s].
    #[getter]
    fn dt(&self) -> f64 {
        self.dt
    }

    /// The current mode ("monitoring", "braking", …).
    #[getter]
    fn mode(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_py(py, &self.sup.mode())
    }

    /// Every transition so far, as dicts with "event" and "t" (and its details).
    fn events(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_py(py, &self.sup.events())
    }

    /// The locked joint as (joint (1-based), angle [rad]), or None.
    #[getter]
    fn locked(&self) -> Option<(usize, f64)> {
        self.sup.locked().map(|l| (l.joint + 1, l.angle))
    }

    /// The re-plan, once made: the alternative configuration q (n,), whether the pose was
    /// reached, the priority used and the trajectory's start [s]; None before.
    fn plan<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(p) = self.sup.plan() else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("q", p.accommodated.solution.q.clone().into_pyarray(py))?;
        d.set_item("pose_reached", p.accommodated.pose_reached)?;
        d.set_item("priority", p.accommodated.priority.name())?;
        d.set_item("position_error", p.accommodated.solution.position_error)?;
        d.set_item(
            "orientation_error",
            p.accommodated.solution.orientation_error,
        )?;
        d.set_item("start", p.start)?;
        d.set_item("reduced_poles", p.reduced_poles.clone())?;
        Ok(Some(d))
    }
}
