//! Optimal designs beside pole placement: the linear–quadratic regulator (LQR) and the
//! steady-state Kalman observer, continuous and discrete, from the Riccati solvers of
//! [`crate::riccati`].
//!
//! - **LQR** (Anderson & Moore 1990, §3.3): u = −K·x minimising ∫ xᵀQx + uᵀRu dt has
//!   K = R⁻¹·Bᵀ·X, X the stabilising CARE solution. Sampled (`dlqr`, on the ZOH model (Φ, Γ)
//!   the closed loop uses): minimising Σ xᵀQx + uᵀRu gives K = (R + ΓᵀXΓ)⁻¹·ΓᵀXΦ, X from the
//!   DARE. The design uses (Q·T, R·T) per sample, the rectangle rule of the continuous cost, so
//!   that X_d → X and K_d → K as T → 0 (K itself is unchanged by a common factor on Q and R).
//! - **Kalman** (the dual; Anderson & Moore 1979, §3.4): for ẋ = A·x + B·u + w, y = C·x + v,
//!   E[wwᵀ] = W·δ, E[vvᵀ] = V·δ, the steady-state gain is L = P·Cᵀ·V⁻¹ with P the stabilising
//!   solution of A·P + P·Aᵀ − P·Cᵀ·V⁻¹·C·P + W = 0, i.e. the CARE of (Aᵀ, Cᵀ, W, V). The
//!   error dynamics are A − L·C. Sampled: the noises integrate over a period into
//!   W_d = ∫₀ᵀ e^{Aτ}·W·e^{Aᵀτ} dτ (Van Loan 1978) and V_d = V/T (white measurement noise
//!   averaged over the period), P from the DARE of (Φᵀ, Cᵀ, W_d, V_d), and the predictor gain
//!   L_d = Φ·P·Cᵀ·(C·P·Cᵀ + V_d)⁻¹ with error dynamics Φ − L_d·C (the crate's L_d; the
//!   current-estimator gain is Φ⁻¹·L_d = P·Cᵀ·(C·P·Cᵀ + V_d)⁻¹).
//!
//! Every result is a [`Placement`]: the gain, the "requested" poles — the stable eigenvalues of
//! the Hamiltonian (of the symplectic pencil), which optimal control theory says the closed loop
//! has — and the achieved eig(A − B·K) (eig(A − L·C)) matched against them, so that the design
//! is checked the way a pole placement is.
//!
//! ```
//! use ftarm_control::lqr::{LqrWeights, lqr};
//! use ftarm_control::riccati::RiccatiOptions;
//! use nalgebra::DMatrix;
//! // ẍ = u, Q = I, R = 1: K = [1, √3].
//! let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
//! let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
//! let w = LqrWeights::diagonal(&[1.0, 1.0], &[1.0]).unwrap();
//! let d = lqr(&a, &b, &w, &RiccatiOptions::default()).unwrap();
//! assert!((d.placement.k[(0, 0)] - 1.0).abs() < 1e-12);
//! assert!((d.placement.k[(0, 1)] - 3f64.sqrt()).abs() < 1e-12);
//! assert!(d.placement.achieved.max_rel_error < 1e-10);
//! ```

use crate::discretise::zoh;
use crate::error::{ControlError, Result};
use crate::linalg;
use crate::place::{Method, Placement};
use crate::poles::{eigenvalues, match_poles};
use crate::riccati::{Names, RiccatiOptions, RiccatiSolution, Time, solve};
use nalgebra::DMatrix;

/// The LQR weights: state weight Q (n×n, symmetric ⪰ 0) and input weight R (m×m, ≻ 0).
#[derive(Debug, Clone, PartialEq)]
pub struct LqrWeights {
    /// Q [1/unit(x)²].
    pub q: DMatrix<f64>,
    /// R [1/V²].
    pub r: DMatrix<f64>,
}

/// The Kalman observer's noise covariances: process W (n×n, ⪰ 0) and measurement V (p×p, ≻ 0),
/// as continuous-time intensities.
#[derive(Debug, Clone, PartialEq)]
pub struct KalmanWeights {
    /// W [unit(ẋ)²·s].
    pub w: DMatrix<f64>,
    /// V [unit(y)²·s].
    pub v: DMatrix<f64>,
}

