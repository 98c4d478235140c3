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
//!    amplifier does), d̂ constant and M held at M(θ̂_k) over the step (C·θ̇ + g and the
//!    friction at each stage): the same assumption the torque estimate τ̂_f = M·d̂ makes, that M
//!    changes slowly against ω. Over T = 1 ms M(θ) moves by ∂M/∂θ·θ̇·T, a relative 10⁻³ at
//!    1 rad/s, so the prediction moves by about 10⁻³ of its acceleration term, T²/2·Δθ̈ ≈ 10⁻⁸ rad,
//!    three orders below an encoder count (docs/fdi.md, "Campaign throughput": the reference
//!    campaign's verdicts are unchanged); one CRBA and one LDLᵀ per sample instead of four.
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
use ftarm_dynamics::{
    Data, Model, actuated_terms, factor_mass_matrix, nonlinear_effects, solve_factored_mass_matrix,
};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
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

/// What the observer says at one sample (vectors of the arm's n joints).
#[derive(Debug, Clone, PartialEq)]
pub struct ObserverOutput {
    /// Innovation e = y − θ̂⁻, measured minus predicted position [rad].
    pub innovation: DVector<f64>,
    /// Corrected position estimate θ̂ [rad].
    pub q: DVector<f64>,
    /// Corrected velocity estimate θ̂̇ [rad/s].
    pub qd: DVector<f64>,
    /// Fault-torque estimate τ̂_f = M(θ̂)·d̂ [N·m].
    pub tau_f: DVector<f64>,
    /// The actuated mass matrix M(θ̂) = Ia·N² + H(θ̂) at the corrected estimate [kg·m²] (its
    /// inverse gives the isolator's actuator patterns).
    pub m: DMatrix<f64>,
}

impl ObserverOutput {
    /// Zeros (identity M) for `n` joints.
    pub fn zeros(n: usize) -> Self {
        Self {
            innovation: DVector::zeros(n),
            q: DVector::zeros(n),
            qd: DVector::zeros(n),
            tau_f: DVector::zeros(n),
            m: DMatrix::identity(n, n),
        }
    }
}

/// The nonlinear fault-torque observer; see the module docs. Sized at run time on the model's
/// n joints, any joint axes (the dynamics crate's [`Model`]/[`Data`] API, which takes its own
/// fixed-size fast path where it has one); every buffer of a step is allocated here, once.
#[derive(Debug, Clone)]
pub struct FaultObserver {
    model: Model,
    data: Data,
    n: usize,
    /// N·Kc·K [N·m/V].
    input_gain: DVector<f64>,
    /// N²·Fv [N·m·s/rad].
    viscous: DVector<f64>,
    /// N·Fs [N·m].
    coulomb: DVector<f64>,
    /// Amplifier range [V].
    v_max: DVector<f64>,
    options: ObserverOptions,
    dt: f64,
    l: Vector3<f64>,
    q: DVector<f64>,
    qd: DVector<f64>,
    d: DVector<f64>,
    out: ObserverOutput,
    // --- scratch of one step ---
    tau_in: DVector<f64>,
    /// RK4 stage state (θ, θ̇).
    qs: DVector<f64>,
    vs: DVector<f64>,
    /// RK4 stage acceleration.
    k: DVector<f64>,
    /// Σ of the stage velocities and accelerations with the RK4 weights.
    acc_q: DVector<f64>,
    acc_v: DVector<f64>,
    /// The θ̂ at which `data` holds M(θ̂) and its factor, when `m_valid` (see [`Self::step`]).
    m_at: DVector<f64>,
    m_valid: bool,
}

