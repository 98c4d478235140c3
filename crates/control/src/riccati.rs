//! Algebraic Riccati equations: the continuous one (CARE)
//!
//! ```text
//! Aᵀ·X + X·A − X·B·R⁻¹·Bᵀ·X + Q = 0
//! ```
//!
//! and the discrete one (DARE)
//!
//! ```text
//! Aᵀ·X·A − X − Aᵀ·X·B·(R + Bᵀ·X·B)⁻¹·Bᵀ·X·A + Q = 0,
//! ```
//!
//! each for its stabilising solution X = Xᵀ ⪰ 0 (A − B·K stable with the optimal K).
//!
//! **Method: the stable invariant subspace by the matrix sign function** (Roberts 1971; Byers
//! 1987; Higham 2008, *Functions of Matrices*, §2.4 and §5.3). The stabilising X spans the stable
//! invariant subspace of the Hamiltonian H = [[A, −G], [−Q, −Aᵀ]] (G = B·R⁻¹·Bᵀ) as [I; X]: with
//! S = sign(H), (S + I)·[I; X] = 0, so X is the least-squares solution of
//!
//! ```text
//! [S12; S22 + I]·X = −[S11 + I; S21]
//! ```
//!
//! solved by faer's column-pivoted QR. sign(H) is computed by the scaled Newton iteration
//! Z ← (μ·Z + Z⁻¹/μ)/2, μ = (‖Z⁻¹‖_F/‖Z‖_F)^½, with faer's LU. For the DARE the same is done on
//! the Cayley transform (L − M)⁻¹·(L + M) of the symplectic pencil L − λ·M,
//! L = [[A, 0], [−Q, I]], M = [[I, G], [0, Aᵀ]] (Gardiner & Laub 1986), which maps the inside of
//! the unit circle to the left half-plane and needs no inverse of A.
//!
//! Why this and not the ordered real Schur form (Laub 1979): faer computes the real Schur form
//! but does not reorder it, and writing the block swaps (LAPACK's `trexc`) by hand is what the
//! crate stopped doing for eigenvalues. The sign function needs only LU and QR, converges
//! quadratically from any start (no stabilising initial gain, unlike Newton–Kleinman), and is
//! about as accurate as the Schur method on well-posed problems (Byers 1987). Its weakness —
//! eigenvalues close to the imaginary axis — is exactly the ill-posed case, which is checked
//! first on faer's eigenvalues of H and refused with a typed error.
//!
//! Before any iteration the data are checked, each with its own typed error: shapes and finite
//! values; Q = Qᵀ ⪰ 0 ([`ControlError::NotPositiveSemiDefinite`]); R = Rᵀ ≻ 0
//! ([`ControlError::NotPositiveDefinite`]); (A, B) stabilisable and (A, Q) detectable (the
//! staircase form's unreachable / unobservable modes, [`ControlError::NotStabilisable`],
//! [`ControlError::NotDetectable`]; Q has the kernel of Q^½, so (A, Q) is detectable iff
//! (A, Q^½) is); H with no eigenvalue on the imaginary axis (the pencil none on the unit circle,
//! [`ControlError::HamiltonianOnBoundary`]).

use crate::error::{ControlError, Result, format_poles};
use crate::linalg;
use crate::poles::PoleSet;
use crate::structure::{StructureOptions, check_shape, controllability, observability};
use nalgebra::{Complex, DMatrix};

/// Continuous or discrete time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Time {
    /// ẋ = A·x + B·u: stable means Re λ < 0.
    Continuous,
    /// x[k+1] = A·x[k] + B·u[k]: stable means |λ| < 1.
    Discrete,
}

/// Tunables of the Riccati solvers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RiccatiOptions {
    /// Rank tolerance of the stabilisability and detectability tests (the staircase form).
    pub structure: StructureOptions,
    /// A mode counts as stable when Re λ < −`stable_margin`·max(1, ‖A‖_F) (continuous) or
    /// |λ| < 1 − `stable_margin` (discrete); an eigenvalue of H counts as on the imaginary axis
    /// when |Re λ| ≤ `stable_margin`·‖H‖_F. Default 1e-10, well above rounding (≈ 1e-15) for
    /// the arm's n = 10, far below any physical mode.
    pub stable_margin: f64,
    /// The sign iteration stops when a step changes Z by less than this (relative, Frobenius).
    /// Default 1e-13.
    pub tol: f64,
    /// At most this many sign iterations. Default 100 (quadratic convergence needs ≈ 10–20).
    pub max_iterations: usize,
}

