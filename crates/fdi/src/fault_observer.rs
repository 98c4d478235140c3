//! The fault-torque observer: a nonlinear observer of (θ, θ̇) and of an unknown joint torque
//! τ_f, built on the full dynamic model M(θ), C(θ, θ̇), g(θ) of eq. 1 (§3.1).
//!
//! # Why not the control observer's residual
//! The paper's residual r = θ − θ̂ (§4.3) comes from the Luenberger observer of the model
//! *linearised at the operating point*. Away from that point — during the move from θ0 to θe —
//! the linear model is wrong, and r is large without any fault (the paper's "non-negligible value
//! during the end-effector motion … about 0.75 s", Fig. 7). A threshold low enough to see faults
//! at θe then raises false alarms during every move. This observer uses the nonlinear model
//! along the actual trajectory instead, so its residuals are small everywhere the model is right,
//! moving or not.
//!
//! # The observer
//! The arm obeys (eq. 1 with the Coulomb term, paper-notes #2, and an unknown fault torque τ_f,
//! eq. 4's f_d expressed at the joint):
//!
//! ```text
//! M(θ)·θ̈ = N·Kc·K·sat(v) − N²·Fv·θ̇ − C(θ, θ̇)·θ̇ − g(θ) − N·Fs·tanh(θ̇/σ) + τ_f
//! ```
//!
//! Writing d = M⁻¹·τ_f (an unknown acceleration, assumed piecewise constant), the observer keeps
//! (θ̂, θ̂̇, d̂) and, at each sample k of period T:
//!
//! 1. *correction* with the measured y_k: innovation e_k = y_k − θ̂⁻_k, then
//!    `θ̂ += l₁·e`, `θ̂̇ += l₂·e`, `d̂ += l₃·e` (per joint, the same gains for every joint);
//! 2. *fault torque* τ̂_f = M(θ̂)·d̂ [N·m];
//! 3. *prediction* to k + 1: the model above integrated over T by one RK4 step with the
//!    commanded voltage held (zero-order hold, saturated at the amplifier's range as the real
//!    amplifier does) and d̂ constant.
//!
//! Linearised about the estimate, the estimation error of each joint is the discrete triple
//! integrator (θ, θ̇, d) with Φ = [[1, T, T²/2], [0, 1, T], [0, 0, 1]] observed through
//! H = [1, 0, 0], in current-estimator form e⁺ₖ₊₁ = (I − l·H)·Φ·e⁺ₖ. The gains place the three
//! eigenvalues of (I − l·H)·Φ at z = exp(−ω·T) (a triple pole at s = −ω), by Ackermann's formula
//! on the pair (Φ, H·Φ) (Franklin, Powell & Workman, *Digital Control of Dynamic Systems*, §8.2).
//! The couplings the linearisation neglects (∂f/∂θ, ∂f/∂θ̇: gravity stiffness, viscous damping,
//! a few s⁻¹) are small against ω.
//!
//! # Structure: why the torque estimate isolates actuator faults
//! With the same error dynamics F(z) on every joint, d̂ ≈ F·d = F·M⁻¹·τ_f, and
//! τ̂_f = M·d̂ ≈ F·τ_f as long as M changes slowly against ω: the j-th component of τ̂_f answers a
//! torque fault on joint j only (a generalised-momentum-observer-like decoupling; De Luca &
//! Mattone 2003). An encoder offset on joint j instead makes the innovation of joint j jump at
//! once, then a short, bipolar d̂ transient whose integral is zero, because a step in the
//! measurement is not a torque — see [`crate::isolation`].

use crate::error::{FdiError, Result, invalid, positive};
use ftarm_dynamics::{FixedData, FixedModel, Model};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use serde::{Deserialize, Serialize};

/// Default bandwidth ω of the estimation error [rad/s].
pub const DEFAULT_BANDWIDTH: f64 = 200.0;
/// Default velocity scale σ of the observer's smooth Coulomb term N·Fs·tanh(θ̇/σ) [rad/s].
pub const DEFAULT_COULOMB_VELOCITY_SCALE: f64 = 0.02;

/// Tunables of [`FaultObserver`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ObserverOptions {
    /// Bandwidth ω of the estimation error: triple pole at s = −ω [rad/s]. Default
    /// [`DEFAULT_BANDWIDTH`]. Faster detection, more noise on τ̂_f as ω grows; ω·T must stay
    /// below about 1.
    pub bandwidth: f64,
    /// σ of the smooth Coulomb term N·Fs·tanh(θ̂̇/σ) [rad/s]; `None` leaves Coulomb friction out
    /// of the observer's model. Default `Some(`[`DEFAULT_COULOMB_VELOCITY_SCALE`]`)`.
    pub coulomb_velocity_scale: Option<f64>,
}

impl Default for ObserverOptions {
    fn default() -> Self {
        Self {
            bandwidth: DEFAULT_BANDWIDTH,
            coulomb_velocity_scale: Some(DEFAULT_COULOMB_VELOCITY_SCALE),
        }
    }
}

