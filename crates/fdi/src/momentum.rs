//! The generalized-momentum observer: a residual that works on measured q, q̇ and τ, and the
//! monitor a real-time loop calls once per sample.
//!
//! # The residual (De Luca & Mattone 2003)
//! With p = M(θ)·θ̇ the generalized momentum, ṗ = τ + Cᵀ(θ, θ̇)·θ̇ − g(θ) − τ_f(θ̇) + τ_ext
//! (ftarm_dynamics::momentum). The observer
//!
//! ```text
//! r(t) = K·( p(t) − p(0) − ∫₀ᵗ (β + r) ds ),   β = τ − τ_f(θ̇) + Cᵀ(θ, θ̇)·θ̇ − g(θ)
//! ```
//!
//! (A. De Luca, R. Mattone, "Actuator failure detection and isolation using generalized
//! momenta", ICRA 2003; S. Haddadin, A. De Luca, A. Albu-Schäffer, "Robot collisions: a survey
//! on detection, isolation, and identification", IEEE T-RO 33(6), 2017, §IV) obeys
//! ṙ = K·(τ_ext − r): with K = diag(K_j) each r_j is a first-order low-pass of the external or
//! fault torque on joint j alone, time constant 1/K_j, and no acceleration is needed.
//!
//! **Discrete form** (what [`MomentumObserver::step`] runs). Between samples k−1 and k,
//! dt = t_k − t_{k−1}, the filter ṙ = K(ṗ − β − r) is integrated exactly with ṗ − β held at its
//! mean over the step — p's increment over dt and β by the trapezoid rule:
//!
//! ```text
//! r_k = a·r_{k−1} + (1 − a)·( (p_k − p_{k−1})/dt − (β_k + β_{k−1})/2 ),   a = e^(−K·dt)
//! ```
//!
//! The input's part of β is taken over the step as stated by [`InputHold`]: linear between
//! u_{k−1} and u_k (the trapezoid, as above; a measured torque or current), or u_{k−1} held
//! (zero-order hold: a digital controller's command, applied from its sample to the next).
//! Under a zero-order hold the trapezoid errs by (τ_k − τ_{k−1})/2 over each step: a command
//! that jumps (a controller's reaction to a fault, an encoder offset) then reads for one step
//! as half its jump of unexplained torque.
//!
//! For a constant τ_ext this gives r_k = τ_ext·(1 − e^(−K·t_k)) up to the trapezoid error of β,
//! for any dt (no stability bound K·dt < 2 as the forward-Euler form r_k = r_{k−1} +
//! K·dt·(…) of the literature has, whose first-order expansion it is). (1 − a)/dt ≤ K: the
//! momentum increment is weighted by at most K, never by 1/dt, so no differentiation noise.
//!
//! **Isolation.** r_j estimates the fault torque on joint j only (K diagonal, no coupling in
//! the steady state), so the channel that rises isolates the joint, as the fault-torque
//! observer's channels do for the voltage-level arm ([`crate::fault_observer`]). An external
//! force on a link instead shows on every joint up to that link (τ_ext = Jᵀ·F): the most
//! distal joint whose channel is up is the link touched (Haddadin et al. 2017, §V).
//!
//! **The encoder channel.** A wrong encoder is not a torque: the residual may see it only
//! through the model. The second channel checks the logged q against the logged q̇:
//! e_k = λ·e_{k−1} + (q_k − q_{k−1} − dt·(q̇_k + q̇_{k−1})/2), λ = e^(−dt/τ_e), the discrepancy
//! of q from the trapezoid integral of q̇ accumulated over the last τ_e. A step offset of the
//! encoder shows at once at its full size and fades with τ_e; a drift of rate d settles at
//! d·τ_e. (A driver that computes q̇ by differencing the same encoder hides an offset from
//! this channel except for one sample's spike of q̇: docs/fdi.md.)
//!
//! # The input levels
//! [`InputLevel::Torque`] (a joint torque, e.g. Franka's τ_J or a UR's target moment),
//! [`InputLevel::Current`] (a motor current: τ = k·i with the drive gain k of each joint from the
//! torque model), [`InputLevel::Voltage`] (today's amplifier voltage: τ = N·Kc·K·v after the
//! amplifier's saturation, the actuated robot files).
//!
//! ```
//! use ftarm_dynamics::{Data, Model, TorqueModel, gravity};
//! use ftarm_fdi::{InputLevel, MomentumMonitor, MomentumObserver, MomentumOptions};
//! use ftarm_kinematics::Robot;
//! use std::sync::Arc;
//!
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/robots/ur5.json");
//! let model = Arc::new(Model::new(&Robot::from_file(path)?)?);
//! let q = [0.0, -1.2, 1.0, -0.5, 0.3, 0.0];
//! let g: Vec<f64> = gravity(&model, &mut Data::new(&model), &q).iter().copied().collect();
//! let opts = MomentumOptions::uniform(6, 50.0); // K = 50 /s: time constant 20 ms
//! let obs = MomentumObserver::new(model, TorqueModel::rigid(6), InputLevel::Torque, &opts)?;
//! // Torque channels at 0.5 N·m, encoder channels at 1 mrad, alarm after 3 samples.
//! let mut mon = MomentumMonitor::new(obs, &[0.5, 0.5, 0.5, 0.5, 0.5, 0.5,
//!                                          1e-3, 1e-3, 1e-3, 1e-3, 1e-3, 1e-3], 3)?;
//! // The arm held at rest: the logged torque is g(q) until the joint 2 torque sensor reads
//! // 1 N·m that the arm (held by an external fixture) does not feel: an unexplained torque.
//! let mut first = None;
//! for k in 0..200 {
//!     let mut tau = g.clone();
//!     if k >= 100 { tau[1] -= 1.0; }
//!     let d = mon.step(k as f64 * 1e-3, &q, &[0.0; 6], &tau)?;
//!     first = first.or(d.raised);
//! }
//! let alarm = first.expect("an alarm");
//! assert_eq!(alarm.joint, 1);
//! // The trapezoid rule reads the step between samples 99 and 100 as a ramp, so m samples
//! // after it r₂ = 1 − aᵐ⁻¹·(1 + a)/2, a = e^(−K·dt): above 0.5 from m = 15 (t = 0.114 s),
//! // raised two samples later.
//! assert!((alarm.time - 0.116).abs() < 1e-9);
//! let a = (-50.0f64 * 1e-3).exp();
//! let r2 = 1.0 - a.powi(99) * (1.0 + a) / 2.0;
//! assert!((mon.observer().residual()[1] - r2).abs() < 1e-9);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::alarm::{AlarmBank, ChannelOutput};
use crate::decision::RuleSpec;
use crate::error::{FdiError, Result, invalid, positive};
use ftarm_dynamics::{Model, MomentumTerms, TorqueModel, momentum_terms};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// What the monitor's input is (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum InputLevel {
    /// Joint torque [N·m].
    Torque,
    /// Motor current [A], τ = k·i with the torque model's drive gains.
    Current,
    /// Amplifier input voltage [V], τ = N·Kc·K·sat(v) (an actuated robot file).
    Voltage,
}