impl FaultObserver {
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
        model.check_actuated()?;
        let n = model.dof();
        let zero = DVector::zeros(n);
        Ok(Self {
            model: model.clone(),
            data: Data::new(model),
            n,
            input_gain: model.input_gain().clone(),
            viscous: model.viscous_joint().clone(),
            coulomb: model.coulomb_joint().clone(),
            v_max: model.voltage_limit().clone(),
            options,
            dt,
            l,
            q: zero.clone(),
            qd: zero.clone(),
            d: zero.clone(),
            out: ObserverOutput::zeros(n),
            tau_in: zero.clone(),
            qs: zero.clone(),
            vs: zero.clone(),
            k: zero.clone(),
            acc_q: zero.clone(),
            acc_v: zero.clone(),
            m_at: zero,
            m_valid: false,
        })
    }

    /// Number of joints n.
    pub fn dof(&self) -> usize {
        self.n
    }

    /// Starts from θ̂ = `q0` [rad], θ̂̇ = `qd0` [rad/s], no fault torque: the prediction for the
    /// first sample is `q0` itself (the first [`Self::step`] should get the measurement at the
    /// time of `q0`).
    pub fn reset(&mut self, q0: &[f64], qd0: &[f64]) -> Result<()> {
        check(q0, self.n, "q0")?;
        check(qd0, self.n, "qd0")?;
        self.q.copy_from_slice(q0);
        self.qd.copy_from_slice(qd0);
        self.d.fill(0.0);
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
    pub fn output(&self) -> &ObserverOutput {
        &self.out
    }
    /// The predicted position θ̂⁻ for the next sample [rad].
    pub fn predicted_q(&self) -> &DVector<f64> {
        &self.q
    }

    /// One sample: corrects with the measured positions `y` [rad], then predicts the next
    /// sample with the voltages `v` [V] commanded for the coming period. Allocates nothing.
    ///
    /// Errors: inputs of the wrong length or not finite, a mass matrix that is not positive
    /// definite.
    pub fn step(&mut self, y: &[f64], v: &[f64]) -> Result<&ObserverOutput> {
        let n = self.n;
        check(y, n, "y")?;
        check(v, n, "v")?;
        for j in 0..n {
            let e = y[j] - self.q[j];
            self.out.innovation[j] = e;
            self.q[j] += e * self.l[0];
            self.qd[j] += e * self.l[1];
            self.d[j] += e * self.l[2];
            self.tau_in[j] = self.input_gain[j] * v[j].clamp(-self.v_max[j], self.v_max[j]);
        }
        // The model at the corrected estimate serves both τ̂_f = M·d̂ and the first RK4 stage.
        // At rest θ̂ can stay the same bit for bit from one sample to the next: then `data`
        // still holds M(θ̂) and its factor (nothing else writes them), and only C·θ̇ + g, the
        // same Newton–Euler pass as in `actuated_terms`, is formed again: the same numbers.
        let same_m = self.holds_m_at_q();
        if same_m {
            nonlinear_effects(
                &self.model,
                &mut self.data,
                self.q.as_slice(),
                self.qd.as_slice(),
            );
        } else {
            actuated_terms(
                &self.model,
                &mut self.data,
                self.q.as_slice(),
                self.qd.as_slice(),
            );
        }
        self.out.m.copy_from(&self.data.M);
        self.out.q.copy_from(&self.q);
        self.out.qd.copy_from(&self.qd);
        self.out.m.mul_to(&self.d, &mut self.out.tau_f);
        // Prediction: RK4 over one period, command held, d̂ constant, M(θ̂) factored once and
        // held; (θ, θ̂̇) of the start stay in self.q, self.qd until the end. The weighted sums
        // are accumulated in the order v₀ + 2v₁ + 2v₂ + v₃.
        let h = self.dt;
        if !same_m {
            // Forgotten first, so that a failed factorisation leaves no stale memo.
            self.m_valid = false;
            factor_mass_matrix(&self.model, &mut self.data)?;
            self.m_at.copy_from(&self.q);
            self.m_valid = true;
        }
        self.vs.copy_from(&self.qd);
        self.accel_at_data(); // k1 at (θ̂, θ̂̇)
        self.acc_q.copy_from(&self.qd);
        self.acc_v.copy_from(&self.k);
        for (frac, w) in [(0.5, 2.0), (0.5, 2.0), (1.0, 1.0)] {
            // (θ_s, θ̇_s) = (θ₀ + θ̇_{s−1}·c·h, θ̇₀ + k_{s−1}·c·h).
            for j in 0..n {
                self.qs[j] = self.q[j] + self.vs[j] * (frac * h);
                self.vs[j] = self.qd[j] + self.k[j] * (frac * h);
            }
            self.acc_q.axpy(w, &self.vs, 1.0);
            nonlinear_effects(
                &self.model,
                &mut self.data,
                self.qs.as_slice(),
                self.vs.as_slice(),
            );
            self.accel_at_data();
            self.acc_v.axpy(w, &self.k, 1.0);
        }
        for j in 0..n {
            self.q[j] += self.acc_q[j] * (h / 6.0);
            self.qd[j] += self.acc_v[j] * (h / 6.0);
        }
        Ok(&self.out)
    }

    /// Whether `data` holds M and its factor at the current θ̂ (bit for bit).
    fn holds_m_at_q(&self) -> bool {
        self.m_valid
            && self
                .m_at
                .iter()
                .zip(self.q.iter())
                .fold(true, |eq, (a, b)| eq & (a.to_bits() == b.to_bits()))
    }

    /// `self.k` = θ̈ = M⁻¹·(τ_in − N²·Fv·θ̇ − b − N·Fs·tanh(θ̇/σ)) + d̂ at the stage velocity
    /// `self.vs`, with M(θ̂) factored in `data` and b = C·θ̇ + g in `data.nle`.
    fn accel_at_data(&mut self) {
        let n = self.n;
        for j in 0..n {
            let qd = self.vs[j];
            let mut r = self.tau_in[j] - self.viscous[j] * qd - self.data.nle[j];
            if let Some(s) = self.options.coulomb_velocity_scale {
                r -= self.coulomb[j] * (qd / s).tanh();
            }
            self.k[j] = r;
        }
        solve_factored_mass_matrix(&self.model, &self.data, self.k.as_mut_slice());
        self.k += &self.d;
    }
}

/// Checks a slice's length against `n` joints and its values.
pub(crate) fn check(x: &[f64], n: usize, what: &str) -> Result<()> {
    if x.len() != n {
        return Err(invalid(what, format!("{} values for {n} joints", x.len())));
    }
    match x.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(FdiError::NotFinite {
            what: what.into(),
            index: i,
            value: x[i],
        }),
        None => Ok(()),
    }
}
