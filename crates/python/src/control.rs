//! The control crate: linearisation of the actuated arm, pole placement, LQR and the
//! steady-state Kalman observer, arrays in and out, with the poles achieved.

use crate::arrays::{In, matrix, out_mat, vector};
use crate::errors::OrRaise;
use crate::robot::Robot;
use ftarm_control::{
    Arm, KalmanWeights, LqrWeights, Method, PlaceOptions, Placement, RiccatiOptions,
};
use nalgebra::{Complex, DMatrix};
use numpy::{AllowTypeChange, IntoPyArray, PyArrayLike1, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

fn arm_of(robot: &Robot) -> PyResult<Arm> {
    Arm::new(robot.robot.clone()).or_raise()
}

fn vec_py<'py>(py: Python<'py>, v: &nalgebra::DVector<f64>) -> Bound<'py, numpy::PyArray1<f64>> {
    v.as_slice().to_vec().into_pyarray(py)
}

/// Linearises the actuated arm (motors, gears, viscous friction; Coulomb left out) at
/// (q0, qd0, v0): ẋ ≈ A·(x − x0) + B·(v − v0) + drift, y = C·x with x = (q, q̇).
///
/// With only q0 given, the equilibrium at q0 (q̇ = 0, v0 the holding voltages, drift 0; paper
/// §4.2). Returns a dict of A (2n, 2n), B (2n, n), C (n, 2n), x0, v0, drift, M (the
/// actuated mass matrix Ia·N² + H) and dg_dq. python-control: `linearize(sys, x0, u0)`.
#[pyfunction]
#[pyo3(signature = (robot, q0, qd0=None, v0=None))]
pub fn linearise<'py>(
    py: Python<'py>,
    robot: &Robot,
    q0: In<'_>,
    qd0: Option<In<'_>>,
    v0: Option<In<'_>>,
) -> PyResult<Bound<'py, PyDict>> {
    let arm = arm_of(robot)?;
    let n = arm.dof();
    let q0 = vector("q0", &q0, n)?;
    let lin = match (qd0, v0) {
        (None, None) => {
            let op = ftarm_control::operating_point::from_joints(&arm, &q0).or_raise()?;
            ftarm_control::linearise_at(&arm, &op).or_raise()?
        }
        (qd0, v0) => {
            let qd0 = qd0.map_or(Ok(vec![0.0; n]), |a| vector("qd0", &a, n))?;
            let v0 = v0.map_or(Ok(vec![0.0; n]), |a| vector("v0", &a, n))?;
            ftarm_control::linearise(&arm, &q0, &qd0, &v0).or_raise()?
        }
    };
    let d = PyDict::new(py);
    d.set_item("A", out_mat(py, &lin.A)?)?;
    d.set_item("B", out_mat(py, &lin.B)?)?;
    d.set_item("C", out_mat(py, &lin.C)?)?;
    d.set_item("x0", vec_py(py, &lin.x0))?;
    d.set_item("v0", vec_py(py, &lin.v0))?;
    d.set_item("drift", vec_py(py, &lin.drift))?;
    d.set_item("M", out_mat(py, &lin.M)?)?;
    d.set_item("dg_dq", out_mat(py, &lin.dg_dq)?)?;
    Ok(d)
}

fn poles_of(a: &PyArrayLike1<'_, Complex<f64>, AllowTypeChange>) -> Vec<Complex<f64>> {
    a.as_array().iter().copied().collect()
}

fn placement_dict<'py>(py: Python<'py>, p: &Placement, gain: &str) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(gain, out_mat(py, &p.k)?)?;
    d.set_item("method", p.method.name())?;
    d.set_item("variant", p.variant)?;
    d.set_item("requested", p.requested.clone().into_pyarray(py))?;
    let achieved: Vec<Complex<f64>> = p
        .achieved
        .matched
        .iter()
        .map(|[re, im]| Complex::new(*re, *im))
        .collect();
    d.set_item("achieved", achieved.into_pyarray(py))?;
    d.set_item("max_abs_error", p.achieved.max_abs_error)?;
    d.set_item("max_rel_error", p.achieved.max_rel_error)?;
    d.set_item("eigenvector_condition", p.eigenvector_condition)?;
    Ok(d)
}

fn method_of(method: &str) -> PyResult<Method> {
    match method {
        "canonical" => Ok(Method::Canonical),
        "robust" => Ok(Method::Robust),
        _ => Err(pyo3::exceptions::PyValueError::new_err(format!(
            "method: expected 'canonical' or 'robust', got '{method}'"
        ))),
    }
}

fn square(name: &str, a: &In<'_>) -> PyResult<DMatrix<f64>> {
    let r = a.shape().first().copied();
    matrix(name, a, r, r)
}