/// How the logged input is taken over the interval between two samples (module docs,
/// "Discrete form"). Either way only the samples at or before the interval's end are used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InputHold {
    /// Linear between the samples (the trapezoid rule): right for a measured input (a joint
    /// torque sensor, a measured current) that varies continuously.
    #[default]
    Linear,
    /// The earlier sample held over the interval (zero-order hold): right for a digital
    /// controller's command, logged at t_k and applied over [t_k, t_{k+1}).
    ZeroOrder,
}

/// Tunables of [`MomentumObserver`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MomentumOptions {
    /// Observer gain K_j per joint [1/s] (time constant 1/K_j), each finite and > 0.
    pub gain_per_s: Vec<f64>,
    /// Horizon τ_e of the encoder-consistency channel [s], > 0.
    pub encoder_horizon_s: f64,
    /// How the input is taken between samples. Default linear.
    #[serde(default)]
    pub input_hold: InputHold,
}

/// Default observer gain [1/s]: a 20 ms time constant, fast against a fault's effect on the
/// motion, slow against a 1 kHz log's sample noise.
pub const DEFAULT_GAIN_PER_S: f64 = 50.0;
/// Default horizon of the encoder-consistency channel [s].
pub const DEFAULT_ENCODER_HORIZON_S: f64 = 0.02;

impl MomentumOptions {
    /// The same gain K [1/s] on all n joints, and the default encoder horizon.
    pub fn uniform(n: usize, gain_per_s: f64) -> Self {
        Self {
            gain_per_s: vec![gain_per_s; n],
            encoder_horizon_s: DEFAULT_ENCODER_HORIZON_S,
            input_hold: InputHold::Linear,
        }
    }

