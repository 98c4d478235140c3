//! Robust pole placement: Kautsky, Nichols & Van Dooren (1985), method 0, with the complex-pair
//! update of Tits & Yang (1996).
//!
//! Write `B = U0·Z` (U0 orthonormal, n×r, r = rank B; the SVD of B) and U1 an orthonormal basis
//! of the complement. A − B·K = X·Λ·X⁻¹ is achievable for some K iff each eigenvector x_j lies in
//! `S_j = ker(U1ᵀ·(A − λ_j·I))` (dimension r for a controllable pair; Kautsky et al. 1985,
//! Thm 2); then `K = Z⁺·U0ᵀ·(A − X·Λ·X⁻¹)`. The freedom left — which vector of S_j — is used to
//! make X well conditioned, which bounds the sensitivity of every placed pole (their Thm 3.1):
//! the algorithm maximises |det X| over unit columns, one block at a time.
//!
//! - real pole j (method 0): with w the unit normal to all other columns,
//!   `det X = ±(wᵀ·x_j)·vol(others)`, maximised over unit x_j ∈ S_j by `x_j ∝ S_j·S_jᵀ·w`;
//! - conjugate pair λ, λ̄ with eigenvector x = x_r + i·x_i ∈ S_j, stored as the real columns
//!   (x_r, x_i): with W (n×2) an orthonormal basis of the complement of the other columns and
//!   c = Wᵀ·x, the pair's factor of det X is `Im(c̄1·c2) = μᴴ·H·μ` for x = S_j·μ, with
//!   `H = (Wᵀ S_j)ᴴ·J·(Wᵀ S_j)`, `J = [[0, −i/2], [i/2, 0]]` Hermitian. The best unit μ is the
//!   eigenvector of H with the largest |eigenvalue| (Tits & Yang 1996, §6.2, derived here in this
//!   form).
//!
//! Every update can only increase |det X|, so the sweeps converge; they stop when one sweep
//! changes |det X| by less than `rtol` (relative), or after `max_sweeps`. A pole may be repeated at
//! most rank(B) times: S_j has dimension r, and the closed loop is diagonalisable.
//!
//! Every SVD and the symmetric eigendecomposition are faer's (through [`crate::linalg`]).
//!
//! When rank B = n the choice X = I is optimal and K = Z⁺·U0ᵀ·(A − Λ) directly.

use crate::error::{ControlError, Result};
use crate::linalg;
use crate::place::PlaceOptions;
use crate::poles::PoleSet;
use nalgebra::{Complex, DMatrix};

/// A robust gain.
pub struct RobustGain {
    /// K (m×n), u = −K·x.
    pub k: DMatrix<f64>,
    /// κ₂ of the unit-column complex eigenvector matrix of A − B·K.
    pub condition: f64,
    /// Sweeps made.
    pub sweeps: usize,
}

/// Norm below which an update direction counts as zero (the columns have unit norm).
const NEGLIGIBLE: f64 = 1e-12;

/// Orthonormal basis (n × (n−k)) of the orthogonal complement of the columns of y (n × k):
/// the last n − k left singular vectors of y (faer's full SVD).
fn complement(y: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let (n, k) = y.shape();
    let svd = linalg::svd("complement", y)?;
    Ok(svd.u.columns(k, n - k).into_owned())
}

/// Orthonormal basis (n × dim) of the null space of `nm` (rows × n, rank n − dim): the last
/// `dim` right singular vectors (faer's full SVD; real or complex).
fn null_space<T: linalg::Scalar>(nm: &DMatrix<T>, dim: usize) -> Result<DMatrix<T>> {
    let n = nm.ncols();
    let svd = linalg::svd("pole kernel", nm)?;
    Ok(svd.v.columns(n - dim, dim).into_owned())
}

fn to_complex(m: &DMatrix<f64>) -> DMatrix<Complex<f64>> {
    m.map(|v| Complex::new(v, 0.0))
}

fn remove_columns(x: &DMatrix<f64>, cols: &[usize]) -> DMatrix<f64> {
    let keep: Vec<usize> = (0..x.ncols()).filter(|c| !cols.contains(c)).collect();
    x.select_columns(keep.iter())
}

enum Slot {
    /// A real pole: its kernel (real, n×r).
    Real(DMatrix<f64>),
    /// A conjugate pair λ = a + ib (b > 0), occupying two columns: the kernel of λ (n×r).
    Pair(DMatrix<Complex<f64>>),
}

/// Each pole's first column in X, with its slot.
type Slots = Vec<(usize, Slot)>;

