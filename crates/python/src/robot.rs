//! `ftarm.Robot`: loading (robot file, URDF, DH) and the kinematics (fk, jacobian, ik,
//! workspace) of ftarm-kinematics.

use crate::arrays::{self, In, out_mats, rows, shape_error};
use crate::errors::{DynamicsError, KinematicsError as PyKinematicsError, OrRaise};
use ftarm_dynamics::{Data, Model};
use ftarm_kinematics::numeric_ik::{self, IkData};
use ftarm_kinematics::workspace::{self, Lock, Sampling, WorkspaceOptions};
use ftarm_kinematics::{
    ChainSelection, ClosedIkSolutions, IkOptions, ImportSummary, Sirts5r, TaskAxes,
};
use nalgebra::{Isometry3, Matrix3, Matrix4, Rotation3, Translation3, UnitQuaternion, Vector3};
use numpy::IntoPyArray;
use numpy::ndarray::Array2;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde_json::json;
use std::sync::{Arc, Mutex};

/// A robot: its chain (kinematics) and, when the file gives link inertias, its dynamics model.
#[pyclass(frozen, module = "ftarm")]
pub struct Robot {
    /// The validated robot.
    pub robot: ftarm_kinematics::Robot,
    /// The dynamics model, or why there is none (the crate's message).
    pub model: Result<Arc<Model>, String>,
    /// Scratch of the dynamics recursions, reused call after call.
    pub data: Mutex<Option<Data>>,
    /// What a URDF import welded and lumped.
    pub import: Option<ImportSummary>,
}

impl Robot {
    /// Wraps a validated robot.
    pub fn wrap(robot: ftarm_kinematics::Robot, import: Option<ImportSummary>) -> Self {
        let model = Model::new(&robot).map(Arc::new).map_err(|e| e.to_string());
        let data = Mutex::new(model.as_ref().ok().map(|m| Data::new(m)));
        Self {
            robot,
            model,
            data,
            import,
        }
    }

    /// The dynamics model, or the DynamicsError saying why there is none.
    pub fn model(&self) -> PyResult<&Arc<Model>> {
        self.model
            .as_ref()
            .map_err(|e| DynamicsError::new_err(e.clone()))
    }

    /// Runs `f` on the model and the shared scratch.
    pub fn with_data<T>(&self, f: impl FnOnce(&Model, &mut Data) -> T) -> PyResult<T> {
        let model = self.model()?;
        let mut guard = self
            .data
            .lock()
            .map_err(|_| pyo3::exceptions::PyRuntimeError::new_err("robot scratch poisoned"))?;
        let data = guard.get_or_insert_with(|| Data::new(model));
        Ok(f(model, data))
    }

    /// The number of joints n.
    pub fn dof(&self) -> usize {
        self.robot.dof()
    }
}

/// The robot at `path`; an error is the CLI's line, `{load_label}: {error}`.
fn load(path: &str, tip: Option<String>, base: Option<String>) -> PyResult<Robot> {
    let loaded = ftarm_kinematics::load(path, &ChainSelection { base, tip }).map_err(|e| {
        let label = ftarm_kinematics::load_label(path.as_ref());
        PyKinematicsError::new_err(format!("{label}: {e}"))
    })?;
    Ok(Robot::wrap(loaded.robot, loaded.import))
}

/// A 4×4 homogeneous matrix as a rigid pose; errors name `name`.
fn pose_of(name: &str, m: &Matrix4<f64>) -> PyResult<Isometry3<f64>> {
    let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
    if !m.iter().all(|v| v.is_finite()) {
        return Err(PyKinematicsError::new_err(format!(
            "invalid target: {name} holds a non-finite value"
        )));
    }
    let err = (r.transpose() * r - Matrix3::identity()).amax();
    if err > 1e-6 || r.determinant() < 0.0 {
        return Err(PyKinematicsError::new_err(format!(
            "invalid target: the rotation block of {name} is not a rotation (‖RᵀR − I‖max = {err:.3e})"
        )));
    }
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    let t = Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]);
    Ok(Isometry3::from_parts(t, rot))
}

fn task_of(task: &str) -> PyResult<TaskAxes> {
    match task {
        "pose" => Ok(TaskAxes::Pose),
        "position" => Ok(TaskAxes::Position),
        "position_axis" => Ok(TaskAxes::PositionAndAxis(Vector3::z_axis())),
        _ => Err(pyo3::exceptions::PyValueError::new_err(format!(
            "task: expected 'pose', 'position' or 'position_axis', got '{task}'"
        ))),
    }
}

