//! An adaptive threshold for the torque channels: a bound on what a wrong model puts into the
//! fault-torque estimate, built along the measured trajectory from the stated relative
//! uncertainty of M, C·θ̇, g, friction and the input gain (Frank & Ding's adaptive threshold:
//! P. M. Frank, X. Ding, "Survey of robust residual generation and evaluation methods in
//! observer-based fault detection systems", *J. Process Control* 7(6), 1997, §5; S. X. Ding,
//! *Model-Based Fault Diagnosis Techniques*, 2008, §10.2 "the threshold as the bound of the
//! residual's response to the model uncertainty").
//!
//! # The bound
//! The true arm obeys M'·θ̈ + (C·θ̇)' + g' + f' = τ_in' + τ_f (primes: the true terms); the
//! observer's model the same without primes. Without a fault, τ̂_f estimates the model error
//! torque (τ_in' − τ_in) − (M' − M)·θ̈ − ((C·θ̇)' − C·θ̇) − (g' − g) − (f' − f). With each true term
//! within a stated relative error of the model's (|M'_jk − M_jk| ≤ δ_M·|M_jk|, and so on), its
//! joint j is bounded by
//!
//! ```text
//! b_j = δ_M·Σ_k |M_jk|·|θ̈_k| + δ_C·|(C·θ̇)_j| + δ_g·|g_j| + δ_f·(N·Fs_j + |N²·Fv_j·θ̇_j|) + δ_K·|τ_in,j|
//! ```
//!
//! evaluated at the observer's estimate (θ̂, θ̂̇) with θ̈ from the model's own balance,
//! θ̈ = M⁻¹·(τ_in − N²·Fv·θ̂̇ − C·θ̂̇ − g − N·Fs·tanh(θ̂̇/σ) + τ̂_f). The estimate τ̂_f responds to
//! the error torque e(t) through the observer's d → d̂ filter F, whose impulse response is
//! non-negative ([`crate::bounds`]): |F∗e| ≤ F∗|e| ≤ F∗b. So the bound passed through the same
//! filter, β = F∗b, bounds the model error's share of τ̂_f at each sample, without the lag a
//! raw b would have against τ̂_f. The threshold of joint j is then h·s_j + β_j(t) (s_j the
//! channel's scale, h its rule's threshold): the monitor subtracts β_j from |τ̂_f,j| before
//! the rule ([`crate::Monitor`]), so any rule (fixed, CUSUM) sees only what the bound does
//! not explain.
//!
//! The stated uncertainty is the user's; [`ModelUncertainty::from_spec`] states it from a
//! campaign's uncertainty block by first-order propagation of its relative ranges.

use crate::error::{Result, invalid, non_negative};
use crate::fault_observer::{ObserverOptions, ObserverOutput, gains, transition};
use crate::uncertainty::UncertaintySpec;
use ftarm_dynamics::{
    Data, Model, coriolis_torque, factor_mass_matrix, nonlinear_effects, solve_factored_mass_matrix,
};
use nalgebra::{DVector, Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// Stated relative uncertainty of the model's terms (each in [0, 1)).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct ModelUncertainty {
    /// Of each entry of M (rotor and links).
    pub mass_matrix: f64,
    /// Of the Coriolis and centrifugal torques C·θ̇.
    pub coriolis: f64,
    /// Of the gravity torques g.
    pub gravity: f64,
    /// Of the friction levels N·Fs and N²·Fv.
    pub friction: f64,
    /// Of the input gain N·Kc·K.
    pub input_gain: f64,
}

impl ModelUncertainty {
    /// The same relative uncertainty `r` on every term.
    pub fn uniform(r: f64) -> Self {
        Self {
            mass_matrix: r,
            coriolis: r,
            gravity: r,
            friction: r,
            input_gain: r,
        }
    }

    /// Refuses a negative, non-finite or ≥ 1 value, by name.
    pub fn validate(&self) -> Result<()> {
        for (f, v) in [
            ("adaptive.mass_matrix", self.mass_matrix),
            ("adaptive.coriolis", self.coriolis),
            ("adaptive.gravity", self.gravity),
            ("adaptive.friction", self.friction),
            ("adaptive.input_gain", self.input_gain),
        ] {
            non_negative(f, v)?;
            if v >= 1.0 {
                return Err(invalid(
                    f,
                    format!("{v} is not a relative uncertainty below 1"),
                ));
            }
        }
        Ok(())
    }

    /// The uncertainty a campaign's block states, to first order in its relative ranges
    /// (each factor drawn in [1 − r, 1 + r]):
    /// - input gain N·Kc·K: (1 + r_N)(1 + r_Kc)(1 + r_K) − 1;
    /// - M: the larger of the rotor part Ia·N², (1 + r_Ia)(1 + r_N)² − 1, and the links',
    ///   (1 + r_m)(1 + r_I) − 1 + 2·r_c (a centre-of-mass shift of r_c radii of gyration
    ///   moves m·|c|² by about 2·r_c of the link's inertia), plus the payload's largest mass
    ///   against the last link's mass;
    /// - C·θ̇: as the links' part of M (C is made of M's derivatives);
    /// - g: (1 + r_m)(1 + r_c) − 1 plus the payload's share;
    /// - friction: (1 + r_N)·(1 + max(r_Fs, r_Fv)) − 1 (N·Fs; N²·Fv would take (1 + r_N)²).
    ///
    /// A first-order statement, not a worst case: a payload offset or a centre of mass near
    /// an axis can break it (the comparison campaign says how often).
    pub fn from_spec(spec: &UncertaintySpec, last_link_mass: f64) -> Self {
        let p = spec
            .payload
            .as_ref()
            .map_or(0.0, |p| p.mass_kg[1] / last_link_mass.max(1e-9));
        let links = (1.0 + spec.mass_rel) * (1.0 + spec.inertia_rel) - 1.0 + 2.0 * spec.com_rel;
        let rotor = (1.0 + spec.rotor_inertia_rel) * (1.0 + spec.gear_ratio_rel).powi(2) - 1.0;
        let cap = |v: f64| v.min(0.99);
        Self {
            mass_matrix: cap(links.max(rotor) + p),
            coriolis: cap(links + p),
            gravity: cap((1.0 + spec.mass_rel) * (1.0 + spec.com_rel) - 1.0 + p),
            friction: cap((1.0 + spec.gear_ratio_rel)
                * (1.0 + spec.coulomb_rel.max(spec.viscous_rel))
                - 1.0),
            input_gain: cap((1.0 + spec.gear_ratio_rel)
                * (1.0 + spec.torque_constant_rel)
                * (1.0 + spec.amplifier_gain_rel)
                - 1.0),
        }
    }
}

