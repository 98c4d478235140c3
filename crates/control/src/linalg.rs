//! The dense decompositions of the crate, through faer: eigenvalues of real matrices (Schur
//! form by faer's multishift QR with aggressive early deflation), singular value decompositions
//! (real and complex), symmetric eigendecompositions, LU and column-pivoted QR.
//!
//! Why faer here and nalgebra elsewhere: the design-time work (structure checks, placements,
//! Riccati equations) runs once per design on matrices whose size depends on the arm, where
//! faer's decompositions are the robust ones — its Schur iteration deflates clusters of equal
//! eigenvalues (the closed loops of the canonical placement repeat poles across joints), where
//! nalgebra's `Schur` can stall. The hot path (the controller tick, the simulated arm) keeps
//! nalgebra's types, and every matrix crosses over here, once per design.
//!
//! Every function checks its input for NaN and infinities first (faer's iterations assume
//! finite data) and turns faer's non-convergence into [`ControlError::NoConvergence`], so no
//! decomposition panics or loops on data.
//!
//! ```
//! use ftarm_control::linalg::eigenvalues;
//! use nalgebra::DMatrix;
//! // [[0, 1], [−4, 0]] has eigenvalues ±2i.
//! let e = eigenvalues(&DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -4.0, 0.0])).unwrap();
//! assert!(e.iter().all(|l| l.re.abs() < 1e-12 && (l.im.abs() - 2.0).abs() < 1e-12));
//! ```

use crate::error::{ControlError, Result};
use faer::linalg::solvers::{DenseSolveCore, Solve, SolveLstsq};
use faer::{Mat, MatRef};
use nalgebra::{Complex, DMatrix};

/// A real or complex scalar that both libraries store the same way.
pub trait Scalar:
    faer::traits::ComplexField<Real = f64> + nalgebra::ComplexField<RealField = f64> + Copy
{
    /// Whether the value is finite (both parts, for a complex number).
    fn finite(&self) -> bool;
    /// The value as a complex number, for messages.
    fn as_complex(&self) -> Complex<f64>;
}

impl Scalar for f64 {
    fn finite(&self) -> bool {
        self.is_finite()
    }
    fn as_complex(&self) -> Complex<f64> {
        Complex::new(*self, 0.0)
    }
}

impl Scalar for Complex<f64> {
    fn finite(&self) -> bool {
        self.re.is_finite() && self.im.is_finite()
    }
    fn as_complex(&self) -> Complex<f64> {
        *self
    }
}

/// `Err(Dimension)` naming `what` unless `v` has `n` entries, then `Err(NonFinite)` naming it
/// at its first entry that is NaN or infinite.
pub(crate) fn check_vector(what: &str, v: &[f64], n: usize) -> Result<()> {
    if v.len() != n {
        return Err(ControlError::Dimension {
            what: what.to_owned(),
            expected_rows: n,
            expected_cols: 1,
            rows: v.len(),
            cols: 1,
        });
    }
    match v.iter().find(|x| !x.is_finite()) {
        Some(x) => Err(ControlError::NonFinite {
            what: what.to_owned(),
            value: *x,
        }),
        None => Ok(()),
    }
}

/// `Err(NonFinite)` naming `what` when an entry of `m` is NaN or infinite.
pub fn check_finite<T: Scalar>(what: &str, m: &DMatrix<T>) -> Result<()> {
    match m.iter().find(|v| !v.finite()) {
        Some(v) => {
            let c = v.as_complex();
            Err(ControlError::NonFinite {
                what: what.to_owned(),
                value: if c.re.is_finite() { c.im } else { c.re },
            })
        }
        None => Ok(()),
    }
}