/// The closed-form solution to return: the paper's choice within limits, else the first within
/// limits; none within limits is the crate's honest failure, named.
fn pick_closed(sols: &ClosedIkSolutions) -> PyResult<Vec<f64>> {
    let within: Vec<_> = sols.within_limits().collect();
    if let Some(s) = within.iter().find(|s| s.paper_choice).or(within.first()) {
        return Ok(s.q.to_vec());
    }
    let v: Vec<Vec<usize>> = sols
        .solutions
        .iter()
        .map(|s| s.violations.iter().map(|j| j + 1).collect())
        .collect();
    Err(PyKinematicsError::new_err(format!(
        "target unreachable: none of the {} closed-form solutions lies within the joint limits (joints outside, per solution: {v:?})",
        sols.solutions.len()
    )))
}

fn robot_dict<'py>(py: Python<'py>, r: &Robot) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("name", r.robot.name())?;
    d.set_item("n", r.dof())?;
    d.set_item("joints", r.names())?;
    Ok(d)
}

#[pymethods]
impl Robot {
    /// Loads a robot file (ftarm JSON listing its joints, or over a URDF) or a `.urdf`.
    ///
    /// Raises KinematicsError with the crate's one-line message (the CLI's) on a bad file.
    #[staticmethod]
    fn from_file(path: std::path::PathBuf) -> PyResult<Self> {
        load(&path.to_string_lossy(), None, None)
    }

    /// Loads the chain `base` → `tip` of a URDF (defaults: the root, and the only leaf reached
    /// through the most revolute joints); off-chain joints are welded at 0.
    ///
    /// Pinocchio: `buildModelFromUrdf` + `buildReducedModel`; RTB: `ERobot.URDF`.
    #[staticmethod]
    #[pyo3(signature = (path, tip=None, base=None))]
    fn from_urdf(
        path: std::path::PathBuf,
        tip: Option<String>,
        base: Option<String>,
    ) -> PyResult<Self> {
        load(&path.to_string_lossy(), tip, base)
    }