/// Diagonal weights from lists; each entry must be finite (the definiteness is checked by the
/// solver, which names the matrix).
fn diagonal(what: &str, d: &[f64]) -> Result<DMatrix<f64>> {
    if let Some((i, v)) = d.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(ControlError::NonFinite {
            what: format!("{what}[{}]", i + 1),
            value: *v,
        });
    }
    Ok(DMatrix::from_diagonal(
        &nalgebra::DVector::from_column_slice(d),
    ))
}

impl LqrWeights {
    /// Q = diag(q), R = diag(r).
    pub fn diagonal(q: &[f64], r: &[f64]) -> Result<Self> {
        Ok(Self {
            q: diagonal("Q", q)?,
            r: diagonal("R", r)?,
        })
    }

    /// Bryson's rule (Bryson & Ho 1975, §5.4; Franklin, Powell & Emami-Naeini, §7.6): each state
    /// and input weighted by the inverse square of its largest acceptable value,
    /// Q = diag(1/x_max²), R = diag(1/u_max²). An infinite x_max leaves that state unweighted.
    pub fn bryson(x_max: &[f64], u_max: &[f64]) -> Result<Self> {
        let inv = |what: &str, v: &[f64]| -> Result<Vec<f64>> {
            v.iter()
                .enumerate()
                .map(|(i, &x)| {
                    if x > 0.0 && (x.is_finite() || what == "x_max") {
                        Ok(1.0 / (x * x))
                    } else {
                        Err(ControlError::InvalidOption {
                            name: format!("{what}[{}]", i + 1),
                            reason: format!("{x} is not a positive number"),
                        })
                    }
                })
                .collect()
        };
        Self::diagonal(&inv("x_max", x_max)?, &inv("u_max", u_max)?)
    }
}

impl KalmanWeights {
    /// W = diag(w), V = diag(v).
    pub fn diagonal(w: &[f64], v: &[f64]) -> Result<Self> {
        Ok(Self {
            w: diagonal("W", w)?,
            v: diagonal("V", v)?,
        })
    }
}

/// An optimal gain with its Riccati solution.
#[derive(Debug, Clone, PartialEq)]
pub struct Optimal {
    /// The gain (K, m×n, or L, n×p), the method ([`Method::Lqr`] / [`Method::Kalman`]) and the
    /// achieved poles against the Hamiltonian's stable eigenvalues.
    pub placement: Placement,
    /// X (regulator) or P (Kalman), with its residual.
    pub riccati: RiccatiSolution,
}

/// Builds the placement record and refuses a closed loop that is not stable.
fn record(
    time: Time,
    k: DMatrix<f64>,
    acl: &DMatrix<f64>,
    method: Method,
    variant: &'static str,
    riccati: RiccatiSolution,
) -> Result<Optimal> {
    let achieved = eigenvalues(acl)?;
    if let Some(l) = achieved.iter().find(|l| match time {
        Time::Continuous => l.re >= 0.0,
        Time::Discrete => l.norm() >= 1.0,
    }) {
        return Err(ControlError::NoConvergence {
            what: format!(
                "Riccati solution (closed-loop pole {:.6}{:+.6}i is not stable; relative \
                 residual {:e})",
                l.re, l.im, riccati.relative_residual
            ),
        });
    }
    let requested = riccati.stable_eigenvalues.clone();
    Ok(Optimal {
        placement: Placement {
            k,
            method,
            variant,
            achieved: match_poles(&requested, &achieved),
            requested,
            eigenvector_condition: None,
            sweeps: riccati.iterations,
        },
        riccati,
    })
}

/// Continuous LQR: K = R⁻¹·Bᵀ·X, X from the CARE (module docs).
pub fn lqr(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    w: &LqrWeights,
    opts: &RiccatiOptions,
) -> Result<Optimal> {
    let s = solve(Time::Continuous, a, b, &w.q, &w.r, Names::REGULATOR, opts)?;
    let k = linalg::solve("R", &w.r, &(b.transpose() * &s.x))?;
    let acl = a - b * &k;
    record(Time::Continuous, k, &acl, Method::Lqr, "care_sign", s)
}

