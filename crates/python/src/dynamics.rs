//! The rigid and actuated dynamics of ftarm-dynamics, with the names Pinocchio and the
//! Robotics Toolbox use. Every function takes one state ((n,) arrays) or a stack of T states
//! ((T, n) arrays, e.g. a whole log), looped in Rust with the GIL released (split over
//! rayon's threads from `PARALLEL_MIN` states).

use crate::arrays::{In, Rows, out_mats, out_rows, rows, same_rows};
use crate::errors::OrRaise;
use crate::robot::Robot;
use ftarm_dynamics::{
    Data, DynamicsError, DynamicsOptions, FaultEffects, FaultSet, Model, SimOptions, SimulatedArm,
    aba as rs_aba, coriolis_matrix, crba as rs_crba, forward_dynamics as rs_fd,
    gravity as rs_gravity, nonlinear_effects, rnea_rows, state_derivative as rs_sd,
};
use numpy::IntoPyArray;
use numpy::ndarray::Array2;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Stacks of at least this many states are split over rayon's threads (`RAYON_NUM_THREADS`),
/// in chunks of `CHUNK` states, one scratch per rayon job; smaller ones run on the calling
/// thread.
const PARALLEL_MIN: usize = 1024;
/// States per parallel chunk.
const CHUNK: usize = 256;

/// The `A` (n,) / (T, n) arguments of one call, checked for shape and for one row count.
struct Batch<'a, const A: usize> {
    names: [&'static str; A],
    rows: [Rows<'a>; A],
    /// Whether every value must be finite (checked per chunk, before its states run).
    check_finite: bool,
    /// Whether the function takes a chunk's rows at once (row-major, as `rnea_rows`) rather
    /// than one state per call.
    per_chunk: bool,
}

impl<const A: usize> Batch<'_, A> {
    fn states(&self) -> usize {
        self.rows[0].rows
    }

    /// The first state in `first..first + count` holding a value that is not finite, and the
    /// error that state's own checks raise (its arguments in order): one vectorised scan per
    /// argument over the chunk's contiguous rows, instead of a check per state.
    fn first_non_finite(&self, first: usize, count: usize) -> Option<(usize, DynamicsError)> {
        let mut found: Option<(usize, usize, usize)> = None; // (state, argument, offset)
        for (a, r) in self.rows.iter().enumerate() {
            let w = r.width;
            let Some(p) = first_bad(&r.data[first * w..(first + count) * w]) else {
                continue;
            };
            if found.is_none_or(|(k, _, _)| p / w < k) {
                found = Some((p / w, a, p));
            }
        }
        found.map(|(k, a, p)| {
            let r = &self.rows[a];
            let error = DynamicsError::NonFiniteInput {
                what: self.names[a].into(),
                index: p % r.width,
                value: r.data[first * r.width + p],
            };
            (k, error)
        })
    }
}

/// The offset of the first value of `v` that is not finite: blocks are or-reduced without a
/// branch (the compiler vectorises them), the offending block alone is searched.
fn first_bad(v: &[f64]) -> Option<usize> {
    const BLOCK: usize = 32;
    v.chunks(BLOCK).enumerate().find_map(|(i, c)| {
        let bad = c.iter().fold(false, |acc, x| acc | !x.is_finite());
        bad.then(|| i * BLOCK + c.iter().position(|x| !x.is_finite()).unwrap_or(0))
    })
}

