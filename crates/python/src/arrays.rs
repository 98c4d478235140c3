//! numpy in and out: joint vectors one at a time (n,) or stacked (T, n), with errors that name
//! the argument and the shape expected.

use crate::errors::ShapeError;
use nalgebra::DMatrix;
use numpy::ndarray::{Array2, Array3};
use numpy::{AllowTypeChange, IntoPyArray, PyArrayLikeDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use std::borrow::Cow;

/// An array argument: anything numpy turns into float64 (lists too).
pub type In<'py> = PyArrayLikeDyn<'py, f64, AllowTypeChange>;

/// Row vectors of one width: a single (n,) (`stacked` false) or T of them as (T, n).
pub struct Rows<'a> {
    /// Row-major values, `rows × width`.
    pub data: Cow<'a, [f64]>,
    /// Number of rows (1 for a single vector).
    pub rows: usize,
    /// Whether the argument was 2-D.
    pub stacked: bool,
    /// Row width.
    pub width: usize,
}

impl Rows<'_> {
    /// Row `k`.
    pub fn row(&self, k: usize) -> &[f64] {
        &self.data[k * self.width..(k + 1) * self.width]
    }
}

fn shape_text(shape: &[usize]) -> String {
    match shape {
        [a] => format!("({a},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// The error for argument `name` of shape `got` where `want` was expected.
pub fn shape_error(name: &str, want: &str, got: &[usize]) -> PyErr {
    ShapeError::new_err(format!(
        "{name}: expected shape {want}, got {}",
        shape_text(got)
    ))
}

/// `a` as (n,) or (T, n) rows of width `n`.
pub fn rows<'a>(name: &str, a: &'a In<'_>, n: usize) -> PyResult<Rows<'a>> {
    let shape = a.shape();
    let (rows, stacked) = match *shape {
        [w] if w == n => (1, false),
        [t, w] if w == n => (t, true),
        _ => return Err(shape_error(name, &format!("({n},) or (T, {n})"), shape)),
    };
    let data = match a.as_slice() {
        Ok(s) => Cow::Borrowed(s),
        Err(_) => Cow::Owned(a.as_array().iter().copied().collect()),
    };
    Ok(Rows {
        data,
        rows,
        stacked,
        width: n,
    })
}

/// `a` as exactly one vector of length `n`.
pub fn vector(name: &str, a: &In<'_>, n: usize) -> PyResult<Vec<f64>> {
    let shape = a.shape();
    if shape != [n] {
        return Err(shape_error(name, &format!("({n},)"), shape));
    }
    Ok(a.as_array().iter().copied().collect())
}

/// `a` as an (r, c) matrix; `want_rows`/`want_cols` of `None` accept any size.
pub fn matrix(
    name: &str,
    a: &In<'_>,
    want_rows: Option<usize>,
    want_cols: Option<usize>,
) -> PyResult<DMatrix<f64>> {
    let shape = a.shape();
    let dim = |w: Option<usize>, s: &str| w.map_or(s.to_owned(), |v| v.to_string());
    let want = format!("({}, {})", dim(want_rows, "r"), dim(want_cols, "c"));
    let [r, c] = *shape else {
        return Err(shape_error(name, &want, shape));
    };
    if want_rows.is_some_and(|w| w != r) || want_cols.is_some_and(|w| w != c) {
        return Err(shape_error(name, &want, shape));
    }
    let v = a.as_array();
    Ok(DMatrix::from_fn(r, c, |i, j| v[[i, j]]))
}

/// Checks that every stacked argument has the rows of the first.
pub fn same_rows(args: &[(&str, &Rows<'_>)]) -> PyResult<()> {
    let (first, r0) = args[0];
    for (name, r) in &args[1..] {
        if r.stacked != r0.stacked || r.rows != r0.rows {
            let want = if r0.stacked {
                format!("({}, {}) like {first}", r0.rows, r.width)
            } else {
                format!("({},) like {first}", r.width)
            };
            let got: Vec<usize> = if r.stacked {
                vec![r.rows, r.width]
            } else {
                vec![r.width]
            };
            return Err(shape_error(name, &want, &got));
        }
    }
    Ok(())
}

/// Rows out: (width,) when not stacked, else (rows, width).
pub fn out_rows(py: Python<'_>, data: Vec<f64>, rows: usize, stacked: bool) -> PyResult<Py<PyAny>> {
    if stacked {
        let w = data.len().checked_div(rows).unwrap_or(0);
        let a = Array2::from_shape_vec((rows, w), data)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
        Ok(a.into_pyarray(py).into_any().unbind())
    } else {
        Ok(data.into_pyarray(py).into_any().unbind())
    }
}

/// Appends `m` to `out` in row-major order (numpy's), from nalgebra's column-major.
pub fn push_row_major(out: &mut Vec<f64>, m: &DMatrix<f64>) {
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            out.push(m[(i, j)]);
        }
    }
}

/// Matrices out: (r, c) when not stacked, else (T, r, c); `data` row-major.
pub fn out_mats(
    py: Python<'_>,
    data: Vec<f64>,
    t: usize,
    r: usize,
    c: usize,
    stacked: bool,
) -> PyResult<Py<PyAny>> {
    let err =
        |e: numpy::ndarray::ShapeError| pyo3::exceptions::PyRuntimeError::new_err(e.to_string());
    if stacked {
        let a = Array3::from_shape_vec((t, r, c), data).map_err(err)?;
        Ok(a.into_pyarray(py).into_any().unbind())
    } else {
        let a = Array2::from_shape_vec((r, c), data).map_err(err)?;
        Ok(a.into_pyarray(py).into_any().unbind())
    }
}

/// One matrix out, (r, c).
pub fn out_mat(py: Python<'_>, m: &DMatrix<f64>) -> PyResult<Py<PyAny>> {
    let mut v = Vec::with_capacity(m.len());
    push_row_major(&mut v, m);
    out_mats(py, v, 1, m.nrows(), m.ncols(), false)
}