/// Sampled LQR on (Φ, Γ) with the per-sample weights (Q·T, R·T): K = (R_T + ΓᵀXΓ)⁻¹·ΓᵀXΦ.
pub fn dlqr(
    phi: &DMatrix<f64>,
    gamma: &DMatrix<f64>,
    w: &LqrWeights,
    dt: f64,
    opts: &RiccatiOptions,
) -> Result<Optimal> {
    check_dt(dt)?;
    let (q, r) = (&w.q * dt, &w.r * dt);
    let s = solve(Time::Discrete, phi, gamma, &q, &r, Names::REGULATOR, opts)?;
    let gx = gamma.transpose() * &s.x;
    let k = linalg::solve("R·T + ΓᵀXΓ", &(&r + &gx * gamma), &(&gx * phi))?;
    let acl = phi - gamma * &k;
    record(Time::Discrete, k, &acl, Method::Lqr, "dare_sign", s)
}

fn check_dt(dt: f64) -> Result<()> {
    if dt.is_finite() && dt > 0.0 {
        Ok(())
    } else {
        Err(ControlError::InvalidOption {
            name: "dt".to_owned(),
            reason: format!("{dt} s is not a positive number"),
        })
    }
}

/// Continuous steady-state Kalman gain: L = P·Cᵀ·V⁻¹, P from the CARE of (Aᵀ, Cᵀ, W, V).
pub fn kalman(
    a: &DMatrix<f64>,
    c: &DMatrix<f64>,
    w: &KalmanWeights,
    opts: &RiccatiOptions,
) -> Result<Optimal> {
    let s = solve(
        Time::Continuous,
        &a.transpose(),
        &c.transpose(),
        &w.w,
        &w.v,
        Names::KALMAN,
        opts,
    )?;
    // L = P Cᵀ V⁻¹  ⇔  V Lᵀ = C P (V = Vᵀ, P = Pᵀ).
    let l = linalg::solve("V", &w.v, &(c * &s.x))?.transpose();
    let acl = a - &l * c;
    record(
        Time::Continuous,
        l,
        &acl,
        Method::Kalman,
        "care_sign_dual",
        s,
    )
}

/// The sampled noise covariances at period `dt`: W_d = ∫₀ᵀ e^{Aτ}·W·e^{Aᵀτ} dτ from
/// exp([[−A, W], [0, Aᵀ]]·T) = [[·, F12], [0, F22]], W_d = F22ᵀ·F12 (Van Loan 1978, Thm 1), and
/// V_d = V/T.
pub fn sampled_noise(
    a: &DMatrix<f64>,
    w: &KalmanWeights,
    dt: f64,
) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
    check_dt(dt)?;
    let n = a.nrows();
    crate::structure::check_shape("W", &w.w, n, n)?;
    let mut m = DMatrix::zeros(2 * n, 2 * n);
    m.view_mut((0, 0), (n, n)).copy_from(&(-a));
    m.view_mut((0, n), (n, n)).copy_from(&w.w);
    m.view_mut((n, n), (n, n)).copy_from(&a.transpose());
    let f = (m * dt).exp();
    let wd = f.view((n, n), (n, n)).transpose() * f.view((0, n), (n, n));
    let wd = (&wd + wd.transpose()) * 0.5;
    Ok((wd, &w.v / dt))
}

/// Sampled steady-state Kalman predictor on (Φ, C) at period `dt` with the sampled covariances
/// of [`sampled_noise`]: L_d = Φ·P·Cᵀ·(C·P·Cᵀ + V_d)⁻¹, P from the DARE of (Φᵀ, Cᵀ, W_d, V_d).
pub fn dkalman(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    w: &KalmanWeights,
    dt: f64,
    opts: &RiccatiOptions,
) -> Result<Optimal> {
    let (wd, vd) = sampled_noise(a, w, dt)?;
    let phi = zoh(a, b, dt)?.phi;
    let s = solve(
        Time::Discrete,
        &phi.transpose(),
        &c.transpose(),
        &wd,
        &vd,
        Names::KALMAN,
        opts,
    )?;
    // L_d = Φ P Cᵀ S⁻¹, S = C P Cᵀ + V_d  ⇔  S L_dᵀ = C P Φᵀ.
    let cp = c * &s.x;
    let sm = &cp * c.transpose() + &vd;
    let ld = linalg::solve("C·P·Cᵀ + V_d", &sm, &(&cp * phi.transpose()))?.transpose();
    let acl = &phi - &ld * c;
    record(
        Time::Discrete,
        ld,
        &acl,
        Method::Kalman,
        "dare_sign_dual",
        s,
    )
}