/// nalgebra → faer (a copy).
pub fn to_faer<T: Scalar>(m: &DMatrix<T>) -> Mat<T> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// faer → nalgebra (a copy).
pub fn from_faer<T: Scalar>(m: MatRef<'_, T>) -> DMatrix<T> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

fn no_convergence(what: &str) -> ControlError {
    ControlError::NoConvergence {
        what: what.to_owned(),
    }
}

/// The eigenvalues of the real square matrix `m` (any order; complex ones in conjugate pairs).
///
/// Errors: a non-finite entry ([`ControlError::NonFinite`]), or faer's QR iteration not
/// converging ([`ControlError::NoConvergence`]; never observed on finite input).
#[track_caller]
pub fn eigenvalues(m: &DMatrix<f64>) -> Result<Vec<Complex<f64>>> {
    assert!(m.is_square(), "eigenvalues of a non-square matrix");
    check_finite("matrix entry", m)?;
    if m.nrows() == 0 {
        return Ok(Vec::new());
    }
    let mut e = to_faer(m)
        .eigenvalues()
        .map_err(|_| no_convergence("eigenvalues (faer QR iteration)"))?;
    // faer returns the pair of a complex conjugate couple with exactly opposite imaginary parts;
    // real eigenvalues come with an exact zero imaginary part.
    for v in &mut e {
        if v.im == 0.0 {
            v.im = 0.0; // −0 → +0, for stable printing
        }
    }
    Ok(e)
}

/// A singular value decomposition `m = U·diag(s)·Vᴴ`.
#[derive(Debug, Clone)]
pub struct Svd<T: Scalar> {
    /// Left singular vectors, rows × rows (full) or rows × min (thin).
    pub u: DMatrix<T>,
    /// Singular values, descending.
    pub s: Vec<f64>,
    /// Right singular vectors (columns), cols × cols (full) or cols × min (thin).
    pub v: DMatrix<T>,
}

/// The full SVD of `m` (square U and V), by faer's bidiagonal divide and conquer.
pub fn svd<T: Scalar>(what: &str, m: &DMatrix<T>) -> Result<Svd<T>> {
    check_finite(what, m)?;
    let (r, c) = m.shape();
    if r == 0 || c == 0 {
        return Ok(Svd {
            u: DMatrix::identity(r, r),
            s: Vec::new(),
            v: DMatrix::identity(c, c),
        });
    }
    let d = to_faer(m)
        .svd()
        .map_err(|_| no_convergence(&format!("SVD ({what})")))?;
    Ok(Svd {
        u: from_faer(d.U()),
        s: svals(d.S().column_vector().iter().copied()),
        v: from_faer(d.V()),
    })
}

/// The thin SVD of `m` (U rows × k, V cols × k, k = min(rows, cols)).
pub fn thin_svd<T: Scalar>(what: &str, m: &DMatrix<T>) -> Result<Svd<T>> {
    check_finite(what, m)?;
    let (r, c) = m.shape();
    if r == 0 || c == 0 {
        return Ok(Svd {
            u: DMatrix::zeros(r, 0),
            s: Vec::new(),
            v: DMatrix::zeros(c, 0),
        });
    }
    let d = to_faer(m)
        .thin_svd()
        .map_err(|_| no_convergence(&format!("SVD ({what})")))?;
    Ok(Svd {
        u: from_faer(d.U()),
        s: svals(d.S().column_vector().iter().copied()),
        v: from_faer(d.V()),
    })
}

fn svals<T: Scalar>(it: impl Iterator<Item = T>) -> Vec<f64> {
    // faer stores singular values in the scalar type; they are real and non-negative.
    it.map(|v| v.as_complex().re).collect()
}

/// The singular values of `m`, descending.
pub fn singular_values<T: Scalar>(what: &str, m: &DMatrix<T>) -> Result<Vec<f64>> {
    check_finite(what, m)?;
    if m.nrows() == 0 || m.ncols() == 0 {
        return Ok(Vec::new());
    }
    let s = to_faer(m)
        .singular_values()
        .map_err(|_| no_convergence(&format!("SVD ({what})")))?;
    Ok(s)
}

/// The eigenvalues (ascending) and orthonormal eigenvectors of the symmetric part
/// (m + mᵀ)/2 of the real square matrix `m`.
pub fn symmetric_eigen(what: &str, m: &DMatrix<f64>) -> Result<(Vec<f64>, DMatrix<f64>)> {
    check_finite(what, m)?;
    let n = m.nrows();
    if n == 0 {
        return Ok((Vec::new(), DMatrix::zeros(0, 0)));
    }
    let sym = (m + m.transpose()) * 0.5;
    let e = to_faer(&sym)
        .self_adjoint_eigen(faer::Side::Lower)
        .map_err(|_| no_convergence(&format!("symmetric eigendecomposition ({what})")))?;
    let vals = e.S().column_vector().iter().copied().collect();
    Ok((vals, from_faer(e.U())))
}

/// The smallest eigenvalue of the symmetric part of `m` (for positive (semi-)definiteness).
pub fn min_symmetric_eigenvalue(what: &str, m: &DMatrix<f64>) -> Result<f64> {
    let (v, _) = symmetric_eigen(what, m)?;
    Ok(v.first().copied().unwrap_or(f64::INFINITY))
}

/// Solves `a·x = b` by faer's LU with partial pivoting; `Singular` (with a reciprocal
/// condition estimate from the pivots) when a pivot vanishes or the result is not finite.
pub fn solve(what: &str, a: &DMatrix<f64>, b: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    check_finite(what, a)?;
    check_finite(what, b)?;
    let fa = to_faer(a);
    let lu = fa.partial_piv_lu();
    let rcond = pivot_rcond(lu.U());
    let x = from_faer(lu.solve(to_faer(b)).as_ref());
    if rcond <= f64::EPSILON || x.iter().any(|v| !v.is_finite()) {
        return Err(ControlError::Singular {
            what: what.to_owned(),
            rcond,
        });
    }
    Ok(x)
}

/// The inverse of `a` (LU with partial pivoting), or `Singular`.
pub fn inverse(what: &str, a: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    check_finite(what, a)?;
    let lu = to_faer(a).partial_piv_lu();
    let rcond = pivot_rcond(lu.U());
    let x = from_faer(lu.inverse().as_ref());
    if rcond <= f64::EPSILON || x.iter().any(|v| !v.is_finite()) {
        return Err(ControlError::Singular {
            what: what.to_owned(),
            rcond,
        });
    }
    Ok(x)
}

/// min |u_ii| / max |u_ii| over the diagonal of an LU's U: a cheap lower bound-like indicator
/// of 1/cond (exact zero when a pivot is zero).
fn pivot_rcond(u: MatRef<'_, f64>) -> f64 {
    let n = u.nrows().min(u.ncols());
    if n == 0 {
        return 1.0;
    }
    let d: Vec<f64> = (0..n).map(|i| u[(i, i)].abs()).collect();
    let max = d.iter().copied().fold(0.0, f64::max);
    let min = d.iter().copied().fold(f64::INFINITY, f64::min);
    if max == 0.0 { 0.0 } else { min / max }
}

/// The least-squares solution of the overdetermined `a·x ≈ b` (rows ≥ cols) by faer's
/// column-pivoted Householder QR; `Singular` when `a` is numerically rank deficient (|r_kk| of
/// the pivoted R below `rel_tol`·|r_11|).
pub fn least_squares(
    what: &str,
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    rel_tol: f64,
) -> Result<DMatrix<f64>> {
    check_finite(what, a)?;
    check_finite(what, b)?;
    assert!(a.nrows() >= a.ncols(), "least squares needs rows ≥ cols");
    let qr = to_faer(a).col_piv_qr();
    let r = qr.R();
    let k = a.ncols();
    let r11 = if k > 0 { r[(0, 0)].abs() } else { 1.0 };
    let rkk = if k > 0 { r[(k - 1, k - 1)].abs() } else { 1.0 };
    let rcond = if r11 == 0.0 { 0.0 } else { rkk / r11 };
    if rcond <= rel_tol {
        return Err(ControlError::Singular {
            what: what.to_owned(),
            rcond,
        });
    }
    let x = from_faer(qr.solve_lstsq(to_faer(b)).as_ref());
    if x.iter().any(|v| !v.is_finite()) {
        return Err(ControlError::Singular {
            what: what.to_owned(),
            rcond,
        });
    }
    Ok(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn svd_reconstructs_and_orders() {
        // m = U·diag(s)·Vᵀ with s descending; U, V orthogonal.
        let m = DMatrix::from_row_slice(3, 2, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.5]);
        let d = svd("m", &m).unwrap();
        assert_eq!((d.u.shape(), d.v.shape()), ((3, 3), (2, 2)));
        assert!(d.s[0] >= d.s[1]);
        let mut sig = DMatrix::zeros(3, 2);
        sig[(0, 0)] = d.s[0];
        sig[(1, 1)] = d.s[1];
        assert!((&d.u * sig * d.v.transpose() - &m).norm() < 1e-12);
        assert!((d.u.transpose() * &d.u - DMatrix::identity(3, 3)).norm() < 1e-12);
        let t = thin_svd("m", &m).unwrap();
        assert_eq!(t.u.shape(), (3, 2));
        assert!((t.s[0] - d.s[0]).abs() < 1e-12);
    }

    #[test]
    fn nan_is_an_error_everywhere() {
        let mut m = DMatrix::<f64>::identity(3, 3);
        m[(1, 2)] = f64::NAN;
        assert!(matches!(
            eigenvalues(&m),
            Err(ControlError::NonFinite { .. })
        ));
        assert!(matches!(svd("m", &m), Err(ControlError::NonFinite { .. })));
        assert!(matches!(
            singular_values("m", &m),
            Err(ControlError::NonFinite { .. })
        ));
        assert!(matches!(
            symmetric_eigen("m", &m),
            Err(ControlError::NonFinite { .. })
        ));
        let i = DMatrix::<f64>::identity(3, 3);
        assert!(matches!(
            solve("m", &m, &i),
            Err(ControlError::NonFinite { .. })
        ));
        let mc = m.map(|v| Complex::new(0.0, v));
        assert!(matches!(
            svd("mc", &mc),
            Err(ControlError::NonFinite { .. })
        ));
    }

    #[test]
    fn singular_solve_and_rank() {
        let s = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 4.0]);
        assert!(matches!(
            solve("s", &s, &DMatrix::identity(2, 2)),
            Err(ControlError::Singular { .. })
        ));
        assert!(matches!(
            inverse("s", &s),
            Err(ControlError::Singular { .. })
        ));
        assert!(matches!(
            least_squares("s", &s, &DMatrix::identity(2, 2), 1e-12),
            Err(ControlError::Singular { .. })
        ));
        let a = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1.0, 1.0, 1.0]);
        let b = DMatrix::from_row_slice(3, 1, &[1.0, 2.0, 3.0]);
        // Normal equations: (AᵀA) x = Aᵀ b.
        let x = least_squares("a", &a, &b, 1e-12).unwrap();
        let y = (a.transpose() * &a)
            .lu()
            .solve(&(a.transpose() * &b))
            .unwrap();
        assert!((x - y).norm() < 1e-12);
    }
}