/// Runs `f` on states `first..` of `batch`, one output row of `width` each into `out`; the
/// error is that of the first failing state.
fn run_rows<F, const A: usize>(
    model: &Model,
    data: &mut Data,
    batch: &Batch<'_, A>,
    first: usize,
    width: usize,
    out: &mut [f64],
    f: &F,
) -> Result<(), DynamicsError>
where
    F: Fn(&Model, &mut Data, [&[f64]; A], &mut [f64]) -> Result<(), DynamicsError>,
{
    let count = out.len() / width;
    let stop = if batch.check_finite {
        batch.first_non_finite(first, count)
    } else {
        None
    };
    let upto = stop.as_ref().map_or(count, |(k, _)| *k);
    if batch.per_chunk {
        let args = std::array::from_fn(|a| {
            let w = batch.rows[a].width;
            &batch.rows[a].data[first * w..(first + upto) * w]
        });
        f(model, data, args, &mut out[..upto * width])?;
        return stop.map_or(Ok(()), |(_, e)| Err(e));
    }
    for (i, o) in out[..upto * width].chunks_exact_mut(width).enumerate() {
        let k = first + i;
        f(
            model,
            data,
            std::array::from_fn(|a| batch.rows[a].row(k)),
            o,
        )?;
    }
    stop.map_or(Ok(()), |(_, e)| Err(e))
}

/// Runs `f` on every state of `batch`, each writing `width` outputs, with the GIL released
/// once for a whole stack. An error is that of the first failing state.
fn each_row<F, const A: usize>(
    py: Python<'_>,
    robot: &Robot,
    batch: &Batch<'_, A>,
    width: usize,
    f: F,
) -> PyResult<Vec<f64>>
where
    F: Fn(&Model, &mut Data, [&[f64]; A], &mut [f64]) -> Result<(), DynamicsError> + Sync,
{
    use rayon::prelude::*;
    let t = batch.states();
    let model = robot.model()?;
    let mut out = vec![0.0; t * width];
    let work = |out: &mut [f64]| -> PyResult<Result<(), DynamicsError>> {
        if t < PARALLEL_MIN {
            return robot.with_data(|m, d| run_rows(m, d, batch, 0, width, out, &f));
        }
        let results: Vec<Result<(), DynamicsError>> = out
            .par_chunks_mut(CHUNK * width)
            .enumerate()
            .map_init(
                || Data::new(model),
                |data, (c, chunk)| run_rows(model, data, batch, c * CHUNK, width, chunk, &f),
            )
            .collect();
        Ok(results.into_iter().collect())
    };
    // One state is over in well under a microsecond: releasing and retaking the GIL would
    // cost more than the work.
    let r = if t > 1 {
        py.detach(|| work(&mut out))
    } else {
        work(&mut out)
    }?;
    r.or_raise()?;
    Ok(out)
}