/// The error dynamics' transition Φ of the triple integrator (θ, θ̇, d) over `dt` [s].
pub fn transition(dt: f64) -> Matrix3<f64> {
    Matrix3::new(1.0, dt, 0.5 * dt * dt, 0.0, 1.0, dt, 0.0, 0.0, 1.0)
}

/// Current-estimator gains l = (l₁, l₂, l₃) placing the eigenvalues of Φ(I − l·H) at
/// z = exp(−ω·dt) (triple), by Ackermann's formula on the pair (Φ, H·Φ): the a-posteriori
/// error evolves by (I − l·H)·Φ = Φ − l·(HΦ), whose characteristic polynomial is (z − p)³ for
/// l = (Φ − pI)³·O⁻¹·e₃, O = [HΦ; HΦ²; HΦ³] (Franklin, Powell & Workman, eq. 8.62).
/// Units: l₁ [1], l₂ [1/s], l₃ [1/s²].
pub fn gains(bandwidth: f64, dt: f64) -> Result<Vector3<f64>> {
    positive("bandwidth", bandwidth)?;
    positive("dt", dt)?;
    let phi = transition(dt);
    let p = (-bandwidth * dt).exp();
    let h = nalgebra::RowVector3::new(1.0, 0.0, 0.0);
    let o = Matrix3::from_rows(&[h * phi, h * phi * phi, h * phi * phi * phi]);
    let o_inv = o.try_inverse().ok_or_else(|| {
        invalid(
            "dt",
            format!("{dt} s makes the triple integrator unobservable"),
        )
    })?;
    let a = phi - Matrix3::identity() * p;
    Ok(a * a * a * o_inv * Vector3::new(0.0, 0.0, 1.0))
}

/// What the observer says at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObserverOutput<const N: usize> {
    /// Innovation e = y − θ̂⁻, measured minus predicted position [rad].
    pub innovation: SVector<f64, N>,
    /// Corrected position estimate θ̂ [rad].
    pub q: SVector<f64, N>,
    /// Corrected velocity estimate θ̂̇ [rad/s].
    pub qd: SVector<f64, N>,
    /// Fault-torque estimate τ̂_f = M(θ̂)·d̂ [N·m].
    pub tau_f: SVector<f64, N>,
    /// The actuated mass matrix M(θ̂) = Ia·N² + H(θ̂) at the corrected estimate [kg·m²] (its
    /// inverse gives the isolator's actuator patterns).
    pub m: SMatrix<f64, N, N>,
}

/// The nonlinear fault-torque observer; see the module docs. `N` is the number of joints (the
/// fixed-size fast path of the dynamics crate: joints about z).
#[derive(Debug, Clone)]
pub struct FaultObserver<const N: usize> {
    model: FixedModel<N>,
    data: FixedData<N>,
    /// N·Kc·K [N·m/V].
    input_gain: SVector<f64, N>,
    /// N²·Fv [N·m·s/rad].
    viscous: SVector<f64, N>,
    /// N·Fs [N·m].
    coulomb: SVector<f64, N>,
    /// Amplifier range [V].
    v_max: SVector<f64, N>,
    options: ObserverOptions,
    dt: f64,
    l: Vector3<f64>,
    q: SVector<f64, N>,
    qd: SVector<f64, N>,
    d: SVector<f64, N>,
    out: ObserverOutput<N>,
}

impl<const N: usize> FaultObserver<N> {
    /// An observer of `model` sampled every `dt` [s], at rest at θ = 0 until [`Self::reset`].
    pub fn new(model: &Model, dt: f64, options: ObserverOptions) -> Result<Self> {
        if let Some(s) = options.coulomb_velocity_scale {
            positive("coulomb_velocity_scale", s)?;
        }
        if options.bandwidth * dt > 1.5 {
            return Err(invalid(
                "bandwidth",
                format!(
                    "ω·T = {} is too large for a {dt} s sample (keep it below 1.5)",
                    options.bandwidth * dt
                ),
            ));
        }
        let l = gains(options.bandwidth, dt)?;
        let fixed = FixedModel::<N>::from_model(model)?;
        let sv = |v: &nalgebra::DVector<f64>| SVector::<f64, N>::from_column_slice(v.as_slice());
        let zero = SVector::zeros();
        Ok(Self {
            model: fixed,
            data: FixedData::default(),
            input_gain: sv(model.input_gain()),
            viscous: sv(model.viscous_joint()),
            coulomb: sv(model.coulomb_joint()),
            v_max: sv(model.voltage_limit()),
            options,
            dt,
            l,
            q: zero,
            qd: zero,
            d: zero,
            out: ObserverOutput {
                innovation: zero,
                q: zero,
                qd: zero,
                tau_f: zero,
                m: SMatrix::identity(),
            },
        })
    }