impl Default for RiccatiOptions {
    fn default() -> Self {
        Self {
            structure: StructureOptions::default(),
            stable_margin: 1e-10,
            tol: 1e-13,
            max_iterations: 100,
        }
    }
}

/// The stabilising solution of a CARE or DARE.
#[derive(Debug, Clone, PartialEq)]
pub struct RiccatiSolution {
    /// X = Xᵀ ⪰ 0 (n×n).
    pub x: DMatrix<f64>,
    /// The stable eigenvalues of the Hamiltonian (continuous) or of the symplectic pencil
    /// (discrete): the poles the optimal closed loop A − B·K must have, in [`PoleSet`] order.
    pub stable_eigenvalues: Vec<Complex<f64>>,
    /// ‖Ric(X)‖_F relative to the sum of the norms of its terms.
    pub relative_residual: f64,
    /// Sign iterations made.
    pub iterations: usize,
}

/// Names of the matrices in messages: ("(A, B)", "(A, Q)", "Q", "R") for a regulator, the
/// Kalman filter's own names for its dual problem.
#[derive(Debug, Clone, Copy)]
pub struct Names {
    /// The pair that must be stabilisable, e.g. `(A, B)`.
    pub stabilisable: &'static str,
    /// The pair that must be detectable, e.g. `(A, Q)`.
    pub detectable: &'static str,
    /// The PSD weight, e.g. `Q`.
    pub q: &'static str,
    /// The PD weight, e.g. `R`.
    pub r: &'static str,
    /// Whether this is the dual (Kalman) problem: the stabilisability of (Aᵀ, Cᵀ) is then the
    /// detectability of (A, C), and the detectability of (Aᵀ, W) the stabilisability of (A, W).
    pub dual: bool,
}

impl Names {
    /// The regulator's names.
    pub const REGULATOR: Names = Names {
        stabilisable: "(A, B)",
        detectable: "(A, Q)",
        q: "Q",
        r: "R",
        dual: false,
    };
    /// The Kalman filter's names (the problem is solved on (Aᵀ, Cᵀ, W, V)).
    pub const KALMAN: Names = Names {
        stabilisable: "(A, C)",
        detectable: "(A, W)",
        q: "W",
        r: "V",
        dual: true,
    };
}

/// Solves the CARE for (A, B, Q, R). See the module docs for the checks and the method.
pub fn care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    opts: &RiccatiOptions,
) -> Result<RiccatiSolution> {
    solve(Time::Continuous, a, b, q, r, Names::REGULATOR, opts)
}

/// Solves the DARE for (A, B, Q, R). See the module docs for the checks and the method.
pub fn dare(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    opts: &RiccatiOptions,
) -> Result<RiccatiSolution> {
    solve(Time::Discrete, a, b, q, r, Names::REGULATOR, opts)
}

/// Checks `m` is symmetric to rounding (relative 1e-12) and returns its smallest eigenvalue.
fn symmetric_min_eigenvalue(what: &str, m: &DMatrix<f64>) -> Result<f64> {
    let asym = (m - m.transpose()).norm();
    if asym > 1e-12 * m.norm().max(f64::MIN_POSITIVE) {
        return Err(ControlError::NotSymmetric {
            what: what.to_owned(),
            asymmetry: asym,
        });
    }
    linalg::min_symmetric_eigenvalue(what, m)
}

/// Validates (Q, R): Q = Qᵀ ⪰ 0, R = Rᵀ ≻ 0 (relative to their norms).
pub(crate) fn check_weights(q: &DMatrix<f64>, r: &DMatrix<f64>, names: Names) -> Result<()> {
    let qmin = symmetric_min_eigenvalue(names.q, q)?;
    if qmin < -1e-12 * q.norm() {
        return Err(ControlError::NotPositiveSemiDefinite {
            what: names.q.to_owned(),
            min_eigenvalue: qmin,
        });
    }
    let rmin = symmetric_min_eigenvalue(names.r, r)?;
    if rmin <= 1e-14 * r.norm() || r.nrows() == 0 {
        return Err(ControlError::NotPositiveDefinite {
            what: names.r.to_owned(),
            min_eigenvalue: rmin,
        });
    }
    Ok(())
}

fn is_stable(time: Time, l: Complex<f64>, margin: f64, scale: f64) -> bool {
    match time {
        Time::Continuous => l.re < -margin * scale.max(1.0),
        Time::Discrete => l.norm() < 1.0 - margin,
    }
}