/// The (n,) / (T, n) arguments `named` (of width n), checked for shape and for one row count.
fn batch<'a, const A: usize>(
    named: [(&'static str, &'a In<'_>); A],
    n: usize,
    check_finite: bool,
    per_chunk: bool,
) -> PyResult<Batch<'a, A>> {
    let rs: Vec<Rows<'a>> = named
        .iter()
        .map(|(name, a)| rows(name, a, n))
        .collect::<PyResult<_>>()?;
    let pairs: Vec<(&str, &Rows<'_>)> = named.iter().map(|(nm, _)| *nm).zip(rs.iter()).collect();
    same_rows(&pairs)?;
    let rows: [Rows<'a>; A] = rs
        .try_into()
        .map_err(|_| pyo3::exceptions::PyRuntimeError::new_err("argument count"))?;
    Ok(Batch {
        names: named.map(|(nm, _)| nm),
        rows,
        check_finite,
        per_chunk,
    })
}

/// Vectors out, (n,) or (T, n): `f` per state, its arguments all finite.
fn vec_out<F, const A: usize>(
    py: Python<'_>,
    robot: &Robot,
    named: [(&'static str, &In<'_>); A],
    check_finite: bool,
    f: F,
) -> PyResult<Py<PyAny>>
where
    F: Fn(&Model, &mut Data, [&[f64]; A], &mut [f64]) -> Result<(), DynamicsError> + Sync,
{
    let n = robot.dof();
    let b = batch(named, n, check_finite, false)?;
    let out = each_row(py, robot, &b, n, f)?;
    out_rows(py, out, b.states(), b.rows[0].stacked)
}

/// Matrices out, (n, n) or (T, n, n): `f` per state, its arguments all finite.
fn mat_out<F, const A: usize>(
    py: Python<'_>,
    robot: &Robot,
    named: [(&'static str, &In<'_>); A],
    f: F,
) -> PyResult<Py<PyAny>>
where
    F: Fn(&Model, &mut Data, [&[f64]; A], &mut [f64]) -> Result<(), DynamicsError> + Sync,
{
    let n = robot.dof();
    let b = batch(named, n, true, false)?;
    let out = each_row(py, robot, &b, n * n, f)?;
    out_mats(py, out, b.states(), n, n, b.rows[0].stacked)
}

/// `m` into `o` in row-major order (numpy's), from nalgebra's column-major.
fn write_row_major(o: &mut [f64], m: &nalgebra::DMatrix<f64>) {
    let c = m.ncols();
    for i in 0..m.nrows() {
        for j in 0..c {
            o[i * c + j] = m[(i, j)];
        }
    }
}

/// Inverse dynamics τ = H(q)·q̈ + C(q, q̇)·q̇ + g(q) [N·m], recursive Newton–Euler
/// (Featherstone 2008, §5.3).
///
/// Pinocchio: `pin.rnea(model, data, q, v, a)`; RTB: `robot.rne(q, qd, qdd)`.
/// q, qd, qdd: (n,) or stacked (T, n).
#[pyfunction]
pub fn rnea(
    py: Python<'_>,
    robot: &Robot,
    q: In<'_>,
    qd: In<'_>,
    qdd: In<'_>,
) -> PyResult<Py<PyAny>> {
    let named = [("q", &q), ("qd", &qd), ("qdd", &qdd)];
    let n = robot.dof();
    let b = batch(named, n, true, true)?;
    // Whole chunks through the stacked kernel (several states per packed instruction).
    let out = each_row(py, robot, &b, n, |m, d, [q, qd, qdd], o| {
        rnea_rows_widest(m, d, q, qd, qdd, o);
        Ok(())
    })?;
    out_rows(py, out, b.states(), b.rows[0].stacked)
}

/// The widest vectors this CPU has for the stacked kernel: "avx2" (four f64 per instruction)
/// where the CPU reports it at run time, else the baseline "sse2" (two) every x86-64 has, or
/// "baseline" on other architectures. Exposed to Python as `ftarm.SIMD`.
pub fn widest_simd() -> &'static str {
    if has_avx2() {
        "avx2"
    } else if cfg!(target_arch = "x86_64") {
        "sse2"
    } else {
        "baseline"
    }
}

/// Whether the CPU running this process has AVX2 (detected once, then cached by std).
fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    return std::is_x86_feature_detected!("avx2");
    #[cfg(not(target_arch = "x86_64"))]
    false
}

/// [`rnea_rows`] on the widest vectors this CPU has ([`widest_simd`]): the same numbers bit for
/// bit on each (`rnea_rows` forms no fused multiply-add), 1.5–2× faster with AVX2 on the
/// Panda (docs/python.md § Speed). A wheel is built for baseline x86-64, so the wider kernel is
/// chosen at run time rather than at build time (numpy dispatches the same way).
fn rnea_rows_widest(m: &Model, d: &mut Data, q: &[f64], qd: &[f64], qdd: &[f64], o: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        // SAFETY: the one requirement of calling a `#[target_feature]` function is that the
        // CPU has the feature, checked on the line above.
        return unsafe { rnea_rows_avx2(m, d, q, qd, qdd, o) };
    }
    rnea_rows(m, d, q, qd, qdd, o);
}

/// `rnea_rows` (always inlined) compiled with AVX2 enabled.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn rnea_rows_avx2(m: &Model, d: &mut Data, q: &[f64], qd: &[f64], qdd: &[f64], o: &mut [f64]) {
    rnea_rows(m, d, q, qd, qdd, o);
}