    /// The same options with the input taken between samples as `hold`.
    pub fn with_input_hold(mut self, hold: InputHold) -> Self {
        self.input_hold = hold;
        self
    }
}

/// The generalized-momentum observer and the encoder-consistency channel (module docs). Sized
/// at construction; [`MomentumObserver::step`] allocates nothing.
#[derive(Debug, Clone)]
pub struct MomentumObserver {
    model: Arc<Model>,
    torque: TorqueModel,
    level: InputLevel,
    input_gain: Vec<f64>,
    input_limit: Vec<f64>,
    gain: Vec<f64>,
    horizon: f64,
    hold: InputHold,
    terms: MomentumTerms,
    fric: Vec<f64>,
    /// The state's part of β: −τ_f + Cᵀq̇ − g (the input's part is `tau`).
    beta: Vec<f64>,
    tau: Vec<f64>,
    p: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    r: Vec<f64>,
    e: Vec<f64>,
    t: Option<f64>,
    /// The dt of `decay` and `lambda`: regular sampling pays for the exponentials once.
    decay_dt: f64,
    decay: Vec<f64>,
    lambda: f64,
}

/// The input's gain to joint torque and its saturation, per joint.
fn input_conversion(
    model: &Model,
    torque: &TorqueModel,
    level: InputLevel,
) -> Result<(Vec<f64>, Vec<f64>)> {
    let n = model.dof();
    match level {
        InputLevel::Torque => Ok((vec![1.0; n], vec![f64::INFINITY; n])),
        InputLevel::Current => {
            let mut k = Vec::with_capacity(n);
            for j in 0..n {
                k.push(torque.drive_gain(j).ok_or_else(|| {
                    invalid(
                        "drive_gain",
                        format!(
                            "joint {} ({}) has no drive gain k [N·m/A] for a current input: \
                             give it in the torque model",
                            j + 1,
                            model.joint_names()[j]
                        ),
                    )
                })?);
            }
            Ok((k, vec![f64::INFINITY; n]))
        }
        InputLevel::Voltage => {
            model.check_actuated()?;
            Ok((
                model.input_gain().iter().copied().collect(),
                model.voltage_limit().iter().copied().collect(),
            ))
        }
    }
}

impl MomentumObserver {
    /// An observer of `model` with the joint side `torque` (friction, armature, drive gains),
    /// fed `level` inputs. Errors: mismatched sizes, a gain or horizon not > 0, a current input
    /// without drive gains, a voltage input on a robot without actuators.
    pub fn new(
        model: Arc<Model>,
        torque: TorqueModel,
        level: InputLevel,
        opts: &MomentumOptions,
    ) -> Result<Self> {
        let n = model.dof();
        if torque.dof() != n || opts.gain_per_s.len() != n {
            return Err(invalid(
                "gain_per_s",
                format!(
                    "{} gains and a torque model of {} joints for an arm of {n}",
                    opts.gain_per_s.len(),
                    torque.dof()
                ),
            ));
        }
        for (j, &k) in opts.gain_per_s.iter().enumerate() {
            positive(&format!("gain_per_s[{j}]"), k)?;
        }
        positive("encoder_horizon_s", opts.encoder_horizon_s)?;
        let (input_gain, input_limit) = input_conversion(&model, &torque, level)?;
        let terms = MomentumTerms::new(&model);
        let z = vec![0.0; n];
        Ok(Self {
            model,
            torque,
            level,
            input_gain,
            input_limit,
            gain: opts.gain_per_s.clone(),
            horizon: opts.encoder_horizon_s,
            hold: opts.input_hold,
            terms,
            fric: z.clone(),
            beta: z.clone(),
            tau: z.clone(),
            p: z.clone(),
            q: z.clone(),
            qd: z.clone(),
            r: z.clone(),
            e: z.clone(),
            t: None,
            decay_dt: f64::NAN,
            decay: z,
            lambda: 0.0,
        })
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.gain.len()
    }
    /// The options it was built with.
    pub fn options(&self) -> MomentumOptions {
        MomentumOptions {
            gain_per_s: self.gain.clone(),
            encoder_horizon_s: self.horizon,
            input_hold: self.hold,
        }
    }
    /// The input level.
    pub fn level(&self) -> InputLevel {
        self.level
    }
    /// The model.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }
    /// The torque-level model (friction, armature, drive gains).
    pub fn torque_model(&self) -> &TorqueModel {
        &self.torque
    }
    /// The momentum residual r [N·m] of the last sample.
    pub fn residual(&self) -> &[f64] {
        &self.r
    }
    /// The encoder-consistency channel e [rad] of the last sample.
    pub fn encoder(&self) -> &[f64] {
        &self.e
    }
    /// The input of the last sample as joint torque [N·m] (after gain and saturation).
    pub fn input_torque(&self, j: usize) -> f64 {
        self.tau[j]
    }