/// The shared solver (see the module docs); `names` words the errors.
pub fn solve(
    time: Time,
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    names: Names,
    opts: &RiccatiOptions,
) -> Result<RiccatiSolution> {
    let n = a.nrows();
    let m = b.ncols();
    check_shape("A", a, n, n)?;
    check_shape("B", b, n, m)?;
    check_shape(names.q, q, n, n)?;
    check_shape(names.r, r, m, m)?;
    check_options(opts)?;
    check_weights(q, r, names)?;
    check_structure(time, a, b, q, names, opts)?;

    // G = B·R⁻¹·Bᵀ, then the weights scaled by α (Q → α·Q, G → G/α) so that ‖α·Q‖_F = ‖G/α‖_F:
    // both equations are homogeneous of degree one in (X, Q, R), so X(α·Q, α·R) = α·X and K is
    // unchanged, while H is no longer dominated by one block (a Kalman filter with encoder-level
    // measurement noise has ‖G‖ ≈ 1e13 against ‖W‖ ≈ 1, and the imaginary-axis test and the sign
    // iteration would work at the rounding level of the larger block).
    let rinv_bt = linalg::solve(names.r, r, &b.transpose())?;
    let g = b * &rinv_bt;
    let g = (&g + g.transpose()) * 0.5;
    let alpha = match (g.norm(), q.norm()) {
        (gn, qn) if gn > 0.0 && qn > 0.0 => (gn / qn).sqrt(),
        _ => 1.0,
    };
    let g = &g / alpha;
    let q_orig = q;
    let q = &(q * alpha);

    let (h, what, boundary) = boundary_matrix(time, a, &g, q)?;
    let stable_eigenvalues = stable_poles(time, &h, (what, boundary), opts)?;
    let (s, iterations) = sign(&h, opts)?;
    let x = invariant_subspace(&s)?;
    let x = (&x + x.transpose()) * (0.5 / alpha);
    let relative_residual = residual(time, a, b, q_orig, r, &x)?;
    Ok(RiccatiSolution {
        x,
        stable_eigenvalues,
        relative_residual,
        iterations,
    })
}

/// The options' ranges: a stability margin in (0, 0.01), tol in (0, 1), at least one iteration.
fn check_options(opts: &RiccatiOptions) -> Result<()> {
    if !(opts.stable_margin > 0.0 && opts.stable_margin < 1e-2) {
        return Err(ControlError::InvalidOption {
            name: "stable_margin".to_owned(),
            reason: format!("{} is not in (0, 0.01)", opts.stable_margin),
        });
    }
    if !(opts.tol > 0.0 && opts.tol < 1.0) || opts.max_iterations == 0 {
        return Err(ControlError::InvalidOption {
            name: "tol / max_iterations".to_owned(),
            reason: format!(
                "tol = {} must be in (0, 1) and max_iterations = {} at least 1",
                opts.tol, opts.max_iterations
            ),
        });
    }
    Ok(())
}

/// Stabilisable (A, B): every unreachable mode stable; detectable (A, Q): every mode Q cannot
/// see stable.
fn check_structure(
    time: Time,
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    names: Names,
    opts: &RiccatiOptions,
) -> Result<()> {
    let scale = a.norm();
    let unstable = |modes: &[[f64; 2]]| -> Vec<Complex<f64>> {
        modes
            .iter()
            .map(|&[re, im]| Complex::new(re, im))
            .filter(|l| !is_stable(time, *l, opts.stable_margin, scale))
            .collect()
    };
    // For the dual (Kalman) problem, stabilisability of (A, B) is detectability of the
    // original pair and vice versa: the error variant follows `names.dual`.
    let structure_error = |detectable: bool, pair: &str, bad: &[Complex<f64>]| {
        let (pair, modes) = (pair.to_owned(), format_poles(bad));
        if detectable != names.dual {
            ControlError::NotDetectable { pair, modes }
        } else {
            ControlError::NotStabilisable { pair, modes }
        }
    };
    let ctrb = controllability(a, b, &opts.structure)?;
    let bad = unstable(&ctrb.modes);
    if !bad.is_empty() {
        return Err(structure_error(false, names.stabilisable, &bad));
    }
    let obsv = observability(a, q, &opts.structure)?;
    let bad = unstable(&obsv.modes);
    if !bad.is_empty() {
        return Err(structure_error(true, names.detectable, &bad));
    }
    Ok(())
}