/// Nonlinear effects C(q, q̇)·q̇ + g(q) [N·m] (RNEA with q̈ = 0).
///
/// Pinocchio: `pin.nonLinearEffects(model, data, q, v)`; RTB: `robot.rne(q, qd, 0)`.
#[pyfunction]
pub fn nle(py: Python<'_>, robot: &Robot, q: In<'_>, qd: In<'_>) -> PyResult<Py<PyAny>> {
    let n = robot.dof();
    let b = batch([("q", &q), ("qd", &qd)], n, true, true)?;
    let out = each_row(py, robot, &b, n, |m, d, [q, qd], o| {
        if q.len() == n {
            o.copy_from_slice(nonlinear_effects(m, d, q, qd).as_slice());
        } else {
            // A chunk through the lane kernel with q̈ = 0: the single call's values (its passes
            // skip the zero terms, which add exact zeros here; at most a zero's sign differs).
            rnea_rows_widest(m, d, q, qd, &vec![0.0; q.len()], o);
        }
        Ok(())
    })?;
    out_rows(py, out, b.states(), b.rows[0].stacked)
}

/// Generalised gravity g(q) [N·m].
///
/// Pinocchio: `pin.computeGeneralizedGravity(model, data, q)`; RTB: `robot.gravload(q)`.
#[pyfunction]
pub fn gravity(py: Python<'_>, robot: &Robot, q: In<'_>) -> PyResult<Py<PyAny>> {
    let n = robot.dof();
    let b = batch([("q", &q)], n, true, true)?;
    let out = each_row(py, robot, &b, n, |m, d, [q], o| {
        if q.len() == n {
            o.copy_from_slice(rs_gravity(m, d, q).as_slice());
        } else {
            // The lane kernel with q̇ = q̈ = 0, as `nle` does with q̈ = 0.
            let zero = vec![0.0; q.len()];
            rnea_rows_widest(m, d, q, &zero, &zero, o);
        }
        Ok(())
    })?;
    out_rows(py, out, b.states(), b.rows[0].stacked)
}

/// Joint-space inertia H(q) [kg·m²], (n, n) or (T, n, n), both triangles filled, by the
/// composite-rigid-body algorithm (Featherstone 2008, §6.2). No rotor inertia (see
/// `inertia(..., actuated=True)`).
///
/// Pinocchio: `pin.crba(model, data, q)` (which fills the upper triangle only);
/// RTB: `robot.inertia(q)` with Jm = 0.
#[pyfunction]
pub fn crba(py: Python<'_>, robot: &Robot, q: In<'_>) -> PyResult<Py<PyAny>> {
    mat_out(py, robot, [("q", &q)], |m, d, [q], o| {
        write_row_major(o, rs_crba(m, d, q));
        Ok(())
    })
}

/// H(q) as `crba`; `actuated=True` adds the reflected rotor inertia Ia·N² on the diagonal
/// (RTB's `inertia` with the motors' Jm·G²).
#[pyfunction]
#[pyo3(signature = (robot, q, actuated=false))]
pub fn inertia(py: Python<'_>, robot: &Robot, q: In<'_>, actuated: bool) -> PyResult<Py<PyAny>> {
    mat_out(py, robot, [("q", &q)], move |m, d, [q], o| {
        write_row_major(o, rs_crba(m, d, q));
        if actuated {
            let n = m.dof();
            for j in 0..n {
                o[j * n + j] += m.reflected_inertia()[j];
            }
        }
        Ok(())
    })
}

/// Coriolis matrix C(q, q̇) with Ḣ − 2C skew-symmetric [N·m·s], (n, n) or (T, n, n).
///
/// Pinocchio: `pin.computeCoriolisMatrix(model, data, q, v)`; RTB: `robot.coriolis(q, qd)`.
#[pyfunction]
pub fn coriolis(py: Python<'_>, robot: &Robot, q: In<'_>, qd: In<'_>) -> PyResult<Py<PyAny>> {
    mat_out(py, robot, [("q", &q), ("qd", &qd)], |m, d, [q, qd], o| {
        write_row_major(o, coriolis_matrix(m, d, q, qd));
        Ok(())
    })
}