    /// Forgets the past: the next sample starts the observer again (r = 0, p(0) taken there).
    pub fn reset(&mut self) {
        self.t = None;
        self.r.fill(0.0);
        self.e.fill(0.0);
    }

    /// Feeds the sample at time `t` [s]: positions `q` [rad], velocities `qd` [rad/s] and the
    /// input `u` in the unit of the level. The first sample (and the first after
    /// [`MomentumObserver::reset`]) starts the observer: r = 0 there. Errors, leaving the
    /// state as it was: wrong lengths, a value that is not finite, time not after the last
    /// sample's.
    pub fn step(&mut self, t: f64, q: &[f64], qd: &[f64], u: &[f64]) -> Result<()> {
        self.check(t, q, qd, u)?;
        let n = self.dof();
        let prev_t = self.t;
        // β_{k−1} and p_{k−1} are kept in `beta` / `p` until the update below has used them.
        momentum_terms(
            &self.model,
            &mut self.terms,
            q,
            qd,
            self.torque.armature().as_slice(),
        );
        self.torque.friction_torque(qd, &mut self.fric);
        match prev_t {
            Some(t0) => {
                self.update_decay(t - t0);
                self.advance(t - t0, q, qd, u);
            }
            None => self.start(u),
        }
        self.q.copy_from_slice(&q[..n]);
        self.qd.copy_from_slice(&qd[..n]);
        self.t = Some(t);
        Ok(())
    }

    /// The input of joint j as joint torque: gain and saturation.
    #[inline(always)]
    fn torque_of(gain: f64, limit: f64, u: f64) -> f64 {
        gain * u.clamp(-limit, limit)
    }

    /// The first sample (module docs): r = e = 0; β, τ and p kept for the next step.
    fn start(&mut self, u: &[f64]) {
        let n = self.dof();
        self.r.fill(0.0);
        self.e.fill(0.0);
        for j in 0..n {
            self.tau[j] = Self::torque_of(self.input_gain[j], self.input_limit[j], u[j]);
            self.beta[j] = -self.fric[j] + self.terms.coriolis_transpose_qd[j] - self.terms.g[j];
            self.p[j] = self.terms.p[j];
        }
    }

    /// One step of dt from the kept sample (module docs, "Discrete form"), every slice cut to
    /// n first so that the joint loop carries no bounds check.
    #[inline(always)]
    fn advance(&mut self, dt: f64, q: &[f64], qd: &[f64], u: &[f64]) {
        let n = self.dof();
        let (q, qd, u) = (&q[..n], &qd[..n], &u[..n]);
        let (gain, limit) = (&self.input_gain[..n], &self.input_limit[..n]);
        let (fric, decay) = (&self.fric[..n], &self.decay[..n]);
        let ctq = &self.terms.coriolis_transpose_qd.as_slice()[..n];
        let (g, p_now) = (&self.terms.g.as_slice()[..n], &self.terms.p.as_slice()[..n]);
        let (beta_k, tau_k, p_k) = (&mut self.beta[..n], &mut self.tau[..n], &mut self.p[..n]);
        let (q_k, qd_k) = (&self.q[..n], &self.qd[..n]);
        let (r, e) = (&mut self.r[..n], &mut self.e[..n]);
        let (hold, lambda) = (self.hold, self.lambda);
        for j in 0..n {
            let tau = Self::torque_of(gain[j], limit[j], u[j]);
            let beta = -fric[j] + ctq[j] - g[j];
            let p = p_now[j];
            let a = decay[j];
            let tau_mean = match hold {
                InputHold::Linear => 0.5 * (tau + tau_k[j]),
                InputHold::ZeroOrder => tau_k[j],
            };
            let drive = (p - p_k[j]) / dt - 0.5 * (beta + beta_k[j]) - tau_mean;
            r[j] = a * r[j] + (1.0 - a) * drive;
            let dq = q[j] - q_k[j] - 0.5 * dt * (qd[j] + qd_k[j]);
            e[j] = lambda * e[j] + dq;
            beta_k[j] = beta;
            tau_k[j] = tau;
            p_k[j] = p;
        }
    }