/// The per-joint bound β(t) of the module docs, one sample at a time; allocates nothing after
/// [`AdaptiveBound::new`].
#[derive(Debug, Clone)]
pub struct AdaptiveBound {
    model: Model,
    data: Data,
    u: ModelUncertainty,
    sigma: Option<f64>,
    l: Vector3<f64>,
    phi: Matrix3<f64>,
    /// Per joint: the a-posteriori error ε of the filter F's copy of the observer, and the
    /// last input b.
    eps: Vec<Vector3<f64>>,
    b_last: Vec<f64>,
    b: DVector<f64>,
    qdd: DVector<f64>,
    tau_in: DVector<f64>,
    coriolis: DVector<f64>,
    beta: DVector<f64>,
}

impl AdaptiveBound {
    /// The bound for `model`'s observer `observer` sampled every `dt` [s], with the stated
    /// uncertainty `u`.
    pub fn new(
        model: &Model,
        dt: f64,
        observer: &ObserverOptions,
        u: ModelUncertainty,
    ) -> Result<Self> {
        u.validate()?;
        model.check_actuated()?;
        let n = model.dof();
        let z = DVector::zeros(n);
        Ok(Self {
            model: model.clone(),
            data: Data::new(model),
            u,
            sigma: observer.coulomb_velocity_scale,
            l: gains(observer.bandwidth, dt)?,
            phi: transition(dt),
            eps: vec![Vector3::zeros(); n],
            b_last: vec![0.0; n],
            b: z.clone(),
            qdd: z.clone(),
            tau_in: z.clone(),
            coriolis: z.clone(),
            beta: z,
        })
    }

    /// Forgets the filter's state (the start of a run).
    pub fn reset(&mut self) {
        self.eps.fill(Vector3::zeros());
        self.b_last.fill(0.0);
        self.beta.fill(0.0);
    }

    /// The stated uncertainty.
    pub fn uncertainty(&self) -> &ModelUncertainty {
        &self.u
    }

    /// β of the last step [N·m].
    pub fn bound(&self) -> &DVector<f64> {
        &self.beta
    }

    /// The raw bound b of the last step (before the filter) [N·m].
    pub fn raw(&self) -> &DVector<f64> {
        &self.b
    }

    /// One sample: the observer's output `o` (after its correction) and the voltages `v`
    /// [V] commanded for the coming period. Returns β [N·m], one per joint.
    pub fn step(&mut self, o: &ObserverOutput, v: &[f64]) -> Result<&DVector<f64>> {
        self.raw_bound(o, v)?;
        for j in 0..self.b.len() {
            // F in error form (module docs of crate::bounds): ε⁻ = Φ·ε + e₃·Δb, ε = (I − l·H)·ε⁻,
            // β = b − ε[2].
            let mut e = self.phi * self.eps[j];
            e[2] += self.b[j] - self.b_last[j];
            let e0 = e[0];
            e -= self.l * e0;
            self.eps[j] = e;
            self.b_last[j] = self.b[j];
            self.beta[j] = (self.b[j] - e[2]).max(0.0);
        }
        Ok(&self.beta)
    }

    /// b of the module docs at the observer's estimate, into `self.b`.
    fn raw_bound(&mut self, o: &ObserverOutput, v: &[f64]) -> Result<()> {
        let n = self.b.len();
        let (q, qd) = (o.q.as_slice(), o.qd.as_slice());
        self.coriolis
            .copy_from(coriolis_torque(&self.model, &mut self.data, q, qd));
        nonlinear_effects(&self.model, &mut self.data, q, qd);
        let (gain, vmax) = (self.model.input_gain(), self.model.voltage_limit());
        let (visc, coul) = (self.model.viscous_joint(), self.model.coulomb_joint());
        for j in 0..n {
            self.tau_in[j] = gain[j] * v[j].clamp(-vmax[j], vmax[j]);
            let f = self.sigma.map_or(0.0, |s| coul[j] * (qd[j] / s).tanh());
            self.qdd[j] = self.tau_in[j] - visc[j] * qd[j] - self.data.nle[j] - f + o.tau_f[j];
        }
        self.data.M.copy_from(&o.m);
        factor_mass_matrix(&self.model, &mut self.data)?;
        solve_factored_mass_matrix(&self.model, &self.data, self.qdd.as_mut_slice());
        let u = self.u;
        for j in 0..n {
            let m: f64 = (0..n).map(|k| o.m[(j, k)].abs() * self.qdd[k].abs()).sum();
            let g = self.data.nle[j] - self.coriolis[j];
            self.b[j] = u.mass_matrix * m
                + u.coriolis * self.coriolis[j].abs()
                + u.gravity * g.abs()
                + u.friction * (coul[j] + (visc[j] * qd[j]).abs())
                + u.input_gain * self.tau_in[j].abs();
        }
        Ok(())
    }
}