    /// Starts from θ̂ = `q0` [rad], θ̂̇ = `qd0` [rad/s], no fault torque: the prediction for the
    /// first sample is `q0` itself (the first [`Self::step`] should get the measurement at the
    /// time of `q0`).
    pub fn reset(&mut self, q0: &[f64], qd0: &[f64]) -> Result<()> {
        self.q = vector(q0, "q0")?;
        self.qd = vector(qd0, "qd0")?;
        self.d = SVector::zeros();
        Ok(())
    }

    /// The sampling period T [s].
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// The correction gains (l₁, l₂, l₃).
    pub fn gains(&self) -> Vector3<f64> {
        self.l
    }
    /// The options.
    pub fn options(&self) -> &ObserverOptions {
        &self.options
    }
    /// The output of the last step.
    pub fn output(&self) -> &ObserverOutput<N> {
        &self.out
    }
    /// The predicted position θ̂⁻ for the next sample [rad].
    pub fn predicted_q(&self) -> &SVector<f64, N> {
        &self.q
    }

    /// One sample: corrects with the measured positions `y` [rad], then predicts the next
    /// sample with the voltages `v` [V] commanded for the coming period. Allocates nothing.
    ///
    /// Errors: non-finite inputs, a mass matrix that is not positive definite.
    pub fn step(&mut self, y: &SVector<f64, N>, v: &SVector<f64, N>) -> Result<&ObserverOutput<N>> {
        check_finite(y, "y")?;
        check_finite(v, "v")?;
        let e = y - self.q;
        self.q += e * self.l[0];
        self.qd += e * self.l[1];
        self.d += e * self.l[2];
        // The model at the corrected estimate serves both τ̂_f = M·d̂ and the first RK4 stage.
        let (mut m, b) = self.model.terms(&mut self.data, &self.q, &self.qd);
        for j in 0..N {
            m[(j, j)] += self.model.reflected_inertia[j];
        }
        self.out = ObserverOutput {
            innovation: e,
            q: self.q,
            qd: self.qd,
            tau_f: m * self.d,
            m,
        };
        // Prediction: RK4 over one period, command held, d̂ constant.
        let tau_in = self
            .input_gain
            .component_mul(&v.zip_map(&self.v_max, |vi, lim| vi.clamp(-lim, lim)));
        let h = self.dt;
        let (q0, v0) = (self.q, self.qd);
        let k1 = self.accel_with(m, b, &v0, &tau_in)?;
        let (q1, v1) = (q0 + v0 * (0.5 * h), v0 + k1 * (0.5 * h));
        let k2 = self.accel(&q1, &v1, &tau_in)?;
        let (q2, v2) = (q0 + v1 * (0.5 * h), v0 + k2 * (0.5 * h));
        let k3 = self.accel(&q2, &v2, &tau_in)?;
        let (q3, v3) = (q0 + v2 * h, v0 + k3 * h);
        let k4 = self.accel(&q3, &v3, &tau_in)?;
        self.q = q0 + (v0 + v1 * 2.0 + v2 * 2.0 + v3) * (h / 6.0);
        self.qd = v0 + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        Ok(&self.out)
    }

    /// θ̈ of the observer's model plus d̂ [rad/s²].
    fn accel(
        &mut self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        tau_in: &SVector<f64, N>,
    ) -> Result<SVector<f64, N>> {
        let (mut m, b) = self.model.terms(&mut self.data, q, qd);
        for j in 0..N {
            m[(j, j)] += self.model.reflected_inertia[j];
        }
        self.accel_with(m, b, qd, tau_in)
    }

    /// θ̈ = M⁻¹·(τ_in − N²·Fv·θ̇ − b − N·Fs·tanh(θ̇/σ)) + d̂ for the actuated mass matrix `m` and
    /// b = C·θ̇ + g.
    fn accel_with(
        &self,
        m: SMatrix<f64, N, N>,
        b: SVector<f64, N>,
        qd: &SVector<f64, N>,
        tau_in: &SVector<f64, N>,
    ) -> Result<SVector<f64, N>> {
        let mut rhs = tau_in - self.viscous.component_mul(qd) - b;
        if let Some(s) = self.options.coulomb_velocity_scale {
            for j in 0..N {
                rhs[j] -= self.coulomb[j] * (qd[j] / s).tanh();
            }
        }
        let chol = m.cholesky().ok_or_else(|| FdiError::NotFinite {
            what: "mass matrix (not positive definite)".into(),
            index: 0,
            value: m[(0, 0)],
        })?;
        Ok(chol.solve(&rhs) + self.d)
    }
}

/// Copies a slice into an `SVector`, checking its length and values.
pub(crate) fn vector<const N: usize>(x: &[f64], what: &str) -> Result<SVector<f64, N>> {
    if x.len() != N {
        return Err(invalid(what, format!("{} values for {N} joints", x.len())));
    }
    let v = SVector::<f64, N>::from_column_slice(x);
    check_finite(&v, what)?;
    Ok(v)
}

fn check_finite<const N: usize>(x: &SVector<f64, N>, what: &str) -> Result<()> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(FdiError::NotFinite {
            what: what.into(),
            index: i,
            value: x[i],
        }),
        None => Ok(()),
    }
}