    /// a_j = e^(−K_j·dt) and λ = e^(−dt/τ_e), recomputed only when dt changes by more than
    /// 1e-9 of itself (stamps such as k·1e-3 differ in their last bits from step to step; the
    /// exponentials' relative error from that tolerance is below K·dt·1e-9).
    fn update_decay(&mut self, dt: f64) {
        if (dt - self.decay_dt).abs() > 1e-9 * dt || self.decay_dt.is_nan() {
            for (a, k) in self.decay.iter_mut().zip(&self.gain) {
                *a = (-k * dt).exp();
            }
            self.lambda = (-dt / self.horizon).exp();
            self.decay_dt = dt;
        }
    }

    fn check(&self, t: f64, q: &[f64], qd: &[f64], u: &[f64]) -> Result<()> {
        let n = self.dof();
        if q.len() != n || qd.len() != n || u.len() != n {
            return Err(invalid(
                "sample",
                format!(
                    "q, q̇ and input need {n} values each, got {}, {}, {}",
                    q.len(),
                    qd.len(),
                    u.len()
                ),
            ));
        }
        if !t.is_finite() {
            return Err(not_finite("time", 0, t));
        }
        // One test per joint on the path every sample takes (the three tests joined without
        // a branch); only a sample that fails it is searched for the value to name.
        let all_finite = (q.iter().zip(qd).zip(u))
            .all(|((a, b), c)| a.is_finite() & b.is_finite() & c.is_finite());
        if all_finite {
            return self.check_time(t);
        }
        for (what, v) in [("q", q), ("qd", qd), ("input", u)] {
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(not_finite(what, i, v[i]));
            }
        }
        self.check_time(t)
    }

    /// Time after the last sample's.
    fn check_time(&self, t: f64) -> Result<()> {
        if let Some(t0) = self.t
            && t <= t0
        {
            return Err(invalid(
                "time",
                format!("{t} s is not after the previous sample's {t0} s"),
            ));
        }
        Ok(())
    }
}

fn not_finite(what: &str, index: usize, value: f64) -> FdiError {
    FdiError::NotFinite {
        what: what.to_owned(),
        index,
        value,
    }
}

/// Which residual channel raised an alarm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MomentumChannel {
    /// The momentum residual r_j: a torque on joint j the model does not explain (an actuator
    /// fault, a collision, a model error).
    Torque,
    /// The encoder-consistency channel e_j: q and q̇ of joint j disagree (an encoder fault).
    Encoder,
}

/// One alarm of the [`MomentumMonitor`]: when, which joint and which channel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MomentumAlarm {
    /// Time the alarm was raised (the persistence-th exceeding sample) [s].
    pub time: f64,
    /// Time of the first sample of that run of exceedances [s].
    pub first_exceeded: f64,
    /// The joint, from 0.
    pub joint: usize,
    /// The channel, which is the isolated kind: a joint-torque fault or an encoder fault.
    pub channel: MomentumChannel,
    /// |residual| / threshold at `time`.
    pub ratio: f64,
}

/// What the monitor says about one sample.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MomentumDecision {
    /// Whether any channel's alarm is up.
    pub alarm_up: bool,
    /// The alarm raised at this sample, if any (when several channels rise at one sample, the
    /// one furthest above its threshold).
    pub raised: Option<MomentumAlarm>,
    /// Channels whose alarm rose at this sample.
    pub raised_count: usize,
}

/// The momentum observer followed by one fixed-threshold channel per joint and residual kind
/// (torque channels of joints 1…n, then encoder channels) with persistence: the library
/// monitor a real-time loop calls once per sample ([`MomentumMonitor::step`], no allocation).
#[derive(Debug, Clone)]
pub struct MomentumMonitor {
    observer: MomentumObserver,
    bank: AlarmBank,
    thresholds: Vec<f64>,
    x: Vec<f64>,
    out: Vec<ChannelOutput>,
    bound: Option<crate::momentum_bound::MomentumBound>,
}

