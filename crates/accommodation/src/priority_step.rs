//! One step of prioritised, singularity-robust damped least squares (Siciliano & Slotine 1991,
//! with the damping of Chiaverini 1997 and Maciejewski & Klein 1988):
//!
//! ```text
//! Δq1 = J1# e1,     N1 = I − J1⁺ J1,
//! Δq  = Δq1 + (J2 N1)# (e2 − J2 Δq1),
//! ```
//!
//! where `#` is the damped pseudo-inverse `Σ σᵢ/(σᵢ² + λ²) vᵢ uᵢᵀ` with
//! `λ² = μ² + (1 − (σ_min/ε)²) λ_max²` when the smallest singular value `σ_min` falls below `ε`
//! (`λ² = μ²` otherwise; μ is the caller's Levenberg–Marquardt damping, adapted per iteration),
//! and `⁺` the exact pseudo-inverse with singular values below the rank tolerance treated as
//! zero, so that the secondary task acts only in the primary task's null space. The two parts
//! `Δq1` and `Δq2 = (J2 N1)# (…)` are returned separately so that each can be capped.
//!
//! The SVDs are faer's thin SVD, through the control crate's bridge (`ftarm_control::linalg`),
//! which checks for non-finite entries first. Should one fail (a non-finite Jacobian, or no
//! convergence), the step is zero — no motion — and the descent reports it did not converge,
//! instead of panicking inside the decomposition as nalgebra's `svd` can.

use ftarm_control::linalg::{Svd, thin_svd};
use nalgebra::{DMatrix, DVector};

/// The thin SVD of a task Jacobian, `None` when it cannot be computed (see the module docs).
fn svd(j: &DMatrix<f64>) -> Option<Svd<f64>> {
    thin_svd("task Jacobian", j).ok()
}

/// Damping and rank settings of the step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Damping {
    /// λ_max, the largest damping [same unit as the singular values].
    pub max_damping: f64,
    /// ε, the singular value below which damping is switched on.
    pub threshold: f64,
    /// Singular values at or below this count as zero in the projector.
    pub rank_tolerance: f64,
}

/// The damped pseudo-inverse solution `J# e`, with extra damping `mu`.
pub(crate) fn damped_solve(
    j: &DMatrix<f64>,
    e: &DVector<f64>,
    d: &Damping,
    mu: f64,
) -> DVector<f64> {
    if j.ncols() == 0 || j.nrows() == 0 {
        return DVector::zeros(j.ncols());
    }
    let Some(Svd { u, s, v }) = svd(j) else {
        return DVector::zeros(j.ncols());
    };
    let smin = s.iter().copied().fold(f64::INFINITY, f64::min);
    let lambda2 = mu * mu
        + if smin < d.threshold {
            (1.0 - (smin / d.threshold).powi(2)) * d.max_damping * d.max_damping
        } else {
            0.0
        };
    let mut out = DVector::zeros(j.ncols());
    for i in 0..s.len() {
        let si = s[i];
        if si <= d.rank_tolerance && lambda2 == 0.0 {
            continue;
        }
        let f = si / (si * si + lambda2);
        if f == 0.0 || !f.is_finite() {
            continue;
        }
        let c = u.column(i).dot(e) * f;
        out.axpy(c, &v.column(i), 1.0);
    }
    out
}

/// The null-space projector `I − J⁺J` of `j` (k×k for k columns).
pub(crate) fn null_projector(j: &DMatrix<f64>, d: &Damping) -> DMatrix<f64> {
    let k = j.ncols();
    let mut n = DMatrix::identity(k, k);
    if k == 0 || j.nrows() == 0 {
        return n;
    }
    // No decomposition, no null space to move in: the secondary task is frozen.
    let Some(Svd { s, v, .. }) = svd(j) else {
        return DMatrix::zeros(k, k);
    };
    for i in 0..s.len() {
        if s[i] > d.rank_tolerance {
            let vi = v.column(i);
            n -= vi * vi.transpose();
        }
    }
    n
}