/// State feedback u = −K·x placing eig(A − B·K) at `poles` (complex, conjugate pairs
/// adjacent). `method`: "canonical" (controllability form, paper §4.2; Ackermann for one
/// input) or "robust" (Kautsky–Nichols–Van Dooren / Tits–Yang, as scipy's `place_poles`).
/// Returns a dict of K, requested and achieved poles (matched), their errors, the variant.
/// python-control: `place(A, B, p)`; scipy: `signal.place_poles(A, B, p).gain_matrix`.
#[pyfunction]
#[pyo3(signature = (A, B, poles, method="canonical"))]
#[allow(non_snake_case)]
pub fn place<'py>(
    py: Python<'py>,
    A: In<'_>,
    B: In<'_>,
    poles: PyArrayLike1<'_, Complex<f64>, AllowTypeChange>,
    method: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let a = square("A", &A)?;
    let b = matrix("B", &B, Some(a.nrows()), None)?;
    let p = ftarm_control::place(
        &a,
        &b,
        &poles_of(&poles),
        method_of(method)?,
        &PlaceOptions::default(),
    )
    .or_raise()?;
    placement_dict(py, &p, "K")
}

/// Observer gain L placing eig(A − L·C) at `poles` (the dual of `place`); dict with L.
/// python-control: `place(A.T, C.T, p).T`.
#[pyfunction]
#[pyo3(signature = (A, C, poles, method="canonical"))]
#[allow(non_snake_case)]
pub fn place_observer<'py>(
    py: Python<'py>,
    A: In<'_>,
    C: In<'_>,
    poles: PyArrayLike1<'_, Complex<f64>, AllowTypeChange>,
    method: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let a = square("A", &A)?;
    let c = matrix("C", &C, None, Some(a.nrows()))?;
    let p = ftarm_control::place_observer(
        &a,
        &c,
        &poles_of(&poles),
        method_of(method)?,
        &PlaceOptions::default(),
    )
    .or_raise()?;
    placement_dict(py, &p, "L")
}

/// Continuous LQR: K = R⁻¹·Bᵀ·X with X the stabilising solution of the CARE
/// AᵀX + XA − XBR⁻¹BᵀX + Q = 0 (matrix-sign method). Returns a dict of K, X, the achieved
/// closed-loop poles (against the Hamiltonian's stable eigenvalues) and the CARE residual.
/// python-control: `lqr(A, B, Q, R)` (K, X, E); scipy: `linalg.solve_continuous_are`.
#[pyfunction]
#[allow(non_snake_case)]
pub fn lqr<'py>(
    py: Python<'py>,
    A: In<'_>,
    B: In<'_>,
    Q: In<'_>,
    R: In<'_>,
) -> PyResult<Bound<'py, PyDict>> {
    let a = square("A", &A)?;
    let n = a.nrows();
    let b = matrix("B", &B, Some(n), None)?;
    let m = b.ncols();
    let w = LqrWeights {
        q: matrix("Q", &Q, Some(n), Some(n))?,
        r: matrix("R", &R, Some(m), Some(m))?,
    };
    let o = ftarm_control::lqr(&a, &b, &w, &RiccatiOptions::default()).or_raise()?;
    let d = placement_dict(py, &o.placement, "K")?;
    d.set_item("X", out_mat(py, &o.riccati.x)?)?;
    d.set_item("relative_residual", o.riccati.relative_residual)?;
    Ok(d)
}

/// Steady-state (continuous) Kalman observer gain L = P·Cᵀ·V⁻¹, P from the filter CARE with
/// process intensity W (n, n) and measurement intensity V (p, p). Returns a dict of L, P, the
/// achieved poles of A − L·C and the residual. python-control: `lqe(A, G, C, QN, RN)`.
#[pyfunction]
#[allow(non_snake_case)]
pub fn kalman<'py>(
    py: Python<'py>,
    A: In<'_>,
    C: In<'_>,
    W: In<'_>,
    V: In<'_>,
) -> PyResult<Bound<'py, PyDict>> {
    let a = square("A", &A)?;
    let n = a.nrows();
    let c = matrix("C", &C, None, Some(n))?;
    let p = c.nrows();
    let w = KalmanWeights {
        w: matrix("W", &W, Some(n), Some(n))?,
        v: matrix("V", &V, Some(p), Some(p))?,
    };
    let o = ftarm_control::kalman(&a, &c, &w, &RiccatiOptions::default()).or_raise()?;
    let d = placement_dict(py, &o.placement, "L")?;
    d.set_item("P", out_mat(py, &o.riccati.x)?)?;
    d.set_item("relative_residual", o.riccati.relative_residual)?;
    Ok(d)
}
