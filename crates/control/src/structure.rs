//! Controllability and observability of a linear model ẋ = A·x + B·u, y = C·x.
//!
//! Three tests are computed, because the textbook one is the worst conditioned:
//! - the **staircase form** (Van Dooren 1981; Varga 2017, §A.3): orthogonal similarity
//!   transformations bring (A, B) to `[[A_c, ·], [0, A_u]]`, `[B_c; 0]` one block at a time, each
//!   block's rank from an SVD with the stated tolerance. The dimension of A_c is the rank of the
//!   controllability matrix, and the eigenvalues of A_u are the uncontrollable modes. This is the
//!   result the crate acts on;
//! - the **Popov–Belevitch–Hautus** test: the smallest singular value of `[A − λI, B]` at each
//!   eigenvalue λ of A (Hautus 1969), reported as a distance-to-uncontrollability indicator;
//! - the rank of the **Kalman matrix** `[B, AB, …, Aⁿ⁻¹B]`, for comparison only: its singular
//!   values spread over many decades even for well-controllable systems.
//!
//! Observability is controllability of the dual pair (Aᵀ, Cᵀ).
//!
//! Every SVD is faer's (through [`crate::linalg`]). Every rank is counted with singular values above `rel_tol · scale`, where
//! `scale = max(‖A‖_F, ‖B‖_F)` (the convention of SLICOT's AB01ND).

use crate::error::{ControlError, Result, format_poles};
use crate::linalg;
use crate::poles::{eigenvalues, to_pairs};
use nalgebra::{Complex, DMatrix};
use serde::{Deserialize, Serialize};

/// Tunables of the structure tests.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StructureOptions {
    /// Relative rank tolerance: a singular value σ counts when σ > `rel_tol · scale`,
    /// `scale = max(‖A‖_F, ‖B‖_F)`. Default 1e-10: far above rounding (≈ n²·ε ≈ 1e-14 for the
    /// arm's n = 10), far below any physically meaningful coupling.
    pub rel_tol: f64,
}

impl Default for StructureOptions {
    fn default() -> Self {
        Self { rel_tol: 1e-10 }
    }
}

/// The PBH test at one eigenvalue of A.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PbhTest {
    /// The eigenvalue λ of A, `[re, im]`.
    pub eigenvalue: [f64; 2],
    /// Smallest singular value of `[A − λI, B]` divided by `scale`.
    pub rel_sigma_min: f64,
    /// Numerical rank of `[A − λI, B]` at the tolerance.
    pub rank: usize,
}

/// Result of a controllability (or observability) analysis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StructureReport {
    /// State dimension n.
    pub n: usize,
    /// Dimension of the controllable (observable) subspace, from the staircase form.
    pub rank: usize,
    /// Uncontrollable (unobservable) modes: eigenvalues of the staircase's trailing block.
    pub modes: Vec<[f64; 2]>,
    /// The PBH test at every eigenvalue of A.
    pub pbh: Vec<PbhTest>,
    /// Smallest `rel_sigma_min` over the PBH tests (0 for an uncontrollable mode).
    pub pbh_margin: f64,
    /// Numerical rank of the Kalman matrix (for comparison; relative to its largest singular
    /// value).
    pub kalman_rank: usize,
    /// Relative tolerance used.
    pub rel_tol: f64,
    /// `max(‖A‖_F, ‖B‖_F)`.
    pub scale: f64,
}

impl StructureReport {
    /// Whether the subspace is the whole state space.
    pub fn is_full(&self) -> bool {
        self.rank == self.n
    }
}

pub(crate) fn check_shape(what: &str, m: &DMatrix<f64>, rows: usize, cols: usize) -> Result<()> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(ControlError::Dimension {
            what: what.to_owned(),
            expected_rows: rows,
            expected_cols: cols,
            rows: m.nrows(),
            cols: m.ncols(),
        });
    }
    linalg::check_finite(what, m)
}