/// Forward dynamics q̈ [rad/s²] of the rigid arm under joint torques τ, by the
/// articulated-body algorithm (Featherstone 2008, §7.3).
///
/// Pinocchio: `pin.aba(model, data, q, v, tau)`; RTB: `robot.accel(q, qd, tau)`.
#[pyfunction]
pub fn aba(
    py: Python<'_>,
    robot: &Robot,
    q: In<'_>,
    qd: In<'_>,
    tau: In<'_>,
) -> PyResult<Py<PyAny>> {
    let named = [("q", &q), ("qd", &qd), ("tau", &tau)];
    vec_out(py, robot, named, false, |m, d, [q, qd, tau], o| {
        o.copy_from_slice(rs_aba(m, d, q, qd, tau)?.as_slice());
        Ok(())
    })
}

/// Forward dynamics q̈ = H⁻¹(τ − C·q̇ − g) [rad/s²] by CRBA and an LDLᵀ solve (the same
/// numbers as `aba` to rounding).
///
/// Pinocchio: `pin.forwardDynamics` without constraints / `pin.aba`; RTB: `robot.accel`.
#[pyfunction]
pub fn forward_dynamics(
    py: Python<'_>,
    robot: &Robot,
    q: In<'_>,
    qd: In<'_>,
    tau: In<'_>,
) -> PyResult<Py<PyAny>> {
    let named = [("q", &q), ("qd", &qd), ("tau", &tau)];
    vec_out(py, robot, named, false, |m, d, [q, qd, tau], o| {
        o.copy_from_slice(rs_fd(m, d, q, qd, tau)?.as_slice());
        Ok(())
    })
}

/// A fault list (dicts as in the scenario files, e.g. `{"type": "locked", "joint": 2,
/// "onset": 0.5}`; joints 1-based) as a FaultSet.
pub fn faults_of(py: Python<'_>, faults: Option<&Bound<'_, PyAny>>) -> PyResult<FaultSet> {
    let Some(f) = faults else {
        return Ok(FaultSet::new());
    };
    let text: String = py.import("json")?.call_method1("dumps", (f,))?.extract()?;
    serde_json::from_str(&text)
        .map_err(|e| crate::errors::DynamicsError::new_err(format!("invalid fault: {e}")))
}

/// The actuated state derivative ẋ = f(x, v) for x = (q, q̇) (2n,) and amplifier voltages v
/// (n,) [V]: motors, gears, friction (Karnopp stick–slip), with `faults` active at time `t`
/// (paper eqs. 1–4). Stacked: x (T, 2n), v (T, n) → (T, 2n).
///
/// No Pinocchio/RTB equivalent (they have no motor model); the rigid part is `aba`.
#[pyfunction]
#[pyo3(signature = (robot, x, v, faults=None, t=0.0))]
pub fn state_derivative(
    py: Python<'_>,
    robot: &Robot,
    x: In<'_>,
    v: In<'_>,
    faults: Option<&Bound<'_, PyAny>>,
    t: f64,
) -> PyResult<Py<PyAny>> {
    let n = robot.dof();
    let set = faults_of(py, faults)?;
    set.validate(n).or_raise()?;
    let xs = rows("x", &x, 2 * n)?;
    let vs = rows("v", &v, n)?;
    same_rows(&[("x", &xs), ("v", &vs)])?;
    let (states, stacked) = (xs.rows, xs.stacked);
    let b = Batch {
        names: ["x", "v"],
        rows: [xs, vs],
        // The kernel checks its inputs itself (and names them).
        check_finite: false,
        per_chunk: false,
    };
    let mut effects = FaultEffects::nominal(n);
    set.effects_at(t, &mut effects);
    let opts = DynamicsOptions::default();
    let out = each_row(py, robot, &b, 2 * n, |m, d, [x, v], o| {
        rs_sd(m, d, &opts, x, v, &effects, o)
    })?;
    out_rows(py, out, states, stacked)
}

