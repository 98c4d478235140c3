//! Worst-case bounds of the fault-torque observer's error without a fault: what the default
//! torque scales ([`crate::Scales::from_model`]) and the adaptive threshold
//! ([`crate::adaptive`]) are built from.
//!
//! # Gains of the error dynamics
//! Per joint the observer's estimation error is the discrete triple integrator (θ, θ̇, d)
//! in current-estimator form ([`crate::fault_observer`]): with the a-posteriori error
//! εₖ = xₖ − x̂ₖ, a measurement error nₖ and an unknown acceleration dₖ,
//!
//! ```text
//! εₖ₊₁ = (I − l·H)·(Φ·εₖ + e₃·Δdₖ) − l·nₖ₊₁
//! ```
//!
//! Two impulse responses bound what reaches d̂ (Vidyasagar's ℓ1 theory: a stable LTI system
//! with impulse response h maps an input bounded by u̅ to an output bounded by ‖h‖₁·u̅, and a
//! white input of standard deviation σ to one of σ·‖h‖₂; Dahleh & Diaz-Bobillo, *Control of
//! Uncertain Systems: A Linear Programming Approach*, 1995, §3):
//! - from d to d̂: its impulse response is non-negative for the triple real pole, so its ℓ1
//!   norm is its DC gain, 1 ([`ErrorGains::unknown_input_l1`], computed and tested): d̂ never
//!   overshoots a bounded unknown acceleration;
//! - from n to d̂: `S = ‖h‖₁` [s⁻²] ([`ErrorGains::noise_l1`]), 2.50·10⁴ s⁻² at ω = 200 rad/s,
//!   T = 1 ms, and its ℓ2 norm ([`ErrorGains::noise_l2`]).
//!
//! # A bound on M over every configuration
//! τ̂_f = M(θ̂)·d̂ carries d̂'s error through M, which moves with θ. [`mass_matrix_bound`]
//! bounds every entry of M over all θ from the model's constants: for revolute joints
//! (Siciliano et al., *Robotics*, eq. 7.32, the mass matrix from link Jacobians)
//!
//! ```text
//! M_jj = Ia_j·N_j² + Σ_{i ≥ j} ( a_jᵀ·I_i·a_j + m_i·|a_j × (c_i − o_j)|² )
//!      ≤ Ia_j·N_j² + Σ_{i ≥ j} ( λmax(I_i) + m_i·ρ_ij² ),   ρ_ij = Σ_{l=j+1..i} |p_l| + |c_i|
//! ```
//!
//! (I_i about the link's centre of mass; the distance from link i's centre of mass c_i to
//! axis j is at most its distance to joint j's origin o_j, which the triangle inequality bounds
//! by the lengths |p_l| of the joints' constant placements and of the centre of mass in its
//! frame: rotations keep lengths). Off the diagonal, M − Ia·N² = H is positive semi-definite,
//! so |M_jk| = |H_jk| ≤ √(H_jj·H_kk) ≤ √(H̄_jj·H̄_kk).

use crate::error::{Result, invalid, positive};
use crate::fault_observer::{gains, transition};
use ftarm_dynamics::Model;
use nalgebra::{DMatrix, Vector3};

/// Most samples summed of an impulse response (reached only when ω·T < 5·10⁻⁵).
const MAX_SAMPLES: usize = 1_000_000;

/// ℓ1 and ℓ2 gains of the observer's per-joint error dynamics (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ErrorGains {
    /// ‖h‖₁ from an unknown acceleration d to its estimate d̂ [1].
    pub unknown_input_l1: f64,
    /// ‖h‖₁ from the measurement error to d̂, S [s⁻²].
    pub noise_l1: f64,
    /// ‖h‖₂ from the measurement error to d̂ [s⁻²] (per-sample white noise of σ gives d̂ a
    /// standard deviation of σ·‖h‖₂).
    pub noise_l2: f64,
}

impl ErrorGains {
    /// The gains of the observer of bandwidth ω = `bandwidth` [rad/s] sampled every `dt` [s],
    /// by summing the impulse responses until the triple pole z = exp(−ω·T) has decayed them
    /// below 10⁻¹⁶ of their first sample's scale.
    pub fn new(bandwidth: f64, dt: f64) -> Result<Self> {
        positive("bandwidth", bandwidth)?;
        positive("dt", dt)?;
        let l = gains(bandwidth, dt)?;
        let phi = transition(dt);
        let p = (-bandwidth * dt).exp();
        // k²·pᵏ < 10⁻¹⁶ once k·(1 − p) exceeds ~50 (with room for the k² growth).
        let samples = ((60.0 / (1.0 - p)).ceil() as usize + 10).min(MAX_SAMPLES);
        if samples == MAX_SAMPLES {
            return Err(invalid(
                "bandwidth",
                format!(
                    "ω·T = {} is too small to sum the observer's impulse response",
                    bandwidth * dt
                ),
            ));
        }
        // Both impulse responses by running the linear error system itself (as in the
        // module docs, x true, x̂ the estimate): an unknown acceleration d = 1 during the
        // first period, and a measurement error n = 1 at the first sample.
        let (mut x, mut xu, mut xn) = (
            Vector3::<f64>::zeros(),
            Vector3::<f64>::zeros(),
            Vector3::<f64>::zeros(),
        );
        let (mut u1, mut n1, mut n2) = (0.0f64, 0.0f64, 0.0f64);
        for k in 0..samples {
            x[2] = if k == 0 { 1.0 } else { 0.0 };
            let n = if k == 0 { 1.0 } else { 0.0 };
            xu += l * (x[0] - xu[0]);
            xn += l * (n - xn[0]);
            u1 += xu[2].abs();
            n1 += xn[2].abs();
            n2 += xn[2] * xn[2];
            x = phi * x;
            xu = phi * xu;
            xn = phi * xn;
        }
        Ok(Self {
            unknown_input_l1: u1,
            noise_l1: n1,
            noise_l2: n2.sqrt(),
        })
    }
}

/// An entry-wise bound on the actuated mass matrix M(θ) = Ia·N² + H(θ) over every θ (module
/// docs) [kg·m²]: the diagonal bounds M_jj, the off-diagonal entries bound |M_jk|.
pub fn mass_matrix_bound(model: &Model) -> Result<DMatrix<f64>> {
    let n = model.dof();
    let lmax = |j: usize| {
        let i = model.link_inertia(j);
        let s = (i + i.transpose()) * 0.5;
        s.symmetric_eigenvalues().max().max(0.0)
    };
    let mut h = vec![0.0f64; n];
    for (j, hj) in h.iter_mut().enumerate() {
        let mut reach = 0.0f64; // Σ_{l=j+1..i} |p_l|
        for i in j..n {
            if i > j {
                reach += model.joint_origin(i).norm();
            }
            let rho = reach + model.link_com(i).norm();
            *hj += lmax(i) + model.link_mass(i) * rho * rho;
        }
    }
    if let Some(j) = h.iter().position(|v| !v.is_finite()) {
        return Err(invalid(
            "model",
            format!("joint {}: the mass-matrix bound is not finite", j + 1),
        ));
    }
    let rotor = model.reflected_inertia();
    Ok(DMatrix::from_fn(n, n, |j, k| {
        if j == k {
            rotor[j] + h[j]
        } else {
            (h[j] * h[k]).sqrt()
        }
    }))
}