/// The staircase reduction: returns (dimension of the controllable part, transformed A).
///
/// At step k the block `X` (rows k.. of the current "input", first B, then the sub-diagonal block
/// just created) is factored `X = U Σ Vᵀ`; the transformation `diag(I_k, Uᵀ)` compresses it onto
/// its first r = rank(X) rows. The process stops when r = 0 (the rest is uncontrollable) or the
/// whole space is covered.
fn staircase(a: &DMatrix<f64>, b: &DMatrix<f64>, abs_tol: f64) -> Result<(usize, DMatrix<f64>)> {
    let n = a.nrows();
    let mut at = a.clone();
    let mut input = b.clone();
    let mut k = 0;
    let mut prev = 0; // first column of the block that acts as the current input
    let mut first = true;
    while k < n {
        let rows = n - k;
        let x = if first {
            input.rows(k, rows).into_owned()
        } else {
            at.view((k, prev), (rows, k - prev)).into_owned()
        };
        // The full SVD (faer) gives a square U whose first r columns span the block's range.
        let svd = linalg::svd("staircase form", &x)?;
        let r = svd.s.iter().filter(|&&s| s > abs_tol).count();
        if r == 0 {
            break;
        }
        let u = svd.u;
        // Similarity with T = diag(I_k, Uᵀ): A ← T A Tᵀ (and the input ← T input).
        let mut t = DMatrix::identity(n, n);
        t.view_mut((k, k), (rows, rows)).copy_from(&u.transpose());
        at = &t * &at * t.transpose();
        if first {
            input = &t * &input;
            first = false;
        }
        prev = k;
        k += r.min(rows);
    }
    Ok((k, at))
}

/// Controllability of (A, B): staircase rank and uncontrollable modes, PBH test, Kalman rank.
///
/// Errors only on bad data (shapes, NaN) or a decomposition that fails to converge; an
/// uncontrollable system is a report with `rank < n` (see [`require_controllable`]).
pub fn controllability(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    opts: &StructureOptions,
) -> Result<StructureReport> {
    let n = a.nrows();
    check_shape("A", a, n, n)?;
    check_shape("B", b, n, b.ncols())?;
    if !(opts.rel_tol > 0.0 && opts.rel_tol < 1.0) {
        return Err(ControlError::InvalidOption {
            name: "rel_tol".to_owned(),
            reason: format!("{} is not in (0, 1)", opts.rel_tol),
        });
    }
    let scale = a.norm().max(b.norm());
    let abs_tol = opts.rel_tol * scale;
    if scale == 0.0 {
        // A = 0, B = 0: nothing is controllable.
        return Ok(StructureReport {
            n,
            rank: 0,
            modes: vec![[0.0, 0.0]; n],
            pbh: Vec::new(),
            pbh_margin: 0.0,
            kalman_rank: 0,
            rel_tol: opts.rel_tol,
            scale,
        });
    }
    let (rank, at) = staircase(a, b, abs_tol)?;
    let modes = if rank < n {
        let au = at.view((rank, rank), (n - rank, n - rank)).into_owned();
        to_pairs(&eigenvalues(&au)?)
    } else {
        Vec::new()
    };

    let pbh = pbh_tests(a, b, scale, abs_tol)?;
    let pbh_margin = pbh
        .iter()
        .map(|t| t.rel_sigma_min)
        .fold(f64::INFINITY, f64::min);

    let kalman_rank = kalman_rank(a, b, opts.rel_tol)?;

    Ok(StructureReport {
        n,
        rank,
        modes,
        pbh,
        pbh_margin: if pbh_margin.is_finite() {
            pbh_margin
        } else {
            0.0
        },
        kalman_rank,
        rel_tol: opts.rel_tol,
        scale,
    })
}

/// The PBH test at every eigenvalue λ of A: the smallest singular value of [A − λI, B]
/// (relative to `scale`) and its rank at `abs_tol` (Hautus 1969).
fn pbh_tests(a: &DMatrix<f64>, b: &DMatrix<f64>, scale: f64, abs_tol: f64) -> Result<Vec<PbhTest>> {
    let n = a.nrows();
    let m = b.ncols();
    let mut pbh = Vec::with_capacity(n);
    for lambda in eigenvalues(a)? {
        let mut pm = DMatrix::<Complex<f64>>::zeros(n, n + m);
        for i in 0..n {
            for j in 0..n {
                pm[(i, j)] = Complex::new(a[(i, j)], 0.0);
            }
            pm[(i, i)] -= lambda;
            for j in 0..m {
                pm[(i, n + j)] = Complex::new(b[(i, j)], 0.0);
            }
        }
        let sv = linalg::singular_values("PBH test", &pm)?;
        let smin = sv.iter().copied().fold(f64::INFINITY, f64::min);
        pbh.push(PbhTest {
            eigenvalue: [lambda.re, lambda.im],
            rel_sigma_min: smin / scale,
            rank: sv.iter().filter(|&&s| s > abs_tol).count(),
        });
    }
    Ok(pbh)
}