/// The matrix whose stable invariant subspace is span [I; X]: the Hamiltonian (continuous
/// time), or the Cayley transform (L − M)⁻¹(L + M) of the symplectic pencil (discrete time);
/// with the words for the errors (what it is, and the boundary of its stable region).
fn boundary_matrix(
    time: Time,
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
) -> Result<(DMatrix<f64>, &'static str, &'static str)> {
    let n = a.nrows();
    let mut h = DMatrix::zeros(2 * n, 2 * n);
    let (what, boundary) = match time {
        Time::Continuous => {
            h.view_mut((0, 0), (n, n)).copy_from(a);
            h.view_mut((0, n), (n, n)).copy_from(&(-g));
            h.view_mut((n, 0), (n, n)).copy_from(&(-q));
            h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
            ("Hamiltonian matrix", "imaginary axis")
        }
        Time::Discrete => {
            // L − M = [[A − I, −G], [−Q, I − Aᵀ]], L + M = [[A + I, G], [−Q, I + Aᵀ]].
            let id = DMatrix::<f64>::identity(n, n);
            let mut lm = DMatrix::zeros(2 * n, 2 * n);
            lm.view_mut((0, 0), (n, n)).copy_from(&(a - &id));
            lm.view_mut((0, n), (n, n)).copy_from(&(-g));
            lm.view_mut((n, 0), (n, n)).copy_from(&(-q));
            lm.view_mut((n, n), (n, n))
                .copy_from(&(&id - a.transpose()));
            let mut lp = DMatrix::zeros(2 * n, 2 * n);
            lp.view_mut((0, 0), (n, n)).copy_from(&(a + &id));
            lp.view_mut((0, n), (n, n)).copy_from(g);
            lp.view_mut((n, 0), (n, n)).copy_from(&(-q));
            lp.view_mut((n, n), (n, n))
                .copy_from(&(&id + a.transpose()));
            h = linalg::solve(
                "L − M (Cayley transform of the symplectic pencil)",
                &lm,
                &lp,
            )
            .map_err(|e| match e {
                // L − M singular: the pencil has the eigenvalue 1.
                ControlError::Singular { rcond, .. } => ControlError::HamiltonianOnBoundary {
                    what: "symplectic pencil".to_owned(),
                    boundary: "unit circle".to_owned(),
                    eigenvalue: "1".to_owned(),
                    margin: rcond,
                },
                e => e,
            })?;
            ("symplectic pencil", "unit circle")
        }
    };
    Ok((h, what, boundary))
}

/// The n stable eigenvalues of `h`, mapped back to the closed-loop poles, with none on the
/// boundary (within `opts.stable_margin`, relative to ‖h‖).
fn stable_poles(
    time: Time,
    h: &DMatrix<f64>,
    (what, boundary): (&str, &str),
    opts: &RiccatiOptions,
) -> Result<Vec<Complex<f64>>> {
    let n = h.nrows() / 2;
    let eig = linalg::eigenvalues(h)?;
    let hnorm = h.norm().max(f64::MIN_POSITIVE);
    let (closest, margin) = eig
        .iter()
        .map(|l| (*l, l.re.abs() / hnorm))
        .min_by(|x, y| x.1.total_cmp(&y.1))
        .unwrap_or((Complex::new(0.0, 0.0), f64::INFINITY));
    let to_pole = |c: Complex<f64>| match time {
        Time::Continuous => c,
        // The Cayley transform back: λ = (c + 1)/(c − 1).
        Time::Discrete => (c + 1.0) / (c - 1.0),
    };
    let stable: Vec<Complex<f64>> = eig
        .iter()
        .filter(|l| l.re < 0.0)
        .map(|l| to_pole(*l))
        .collect();
    if margin <= opts.stable_margin || stable.len() != n {
        return Err(ControlError::HamiltonianOnBoundary {
            what: what.to_owned(),
            boundary: boundary.to_owned(),
            eigenvalue: format_poles(&[to_pole(closest)]),
            margin,
        });
    }
    Ok(PoleSet::new(&stable)
        .map(|s| s.as_slice().to_vec())
        .unwrap_or(stable))
}

/// X from the matrix sign S of the Hamiltonian: (S + I)·[I; X] = 0 ⇒ [S12; S22 + I]·X =
/// −[S11 + I; S21], in the least-squares sense (Roberts 1971; Higham 2008, §2.4), unsymmetrised.
fn invariant_subspace(s: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let n = s.nrows() / 2;
    let mut lhs = DMatrix::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n))
        .copy_from(&s.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n))
        .copy_from(&s.view((n, n), (n, n)));
    let mut rhs = DMatrix::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n))
        .copy_from(&s.view((0, 0), (n, n)));
    rhs.view_mut((n, 0), (n, n))
        .copy_from(&s.view((n, 0), (n, n)));
    for i in 0..n {
        lhs[(n + i, i)] += 1.0;
        rhs[(i, i)] += 1.0;
    }
    linalg::least_squares(
        "stable invariant subspace [S12; S22 + I]",
        &lhs,
        &(-rhs),
        f64::EPSILON * (2 * n) as f64,
    )
}

