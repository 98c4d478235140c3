//! Least-squares estimates of the base parameters, with their standard deviations.
//!
//! Ordinary least squares minimises ‖τ − W·β‖². Gautier's weighted least squares (Gautier
//! 1997, "Dynamic identification of robots with power model") divides each joint's rows by the
//! standard deviation σ_j of that joint's OLS residual, σ_j² = ‖ρ_j‖² / (N − p/n), so that a
//! joint measured with a noisier torque weighs less; then it solves again. The covariance of the
//! estimate is s²·(WᵀW)⁻¹ for the (weighted) W, with s² = ‖ρ‖² / (rows − p), and the standard
//! deviations are the square roots of its diagonal (Khalil & Dombre 2002, §12.5).

use crate::error::{IdentError, Result};
use faer::MatRef;
use faer::linalg::solvers::SolveLstsq;
use nalgebra::{DMatrix, DVector};

/// Row weighting of the least squares.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Weighting {
    /// Every row alike.
    Ordinary,
    /// Each joint's rows by 1/σ_j of its OLS residual (Gautier).
    JointVariance,
}

/// An estimate of the base parameters.
#[derive(Debug, Clone)]
pub struct Estimate {
    /// The estimate β̂.
    pub beta: DVector<f64>,
    /// Its standard deviations.
    pub std: DVector<f64>,
    /// Per joint, the RMS of the torque residual τ − W·β̂ [N·m] (unweighted).
    pub rms: Vec<f64>,
    /// Per joint, the weight's σ_j (1 for OLS) [N·m].
    pub sigma: Vec<f64>,
    /// Condition number of the (weighted) regressor.
    pub condition: f64,
}

/// Least squares on the base regressor `w` (rows ordered sample by sample, `n` joints per
/// sample) against the torques `tau`; refused when `w`'s condition number exceeds
/// 1/`tolerance` (the data do not excite every base parameter).
pub fn estimate(
    w: &DMatrix<f64>,
    tau: &DVector<f64>,
    n: usize,
    weighting: Weighting,
    tolerance: f64,
) -> Result<Estimate> {
    let (rows, p) = w.shape();
    if rows <= p || n == 0 || rows % n != 0 || tau.len() != rows {
        return Err(IdentError::TooShort {
            samples: rows.min(tau.len()),
            parameters: p,
        });
    }
    if let Some(k) = tau.iter().position(|v| !v.is_finite()) {
        return Err(IdentError::NonFinite {
            what: "torque".to_owned(),
            sample: k / n,
            joint: Some(k % n + 1),
            value: tau[k],
        });
    }
    let mut sigma = vec![1.0; n];
    let mut fit = solve(w, tau, tolerance)?;
    if weighting == Weighting::JointVariance {
        let res = tau - w * &fit.0;
        let dof = (rows / n) as f64 - p as f64 / n as f64;
        for (j, s) in sigma.iter_mut().enumerate() {
            let ss: f64 = res.iter().skip(j).step_by(n).map(|r| r * r).sum();
            // A joint fitted exactly keeps weight 1 rather than dividing by zero.
            let v = (ss / dof.max(1.0)).sqrt();
            *s = if v > 0.0 { v } else { 1.0 };
        }
        let scale = DVector::from_fn(rows, |i, _| 1.0 / sigma[i % n]);
        let ww = DMatrix::from_fn(rows, p, |i, j| w[(i, j)] * scale[i]);
        let tw = tau.component_mul(&scale);
        fit = solve(&ww, &tw, tolerance)?;
    }
    let (beta, std, condition) = fit;
    let res = tau - w * &beta;
    let rms = (0..n)
        .map(|j| {
            let ss: f64 = res.iter().skip(j).step_by(n).map(|r| r * r).sum();
            (ss / (rows / n) as f64).sqrt()
        })
        .collect();
    Ok(Estimate {
        beta,
        std,
        rms,
        sigma,
        condition,
    })
}

/// β̂, its standard deviations and the condition number of `w`, from one Householder QR of
/// `w` (faer's, blocked): W = Q·R with R square, so W's singular values are R's (computed on
/// the p × p R, not the tall W), β̂ = R⁻¹·Qᵀτ, and (WᵀW)⁻¹ = R⁻¹R⁻ᵀ, whose diagonal is the
/// squared row norms of R⁻¹ (Björck 1996, §1.3 and §2.8). The QR is backward stable, and the
/// condition number is refused above 1/`tolerance` before R is inverted.
fn solve(
    w: &DMatrix<f64>,
    tau: &DVector<f64>,
    tolerance: f64,
) -> Result<(DVector<f64>, DVector<f64>, f64)> {
    let (rows, p) = w.shape();
    if let Some(k) = w.iter().position(|v| !v.is_finite()) {
        // Column-major storage: entry k is row k % rows of column k / rows.
        return Err(IdentError::NonFinite {
            what: format!("regressor column {}", k / rows + 1),
            sample: k % rows,
            joint: None,
            value: w.as_slice()[k],
        });
    }
    let a = MatRef::from_column_major_slice(w.as_slice(), rows, p);
    let qr = a.qr();
    let r = qr.thin_R();
    let r = DMatrix::from_fn(p, p, |i, j| if i <= j { r[(i, j)] } else { 0.0 });
    let sv = r.clone().svd(false, false).singular_values;
    let (max, min) = (sv.max(), sv.min());
    let condition = if min > 0.0 { max / min } else { f64::INFINITY };
    let refused = IdentError::NotExciting {
        rank: sv.iter().filter(|s| **s > max * tolerance).count(),
        base: p,
        condition,
        tolerance,
    };
    if condition.is_nan() || condition * tolerance >= 1.0 {
        return Err(refused);
    }
    let b = MatRef::from_column_major_slice(tau.as_slice(), rows, 1);
    let x = qr.solve_lstsq(b);
    let beta = DVector::from_fn(p, |i, _| x[(i, 0)]);
    let res = tau - w * &beta;
    let s2 = res.norm_squared() / (rows - p) as f64;
    let r_inv = r
        .solve_upper_triangular(&DMatrix::identity(p, p))
        .ok_or(refused)?;
    let std = DVector::from_fn(p, |i, _| (s2 * r_inv.row(i).norm_squared()).sqrt());
    Ok((beta, std, condition))
}