/// The robust placement (see the module docs). `set` is in canonical order.
pub fn place(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    set: &PoleSet,
    opts: &PlaceOptions,
) -> Result<RobustGain> {
    let n = a.nrows();
    // B = U Σ Vᵀ with a full U (faer).
    let svd = linalg::svd("input matrix", b)?;
    let tol = opts.structure.rel_tol * a.norm().max(b.norm());
    let r = svd.s.iter().filter(|&&s| s > tol).count();
    let u0 = svd.u.columns(0, r).into_owned();
    let u1 = svd.u.columns(r, n - r).into_owned();
    let zpinv = z_pinv(&svd.v, &svd.s, r);
    check_multiplicity(set, r)?;
    let poles = set.as_slice();

    let lam = block_form(poles, n);

    if r == n {
        let k = &zpinv * u0.transpose() * (a - &lam);
        return Ok(RobustGain {
            k,
            condition: 1.0,
            sweeps: 0,
        });
    }

    let (slots, mut x) = kernels(a, &u1, poles, r)?;

    let abs_det = |x: &DMatrix<f64>| x.clone().lu().determinant().abs();
    let mut sweeps = 0;
    let mut det = abs_det(&x);
    while sweeps < opts.max_sweeps {
        for (j, slot) in &slots {
            match slot {
                Slot::Real(s) => update_real(&mut x, *j, s)?,
                Slot::Pair(s) => update_pair(&mut x, *j, s, r)?,
            }
        }
        sweeps += 1;
        let new_det = abs_det(&x);
        let change = (new_det - det).abs() / new_det.max(f64::MIN_POSITIVE);
        det = new_det;
        if change < opts.rtol && det > f64::EPSILON.sqrt() {
            break;
        }
    }

    // M = X Λ X⁻¹ (solve Xᵀ Mᵀ = (XΛ)ᵀ), K = Z⁺ U0ᵀ (A − M).
    let lu = x.transpose().lu();
    let mt = lu
        .solve(&(&x * &lam).transpose())
        .ok_or_else(|| ControlError::PlacementFailed {
            reason: format!(
                "the eigenvector matrix stayed singular (|det X| = {det:e}); the poles cannot be \
                 assigned with independent eigenvectors"
            ),
        })?;
    let k = &zpinv * u0.transpose() * (a - mt.transpose());

    let (smin, smax) = eigenvector_extremes(&x, &slots, n)?;
    Ok(RobustGain {
        k,
        condition: if smin > 0.0 {
            smax / smin
        } else {
            f64::INFINITY
        },
        sweeps,
    })
}

/// Z⁺ = V_r Σ_r⁻¹ (m×r) for Z = Σ_r V_rᵀ, from B's SVD truncated at rank r.
fn z_pinv(v: &DMatrix<f64>, sigma: &[f64], r: usize) -> DMatrix<f64> {
    let m = v.nrows();
    let mut zpinv = DMatrix::zeros(m, r);
    for i in 0..r {
        for row in 0..m {
            zpinv[(row, i)] = v[(row, i)] / sigma[i];
        }
    }
    zpinv
}

/// No pole repeated more than rank(B) times: the method assigns independent eigenvectors.
fn check_multiplicity(set: &PoleSet, r: usize) -> Result<()> {
    let (p, mult) = set.max_multiplicity();
    if mult > r {
        return Err(ControlError::PoleMultiplicity {
            re: p.re,
            im: p.im,
            multiplicity: mult,
            max: r,
            reason: format!(
                "the robust method assigns independent eigenvectors, and an eigenvalue of A − B·K \
                 has at most rank(B) = {r} of them"
            ),
        });
    }
    Ok(())
}

/// The real block form Λ of the poles: λ on the diagonal, [[a, b], [−b, a]] for a pair
/// (columns x_r, x_i).
fn block_form(poles: &[Complex<f64>], n: usize) -> DMatrix<f64> {
    let mut lam = DMatrix::zeros(n, n);
    let mut j = 0;
    while j < n {
        let p = poles[j];
        if p.im == 0.0 {
            lam[(j, j)] = p.re;
            j += 1;
        } else {
            lam[(j, j)] = p.re;
            lam[(j + 1, j + 1)] = p.re;
            lam[(j, j + 1)] = p.im;
            lam[(j + 1, j)] = -p.im;
            j += 2;
        }
    }
    lam
}

/// Each pole's slot, the kernel of U1ᵀ(A − λI), and the initial X: the (normalised) sum of the
/// kernel's basis vectors, or, for the k-th repetition of a pole, its k-th basis vector, so
/// that repeated poles start apart.
fn kernels(
    a: &DMatrix<f64>,
    u1: &DMatrix<f64>,
    poles: &[Complex<f64>],
    r: usize,
) -> Result<(Slots, DMatrix<f64>)> {
    let n = a.nrows();
    let u1t = u1.transpose();
    let mut slots: Slots = Vec::new();
    let mut x = DMatrix::zeros(n, n);
    let mut j = 0;
    while j < n {
        let p = poles[j];
        let occurrence = poles[..j].iter().filter(|q| **q == p).count();
        if p.im == 0.0 {
            let mut nm = a.clone();
            for i in 0..n {
                nm[(i, i)] -= p.re;
            }
            let s = null_space(&(&u1t * nm), r)?;
            let xr = initial_column(&s, occurrence);
            x.set_column(j, &xr.column(0));
            slots.push((j, Slot::Real(s)));
            j += 1;
        } else {
            let mut nm = to_complex(a);
            for i in 0..n {
                nm[(i, i)] -= p;
            }
            let s = null_space(&(to_complex(&u1t) * nm), r)?;
            let v = initial_column(&s, occurrence);
            x.set_column(j, &v.map(|c| c.re).column(0));
            x.set_column(j + 1, &v.map(|c| c.im).column(0));
            slots.push((j, Slot::Pair(s)));
            j += 2;
        }
    }
    Ok((slots, x))
}