/// sign(h) by the Newton iteration with Frobenius-norm scaling (Higham 2008, eq. 5.31 and
/// §5.5): Z ← (μ·Z + Z⁻¹/μ)/2. Scaling is switched off once a step changes Z by less than 1e-2
/// (it would only disturb the final quadratic steps); the iteration stops when the change is below
/// `opts.tol`, or when it stops decreasing below √tol (the rounding floor).
fn sign(h: &DMatrix<f64>, opts: &RiccatiOptions) -> Result<(DMatrix<f64>, usize)> {
    let mut z = h.clone();
    let mut change = f64::INFINITY;
    for it in 1..=opts.max_iterations {
        let zi = linalg::inverse("sign iteration matrix", &z)?;
        let mu = if change > 1e-2 {
            (zi.norm() / z.norm()).sqrt()
        } else {
            1.0
        };
        let next = (&z * mu + zi / mu) * 0.5;
        let new_change = (&next - &z).norm() / next.norm().max(f64::MIN_POSITIVE);
        z = next;
        if new_change <= opts.tol || (new_change < opts.tol.sqrt() && new_change >= change) {
            return Ok((z, it));
        }
        change = new_change;
    }
    Err(ControlError::NoConvergence {
        what: format!(
            "matrix sign iteration ({} steps, last relative change {change:e})",
            opts.max_iterations
        ),
    })
}

/// ‖Ric(X)‖_F divided by the sum of the Frobenius norms of its terms.
pub fn residual(
    time: Time,
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    x: &DMatrix<f64>,
) -> Result<f64> {
    let (res, scale) = match time {
        Time::Continuous => {
            let xa = x * a;
            let xb = x * b;
            let quad = &xb * linalg::solve("R", r, &xb.transpose())?;
            let res = xa.transpose() + &xa - &quad + q;
            (res, 2.0 * xa.norm() + quad.norm() + q.norm())
        }
        Time::Discrete => {
            let axa = a.transpose() * x * a;
            let bxa = b.transpose() * x * a;
            let s = r + b.transpose() * x * b;
            let quad = bxa.transpose() * linalg::solve("R + BᵀXB", &s, &bxa)?;
            let res = &axa - x - &quad + q;
            (res, axa.norm() + x.norm() + quad.norm() + q.norm())
        }
    };
    Ok(res.norm() / scale.max(f64::MIN_POSITIVE))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn double_integrator_care_closed_form() {
        // ẍ = u, Q = I, R = 1: X = [[√3, 1], [1, √3]], K = [1, √3], poles (−√3 ± i)/2.
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let s = care(
            &a,
            &b,
            &DMatrix::identity(2, 2),
            &DMatrix::identity(1, 1),
            &RiccatiOptions::default(),
        )
        .unwrap();
        let r3 = 3f64.sqrt();
        let want = DMatrix::from_row_slice(2, 2, &[r3, 1.0, 1.0, r3]);
        assert!((&s.x - want).norm() < 1e-12, "{}", s.x);
        assert!(s.relative_residual < 1e-14);
        for l in &s.stable_eigenvalues {
            assert!((l.re + r3 / 2.0).abs() < 1e-12 && (l.im.abs() - 0.5).abs() < 1e-12);
        }
    }

    #[test]
    fn scalar_dare_closed_form() {
        // x⁺ = a x + b u, q, r scalars: b²x² + (r(1 − a²) − q b²) x − q r = 0, positive root.
        let (a, b, q, r) = (1.2, 0.5, 2.0, 0.3);
        let s = dare(
            &DMatrix::from_element(1, 1, a),
            &DMatrix::from_element(1, 1, b),
            &DMatrix::from_element(1, 1, q),
            &DMatrix::from_element(1, 1, r),
            &RiccatiOptions::default(),
        )
        .unwrap();
        let (p2, p1, p0) = (b * b, r * (1.0 - a * a) - q * b * b, -q * r);
        let x = (-p1 + (p1 * p1 - 4.0 * p2 * p0).sqrt()) / (2.0 * p2);
        assert!(
            (s.x[(0, 0)] - x).abs() < 1e-12 * x,
            "{} vs {x}",
            s.x[(0, 0)]
        );
        // The closed-loop pole a − b·k, k = b x a/(r + b² x), is the stable pencil eigenvalue.
        let k = b * x * a / (r + b * b * x);
        assert!((s.stable_eigenvalues[0].re - (a - b * k)).abs() < 1e-12);
    }
}