enum Voltage {
    Constant(Vec<f64>),
    Callback(Py<PyAny>),
}

/// Simulates the actuated arm from (q0, qd0) for `duration` [s], sampled every `dt` [s]
/// (RK4, substeps ≤ 0.5 ms), with `faults`. `voltage` is the amplifier command [V]: None
/// (zero), a constant (n,), or a callable `voltage(t, q_measured) -> (n,)` held between
/// samples. Returns a dict of t (T,), q, qd, v, tau (T, n) and faults (list of labels).
///
/// RTB: `robot.fdyn(T, q0, torque_fn)` (rigid, torque-driven); Pinocchio has no simulator.
#[pyfunction]
#[pyo3(signature = (robot, q0, qd0, duration, dt, voltage=None, faults=None))]
pub fn simulate<'py>(
    py: Python<'py>,
    robot: &Robot,
    q0: In<'_>,
    qd0: In<'_>,
    duration: f64,
    dt: f64,
    voltage: Option<&Bound<'_, PyAny>>,
    faults: Option<&Bound<'_, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let n = robot.dof();
    let model = robot.model()?.clone();
    let q0 = crate::arrays::vector("q0", &q0, n)?;
    let qd0 = crate::arrays::vector("qd0", &qd0, n)?;
    let set = faults_of(py, faults)?;
    let cmd = match voltage {
        None => Voltage::Constant(vec![0.0; n]),
        Some(v) if v.is_callable() => Voltage::Callback(v.clone().unbind()),
        Some(v) => {
            let a: In<'_> = v.extract()?;
            Voltage::Constant(crate::arrays::vector("voltage", &a, n)?)
        }
    };
    let mut arm = SimulatedArm::new(model, &q0, &qd0, set, SimOptions::default()).or_raise()?;
    let series = match cmd {
        Voltage::Constant(c) => py
            .detach(|| ftarm_dynamics::simulate(&mut arm, duration, dt, |_, _| c.clone()))
            .or_raise()?,
        Voltage::Callback(f) => {
            let mut failure: Option<PyErr> = None;
            let s = ftarm_dynamics::simulate(&mut arm, duration, dt, |t, y| {
                let r = f.call1(py, (t, y.to_vec().into_pyarray(py))).and_then(|o| {
                    let o = o.into_bound(py);
                    let a: In<'_> = o.extract()?;
                    crate::arrays::vector("voltage(t, q)", &a, n)
                });
                match r {
                    Ok(v) => v,
                    Err(e) => {
                        failure.get_or_insert(e);
                        vec![0.0; n]
                    }
                }
            });
            if let Some(e) = failure {
                return Err(e);
            }
            s.or_raise()?
        }
    };
    series_dict(py, &series, n)
}

fn series_dict<'py>(
    py: Python<'py>,
    s: &ftarm_dynamics::TimeSeries,
    n: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let t: Vec<f64> = s.samples.iter().map(|x| x.t).collect();
    let len = t.len();
    d.set_item("t", t.into_pyarray(py))?;
    let field = |which: usize| -> PyResult<_> {
        let v: Vec<f64> = s
            .samples
            .iter()
            .flat_map(|x| [&x.q, &x.qd, &x.v, &x.tau][which].iter().copied())
            .collect();
        Array2::from_shape_vec((len, n), v)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))
    };
    for (which, name) in ["q", "qd", "v", "tau"].iter().enumerate() {
        d.set_item(*name, field(which)?.into_pyarray(py))?;
    }
    let labels: Vec<String> = s.samples.iter().map(|x| x.faults.join("; ")).collect();
    d.set_item("faults", labels)?;
    Ok(d)
}