/// A real pole's column of X: the kernel vector closest to the complement of the other
/// columns, x_j ∝ S_j·S_jᵀ·w (Kautsky, Nichols & Van Dooren 1985, method 0).
fn update_real(x: &mut DMatrix<f64>, j: usize, s: &DMatrix<f64>) -> Result<()> {
    let w = complement(&remove_columns(x, &[j]))?;
    let y = s * (s.transpose() * &w);
    let ny = y.norm();
    if ny > NEGLIGIBLE {
        x.set_column(j, &(y / ny).column(0));
    }
    Ok(())
}

/// A conjugate pair's two columns of X: the kernel vector maximising the pair's angle to the
/// other columns: the eigenvector of the largest |eigenvalue| of H (Tits & Yang 1996, §6.2),
/// computed in its real symmetric embedding.
fn update_pair(x: &mut DMatrix<f64>, j: usize, s: &DMatrix<Complex<f64>>, r: usize) -> Result<()> {
    let w = complement(&remove_columns(x, &[j, j + 1]))?;
    let g = to_complex(&w.transpose()) * s; // 2×r
    let half_i = Complex::new(0.0, 0.5);
    let mut jm = DMatrix::zeros(2, 2);
    jm[(0, 1)] = -half_i;
    jm[(1, 0)] = half_i;
    let h = g.adjoint() * jm * &g; // r×r Hermitian
    // Real symmetric embedding [[Re H, −Im H], [Im H, Re H]].
    let mut emb = DMatrix::zeros(2 * r, 2 * r);
    for p in 0..r {
        for q in 0..r {
            let hv = h[(p, q)];
            emb[(p, q)] = hv.re;
            emb[(p + r, q + r)] = hv.re;
            emb[(p, q + r)] = -hv.im;
            emb[(p + r, q)] = hv.im;
        }
    }
    let (values, vectors) = linalg::symmetric_eigen("pair update", &emb)?;
    let (best, val) = values
        .iter()
        .enumerate()
        .map(|(i, v)| (i, v.abs()))
        .max_by(|p, q| p.1.total_cmp(&q.1))
        .expect("r ≥ 1");
    if val > NEGLIGIBLE {
        let ev = vectors.column(best);
        let mu = DMatrix::from_fn(r, 1, |p, _| Complex::new(ev[p], ev[p + r]));
        let mut v = s * mu;
        v /= Complex::new(v.norm(), 0.0);
        x.set_column(j, &v.map(|c| c.re).column(0));
        x.set_column(j + 1, &v.map(|c| c.im).column(0));
    }
    Ok(())
}

/// The smallest and largest singular values of the unit-column complex eigenvector matrix
/// (each pair's columns x_r ± i·x_i), whose ratio is the placement's condition number.
fn eigenvector_extremes(x: &DMatrix<f64>, slots: &[(usize, Slot)], n: usize) -> Result<(f64, f64)> {
    let mut xc = DMatrix::<Complex<f64>>::zeros(n, n);
    for (j, slot) in slots {
        match slot {
            Slot::Real(..) => {
                for i in 0..n {
                    xc[(i, *j)] = Complex::new(x[(i, *j)], 0.0);
                }
            }
            Slot::Pair(..) => {
                for i in 0..n {
                    let v = Complex::new(x[(i, *j)], x[(i, *j + 1)]);
                    xc[(i, *j)] = v;
                    xc[(i, *j + 1)] = v.conj();
                }
            }
        }
    }
    let sv = linalg::singular_values("eigenvector matrix", &xc)?;
    let smin = sv.iter().copied().fold(f64::INFINITY, f64::min);
    let smax = sv.iter().copied().fold(0.0, f64::max);
    Ok((smin, smax))
}

/// The starting eigenvector in the kernel basis `s`: the normalised sum of the basis vectors
/// (no entry is zero by accident), or for the k-th repetition of a pole its k-th basis vector,
/// so that repeated poles start apart.
fn initial_column<T: nalgebra::ComplexField<RealField = f64> + Copy>(
    s: &DMatrix<T>,
    occurrence: usize,
) -> DMatrix<T> {
    let r = s.ncols();
    let mut v = if occurrence == 0 {
        s * DMatrix::from_element(r, 1, T::one())
    } else {
        s.columns(occurrence % r, 1).into_owned()
    };
    let nv = v.norm();
    if nv > NEGLIGIBLE {
        v.unscale_mut(nv);
    } else {
        v = s.columns(0, 1).into_owned();
    }
    v
}