    /// Parses a robot file given as JSON text (the format of `Robot.to_json`).
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        let robot = ftarm_kinematics::Robot::from_json_str(text).or_raise()?;
        Ok(Robot::wrap(robot, None))
    }

    /// A robot from Denavit–Hartenberg parameters (lengths [m], angles [rad]).
    ///
    /// Standard (distal) DH, T = Rz(θ+offset)·Tz(d)·Tx(a)·Rx(α), as RTB's `DHRobot` of
    /// `RevoluteDH`; `modified=True` takes Khalil–Kleinfinger modified DH,
    /// T = Rx(α)·Tx(a)·Rz(θ+offset)·Tz(d) (RTB's `RevoluteMDH`, the paper's convention).
    /// `limits` (n, 2) [rad], default ±π. Give `mass` (n,), `com` (n, 3) and `inertia`
    /// (n, 3, 3) (about the centre of mass, link frame) for the dynamics.
    #[staticmethod]
    #[pyo3(signature = (d, a, alpha, *, offset=None, limits=None, names=None, modified=false,
                        name="dh".to_owned(), gravity=[0.0, 0.0, -9.81], mass=None, com=None, inertia=None))]
    fn from_dh(
        d: Vec<f64>,
        a: Vec<f64>,
        alpha: Vec<f64>,
        offset: Option<Vec<f64>>,
        limits: Option<Vec<[f64; 2]>>,
        names: Option<Vec<String>>,
        modified: bool,
        name: String,
        gravity: [f64; 3],
        mass: Option<Vec<f64>>,
        com: Option<Vec<[f64; 3]>>,
        inertia: Option<Vec<[[f64; 3]; 3]>>,
    ) -> PyResult<Self> {
        let n = d.len();
        let check = |what: &str, len: Option<usize>| match len {
            Some(l) if l != n => Err(shape_error(what, &format!("({n},) like d"), &[l])),
            _ => Ok(()),
        };
        check("a", Some(a.len()))?;
        check("alpha", Some(alpha.len()))?;
        check("offset", offset.as_ref().map(Vec::len))?;
        check("limits", limits.as_ref().map(Vec::len))?;
        check("names", names.as_ref().map(Vec::len))?;
        check("mass", mass.as_ref().map(Vec::len))?;
        check("com", com.as_ref().map(Vec::len))?;
        check("inertia", inertia.as_ref().map(Vec::len))?;
        let deg = f64::to_degrees;
        let joints: Vec<serde_json::Value> = (0..n)
            .map(|j| {
                let off = offset.as_ref().map_or(0.0, |o| o[j]);
                let placement = if modified {
                    json!({"mdh": {"alpha_deg": deg(alpha[j]), "d": a[j], "r": d[j], "theta_offset_deg": deg(off)}})
                } else {
                    json!({"dh": {"d": d[j], "a": a[j], "alpha_deg": deg(alpha[j]), "theta_offset_deg": deg(off)}})
                };
                let lim = limits.as_ref().map_or([-180.0, 180.0], |l| [deg(l[j][0]), deg(l[j][1])]);
                let mut joint = json!({"placement": placement, "limits_deg": lim});
                if let Some(nm) = &names {
                    joint["name"] = json!(nm[j]);
                }
                if let Some(m) = &mass {
                    joint["link"] = json!({
                        "mass": m[j],
                        "com": com.as_ref().map_or([0.0; 3], |c| c[j]),
                        "inertia": inertia.as_ref().map_or([[0.0; 3]; 3], |i| i[j]),
                    });
                }
                joint
            })
            .collect();
        let file = json!({"name": name, "gravity": gravity, "joints": joints});
        let robot = ftarm_kinematics::Robot::from_json_str(&file.to_string()).or_raise()?;
        Ok(Robot::wrap(robot, None))
    }

    /// The robot file as JSON text (joints listed, URDF resolved).
    fn to_json(&self) -> String {
        self.robot.to_json_string()
    }

    /// The robot's name.
    #[getter]
    fn name(&self) -> String {
        self.robot.name().to_owned()
    }

    /// Number of joints n (Pinocchio `model.nv`, RTB `robot.n`).
    #[getter]
    fn n(&self) -> usize {
        self.dof()
    }

    /// Joint names, base to tip.
    #[getter]
    fn names(&self) -> Vec<String> {
        self.robot
            .chain()
            .joints()
            .iter()
            .map(|j| j.name.clone())
            .collect()
    }

    /// Joint limits, (n, 2) [rad] (±inf for a continuous joint); RTB `robot.qlim.T`.
    #[getter]
    fn limits(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let v: Vec<f64> = self
            .robot
            .chain()
            .joints()
            .iter()
            .flat_map(|j| [j.limits.min, j.limits.max])
            .collect();
        arrays::out_rows(py, v, self.dof(), true)
    }

    /// Gravity in the base frame [m/s²].
    #[getter]
    fn gravity(&self) -> [f64; 3] {
        let g = self.robot.gravity();
        [g.x, g.y, g.z]
    }

    /// The URDF import's one line (what was welded, lumped, dropped), or None.
    #[getter]
    fn import_summary(&self) -> Option<String> {
        self.import.as_ref().map(ImportSummary::line)
    }

    /// Whether the file gives link inertias (the rigid dynamics work).
    #[getter]
    fn has_dynamics(&self) -> bool {
        self.model.is_ok()
    }

    /// Whether every joint has an actuator (the actuated model, simulate, control and FDI work).
    #[getter]
    fn is_actuated(&self) -> bool {
        self.model.as_ref().is_ok_and(|m| m.is_actuated())
    }

    fn __repr__(&self) -> String {
        format!("Robot('{}', n={})", self.robot.name(), self.dof())
    }

    /// A dict of name, n and joints (for printing).
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        robot_dict(py, self)
    }

    /// Tool pose X_0E, (4, 4), at q (n,); or (T, 4, 4) for q (T, n).
    ///
    /// Pinocchio: `forwardKinematics` + `data.oMf[tool]`; RTB: `robot.fkine(q).A`.
    fn fk(&self, py: Python<'_>, q: In<'_>) -> PyResult<Py<PyAny>> {
        let n = self.dof();
        let q = rows("q", &q, n)?;
        let chain = self.robot.chain();
        let out = py.detach(|| -> Result<Vec<f64>, ftarm_kinematics::KinematicsError> {
            let mut out = Vec::with_capacity(16 * q.rows);
            for k in 0..q.rows {
                let m = chain.forward(q.row(k))?.to_homogeneous();
                for i in 0..4 {
                    for j in 0..4 {
                        out.push(m[(i, j)]);
                    }
                }
            }
            Ok(out)
        });
        out_mats(py, out.or_raise()?, q.rows, 4, 4, q.stacked)
    }

    /// Geometric Jacobian of the tool, (6, n), base frame, rows [v; ω]; (T, 6, n) stacked.
    ///
    /// Pinocchio: `computeFrameJacobian(..., LOCAL_WORLD_ALIGNED)`; RTB: `robot.jacob0(q)`.
    fn jacobian(&self, py: Python<'_>, q: In<'_>) -> PyResult<Py<PyAny>> {
        let n = self.dof();
        let q = rows("q", &q, n)?;
        let chain = self.robot.chain();
        let out = py.detach(|| -> Result<Vec<f64>, ftarm_kinematics::KinematicsError> {
            let mut out = Vec::with_capacity(6 * n * q.rows);
            for k in 0..q.rows {
                let jac = chain.jacobian(q.row(k))?;
                for i in 0..6 {
                    for j in 0..n {
                        out.push(jac[(i, j)]);
                    }
                }
            }
            Ok(out)
        });
        out_mats(py, out.or_raise()?, q.rows, 6, n, q.stacked)
    }

    /// Inverse kinematics of a tool pose `target` (4, 4): joint angles (n,) [rad] within the
    /// limits.
    ///
    /// `method="auto"` uses the closed form where the arm has one (the paper's 5R arm, §4.1)
    /// and the numeric solver (damped least squares with seeded restarts) otherwise; force
    /// one with "closed" or "numeric". `task` ("pose", "position", "position_axis") is what
    /// the numeric solver meets. Failure is an exception, never a wrong answer: a target
    /// out of reach raises KinematicsError (non-converged: with `.best_q`).
    /// RTB: `robot.ikine_LM(T)`; Pinocchio has no IK of its own (its CLIK example).
    #[pyo3(signature = (target, q0=None, *, method="auto", task="pose", restarts=32, seed=0, tolerance=1e-6))]
    fn ik(
        &self,
        py: Python<'_>,
        target: In<'_>,
        q0: Option<In<'_>>,
        method: &str,
        task: &str,
        restarts: usize,
        seed: u64,
        tolerance: f64,
    ) -> PyResult<Py<PyAny>> {
        let m = arrays::matrix("target", &target, Some(4), Some(4))?;
        let pose = pose_of("target", &Matrix4::from_iterator(m.iter().copied()))?;
        let n = self.dof();
        if !matches!(method, "auto" | "closed" | "numeric") {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "method: expected 'auto', 'closed' or 'numeric', got '{method}'"
            )));
        }
        let closed = (method != "numeric").then(|| Sirts5r::from_robot(&self.robot));
        let q = match closed {
            Some(Ok(arm)) => pick_closed(&arm.ik_pose(&pose).or_raise()?)?,
            Some(Err(e)) if method == "closed" => return Err(crate::errors::IntoPy::py_err(e)),
            _ => {
                let seed_q = match &q0 {
                    Some(a) => arrays::vector("q0", a, n)?,
                    None => self
                        .robot
                        .chain()
                        .joints()
                        .iter()
                        .map(|j| j.limits.mid())
                        .collect(),
                };
                let opts = IkOptions {
                    task: task_of(task)?,
                    position_tolerance: tolerance,
                    orientation_tolerance: tolerance,
                    restarts,
                    seed,
                    ..IkOptions::default()
                };
                let chain = self.robot.chain();
                py.detach(|| numeric_ik::solve(chain, &pose, &seed_q, &opts))
                    .or_raise()?
                    .q
            }
        };
        Ok(q.into_pyarray(py).into_any().unbind())
    }

    /// The best numeric IK effort without raising: a dict of q, converged, position_error
    /// [m], orientation_error [rad], iterations and attempts.
    #[pyo3(signature = (target, q0=None, *, task="pose", restarts=32, seed=0, tolerance=1e-6))]
    fn ik_report<'py>(
        &self,
        py: Python<'py>,
        target: In<'_>,
        q0: Option<In<'_>>,
        task: &str,
        restarts: usize,
        seed: u64,
        tolerance: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let m = arrays::matrix("target", &target, Some(4), Some(4))?;
        let pose = pose_of("target", &Matrix4::from_iterator(m.iter().copied()))?;
        let n = self.dof();
        let seed_q = match &q0 {
            Some(a) => arrays::vector("q0", a, n)?,
            None => self
                .robot
                .chain()
                .joints()
                .iter()
                .map(|j| j.limits.mid())
                .collect(),
        };
        let opts = IkOptions {
            task: task_of(task)?,
            position_tolerance: tolerance,
            orientation_tolerance: tolerance,
            restarts,
            seed,
            ..IkOptions::default()
        };
        let chain = self.robot.chain();
        let r = py
            .detach(|| {
                let mut data = IkData::new(n);
                numeric_ik::solve_best_effort(chain, &mut data, &pose, &seed_q, &opts)
            })
            .or_raise()?;
        let d = PyDict::new(py);
        d.set_item("q", r.q.into_pyarray(py))?;
        d.set_item("converged", r.converged)?;
        d.set_item("position_error", r.position_error)?;
        d.set_item("orientation_error", r.orientation_error)?;
        d.set_item("iterations", r.iterations)?;
        d.set_item("attempts", r.attempts)?;
        Ok(d)
    }

    /// Every closed-form solution of the paper's 5R arm (§4.1) for a tool pose (4, 4): a list
    /// of dicts (q, within_limits, violations (1-based), base, elbow, paper_choice). Raises
    /// KinematicsError for another structure or an unreachable target.
    fn ik_closed<'py>(&self, py: Python<'py>, target: In<'_>) -> PyResult<Bound<'py, PyList>> {
        let m = arrays::matrix("target", &target, Some(4), Some(4))?;
        let pose = pose_of("target", &Matrix4::from_iterator(m.iter().copied()))?;
        let arm = Sirts5r::from_robot(&self.robot).or_raise()?;
        let sols = arm.ik_pose(&pose).or_raise()?;
        let list = PyList::empty(py);
        for s in &sols.solutions {
            let d = PyDict::new(py);
            d.set_item("q", s.q.to_vec().into_pyarray(py))?;
            d.set_item("within_limits", s.within_limits)?;
            d.set_item(
                "violations",
                s.violations.iter().map(|j| j + 1).collect::<Vec<_>>(),
            )?;
            d.set_item("base", format!("{:?}", s.base).to_lowercase())?;
            d.set_item("elbow", format!("{:?}", s.elbow).to_lowercase())?;
            d.set_item("paper_choice", s.paper_choice)?;
            d.set_item("position_error", s.position_error)?;
            d.set_item("orientation_error", s.orientation_error)?;
            list.append(d)?;
        }
        Ok(list)
    }

    /// Sampled workspace: a dict of points (N, 3) [m], volume [m³] (occupied voxels),
    /// bbox_min, bbox_max. `lock=(joint, angle)` holds joint (1-based) at angle [rad].
    #[pyo3(signature = (samples=100_000, *, seed=0, voxel=0.02, lock=None))]
    fn workspace<'py>(
        &self,
        py: Python<'py>,
        samples: usize,
        seed: u64,
        voxel: f64,
        lock: Option<(usize, f64)>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let opts = WorkspaceOptions {
            sampling: Sampling::Random { samples, seed },
            voxel_size: voxel,
        };
        let lock = match lock {
            Some((0, _)) => {
                return Err(pyo3::exceptions::PyValueError::new_err(
                    "lock: joints are numbered from 1",
                ));
            }
            Some((j, angle)) => Some(Lock {
                joint: j - 1,
                angle,
            }),
            None => None,
        };
        let chain = self.robot.chain();
        let w = py
            .detach(|| workspace::sample(chain, &opts, lock))
            .or_raise()?;
        let pts: Vec<f64> = w.points.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
        let d = PyDict::new(py);
        let a = Array2::from_shape_vec((w.points.len(), 3), pts)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
        d.set_item("points", a.into_pyarray(py))?;
        d.set_item("volume", w.volume())?;
        d.set_item("bbox_min", [w.bbox_min.x, w.bbox_min.y, w.bbox_min.z])?;
        d.set_item("bbox_max", [w.bbox_max.x, w.bbox_max.y, w.bbox_max.z])?;
        Ok(d)
    }
}