impl MomentumMonitor {
    /// `thresholds`: torque thresholds [N·m] for joints 1…n then encoder thresholds [rad]
    /// (2n values, each > 0; see [`crate::thresholds`]); `persistence`: consecutive exceeding
    /// samples before an alarm (≥ 1).
    pub fn new(observer: MomentumObserver, thresholds: &[f64], persistence: usize) -> Result<Self> {
        let n = observer.dof();
        if thresholds.len() != 2 * n {
            return Err(invalid(
                "thresholds",
                format!("{} values for 2 × {n} channels", thresholds.len()),
            ));
        }
        let rules: Vec<RuleSpec> = thresholds
            .iter()
            .map(|&threshold| RuleSpec::Fixed { threshold })
            .collect();
        let bank = AlarmBank::new(&rules, persistence)?;
        // AlarmBank::new validated each threshold (finite, > 0).
        Ok(Self {
            observer,
            bank,
            thresholds: thresholds.to_vec(),
            x: vec![0.0; 2 * n],
            out: vec![ChannelOutput::default(); 2 * n],
            bound: None,
        })
    }

    /// With an adaptive part on the torque channels ([`crate::momentum_bound`]): at each sample
    /// |r_j| is reduced by the bound β_j(t) of what the stated model uncertainty explains before
    /// the threshold sees it (the channel's value becomes r_j − clamp(r_j, −β_j, β_j)). Errors:
    /// a bound for another number of joints.
    pub fn with_bound(mut self, bound: crate::momentum_bound::MomentumBound) -> Result<Self> {
        let n = self.observer.dof();
        if bound.beta().len() != n {
            return Err(invalid(
                "bound",
                format!("a bound of {} joints for {n}", bound.beta().len()),
            ));
        }
        self.bound = Some(bound);
        Ok(self)
    }

    /// The adaptive bound, if the monitor has one.
    pub fn bound(&self) -> Option<&crate::momentum_bound::MomentumBound> {
        self.bound.as_ref()
    }

    /// The observer (its residuals of the last sample).
    pub fn observer(&self) -> &MomentumObserver {
        &self.observer
    }
    /// The thresholds (torque channels then encoder channels).
    pub fn thresholds(&self) -> &[f64] {
        &self.thresholds
    }
    /// The channels' outputs of the last sample (torque channels then encoder channels).
    pub fn channel_outputs(&self) -> &[ChannelOutput] {
        &self.out
    }
    /// The first alarm over all channels.
    pub fn first_alarm(&self) -> Option<MomentumAlarm> {
        self.bank
            .first()
            .map(|(c, e)| self.alarm_of(c, e.time, e.first_exceeded))
    }

    fn alarm_of(&self, c: usize, time: f64, first_exceeded: f64) -> MomentumAlarm {
        let n = self.observer.dof();
        let (joint, channel) = if c < n {
            (c, MomentumChannel::Torque)
        } else {
            (c - n, MomentumChannel::Encoder)
        };
        MomentumAlarm {
            time,
            first_exceeded,
            joint,
            channel,
            ratio: self.x[c].abs() / self.thresholds[c],
        }
    }

    /// One sample (see [`MomentumObserver::step`]); returns the decision. Allocates nothing.
    pub fn step(&mut self, t: f64, q: &[f64], qd: &[f64], u: &[f64]) -> Result<MomentumDecision> {
        self.observer.step(t, q, qd, u)?;
        let n = self.observer.dof();
        self.x[..n].copy_from_slice(&self.observer.r);
        self.x[n..].copy_from_slice(&self.observer.e);
        if let Some(b) = &mut self.bound {
            let beta = b.step(t, q, qd);
            for (x, &bj) in self.x[..n].iter_mut().zip(beta) {
                *x -= x.clamp(-bj, bj);
            }
        }
        let alarm_up = self.bank.step(t, &self.x, 0.0, &mut self.out);
        let mut best: Option<MomentumAlarm> = None;
        let mut raised_count = 0;
        for c in 0..2 * n {
            if let Some(e) = self.out[c].raised {
                raised_count += 1;
                let a = self.alarm_of(c, e.time, e.first_exceeded);
                if best.is_none_or(|b| a.ratio > b.ratio) {
                    best = Some(a);
                }
            }
        }
        Ok(MomentumDecision {
            alarm_up,
            raised: best,
            raised_count,
        })
    }

    /// Forgets the past of the observer and the alarms.
    pub fn reset(&mut self) {
        self.observer.reset();
        self.bank.reset();
        self.out.fill(ChannelOutput::default());
        if let Some(b) = &mut self.bound {
            b.reset();
        }
    }
}