/// The rank of the Kalman matrix [B, AB, …, Aⁿ⁻¹B] at `rel_tol` of its largest singular
/// value, for comparison (it is ill-conditioned: the staircase is the reference).
fn kalman_rank(a: &DMatrix<f64>, b: &DMatrix<f64>, rel_tol: f64) -> Result<usize> {
    let n = a.nrows();
    let m = b.ncols();
    let mut kal = DMatrix::zeros(n, n * m);
    let mut blk = b.clone();
    for i in 0..n {
        kal.view_mut((0, i * m), (n, m)).copy_from(&blk);
        blk = a * &blk;
    }
    let ks = linalg::singular_values("Kalman matrix", &kal)?;
    let kmax = ks.first().copied().unwrap_or(0.0);
    Ok(ks.iter().filter(|&&s| s > rel_tol * kmax).count())
}

/// Observability of (A, C), as the controllability of the dual pair (Aᵀ, Cᵀ).
pub fn observability(
    a: &DMatrix<f64>,
    c: &DMatrix<f64>,
    opts: &StructureOptions,
) -> Result<StructureReport> {
    let n = a.nrows();
    check_shape("A", a, n, n)?;
    check_shape("C", c, c.nrows(), n)?;
    controllability(&a.transpose(), &c.transpose(), opts)
}

fn modes_text(modes: &[[f64; 2]]) -> String {
    let v: Vec<Complex<f64>> = modes.iter().map(|&[r, i]| Complex::new(r, i)).collect();
    format_poles(&v)
}

/// [`controllability`], as an error [`ControlError::NotControllable`] when rank < n.
pub fn require_controllable(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    opts: &StructureOptions,
) -> Result<StructureReport> {
    let r = controllability(a, b, opts)?;
    if r.is_full() {
        Ok(r)
    } else {
        Err(ControlError::NotControllable {
            rank: r.rank,
            n: r.n,
            modes: modes_text(&r.modes),
            tolerance: r.rel_tol,
        })
    }
}

/// [`observability`], as an error [`ControlError::NotObservable`] when rank < n.
pub fn require_observable(
    a: &DMatrix<f64>,
    c: &DMatrix<f64>,
    opts: &StructureOptions,
) -> Result<StructureReport> {
    let r = observability(a, c, opts)?;
    if r.is_full() {
        Ok(r)
    } else {
        Err(ControlError::NotObservable {
            rank: r.rank,
            n: r.n,
            modes: modes_text(&r.modes),
            tolerance: r.rel_tol,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn double_integrator_is_controllable_and_observable() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let c = DMatrix::from_row_slice(1, 2, &[1.0, 0.0]);
        let o = StructureOptions::default();
        assert_eq!(controllability(&a, &b, &o).unwrap().rank, 2);
        assert_eq!(observability(&a, &c, &o).unwrap().rank, 2);
        // Measuring only the velocity loses the position: rank 1, unobservable mode 0.
        let cv = DMatrix::from_row_slice(1, 2, &[0.0, 1.0]);
        let r = observability(&a, &cv, &o).unwrap();
        assert_eq!(r.rank, 1);
        assert!(r.modes[0][0].abs() < 1e-12);
        assert!(matches!(
            require_observable(&a, &cv, &o),
            Err(ControlError::NotObservable { rank: 1, n: 2, .. })
        ));
    }

    #[test]
    fn decoupled_mode_is_uncontrollable() {
        // ẋ1 = −x1 + u, ẋ2 = −3 x2: mode −3 is untouched by u.
        let a = DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, -3.0]);
        let b = DMatrix::from_row_slice(2, 1, &[1.0, 0.0]);
        let r = controllability(&a, &b, &StructureOptions::default()).unwrap();
        assert_eq!(r.rank, 1);
        assert!((r.modes[0][0] + 3.0).abs() < 1e-12);
        assert!(r.pbh_margin < 1e-14);
    }
}