/// The prioritised step with extra damping `mu`: returns `(Δq1, Δq2)`, `Δq = Δq1 + Δq2`
/// (`Δq2 = 0` without a secondary task).
pub(crate) fn prioritized_step(
    j1: &DMatrix<f64>,
    e1: &DVector<f64>,
    j2: Option<(&DMatrix<f64>, &DVector<f64>)>,
    d: &Damping,
    mu: f64,
) -> (DVector<f64>, DVector<f64>) {
    let dq1 = damped_solve(j1, e1, d, mu);
    let Some((j2, e2)) = j2 else {
        let z = DVector::zeros(dq1.len());
        return (dq1, z);
    };
    let n1 = null_projector(j1, d);
    let j2n = j2 * &n1;
    let rhs = e2 - j2 * &dq1;
    let dq2 = damped_solve(&j2n, &rhs, d, mu);
    let dq2 = &n1 * dq2;
    (dq1, dq2)
}

#[cfg(test)]
mod tests {
    use super::*;

    const D: Damping = Damping {
        max_damping: 0.0,
        threshold: 0.0,
        rank_tolerance: 1e-12,
    };

    #[test]
    fn secondary_stays_in_primary_null_space() {
        // Law: J1 Δq = J1 Δq1 (the secondary part lies in ker J1), and with a full-row-rank J1
        // and no damping, J1 Δq1 = e1.
        let j1 = DMatrix::from_row_slice(1, 3, &[1.0, 2.0, 0.5]);
        let e1 = DVector::from_vec(vec![0.3]);
        let j2 = DMatrix::from_row_slice(2, 3, &[0.0, 1.0, 1.0, 1.0, 0.0, -1.0]);
        let e2 = DVector::from_vec(vec![1.0, -2.0]);
        let (dq1, dq2) = prioritized_step(&j1, &e1, Some((&j2, &e2)), &D, 0.0);
        let dq = &dq1 + &dq2;
        assert!(((&j1 * &dq2)[0]).abs() < 1e-12);
        assert!(((&j1 * &dq)[0] - 0.3).abs() < 1e-12);
        assert!(((&j1 * &dq1)[0] - 0.3).abs() < 1e-12);
        // Two free directions are left for a 2-row secondary: it is met exactly too.
        let r = &j2 * &dq - &e2;
        assert!(r.norm() < 1e-12, "{r}");
    }

    #[test]
    fn non_finite_jacobian_gives_no_step() {
        // A NaN Jacobian (never produced by finite joint angles) must not panic in the SVD:
        // the step is zero and the secondary task is frozen.
        let j = DMatrix::from_row_slice(1, 2, &[f64::NAN, 1.0]);
        let e = DVector::from_vec(vec![1.0]);
        assert_eq!(damped_solve(&j, &e, &D, 0.0), DVector::zeros(2));
        assert_eq!(null_projector(&j, &D), DMatrix::zeros(2, 2));
    }

    #[test]
    fn damped_solution_matches_normal_equations() {
        // Law: with λ² = μ² + (1 − (σ_min/ε)²) λ_max², J# e = (JᵀJ + λ² I)⁻¹ Jᵀ e.
        let j = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 1e-3]);
        let e = DVector::from_vec(vec![1.0, 1.0]);
        let d = Damping {
            max_damping: 0.1,
            threshold: 0.01,
            rank_tolerance: 1e-12,
        };
        let x = damped_solve(&j, &e, &d, 0.02);
        let l2 = (1.0 - (1e-3f64 / 0.01).powi(2)) * 0.01 + 0.02 * 0.02;
        let a = j.transpose() * &j + DMatrix::identity(2, 2) * l2;
        let y = a.lu().solve(&(j.transpose() * &e)).unwrap();
        assert!((x - y).norm() < 1e-12);
    }
}
