//! The monitor: fault-torque observer → decision channels → alarms → isolation, one call per
//! sample.
//!
//! Two residual channels per joint j:
//! - the fault-torque estimate τ̂_f,j [N·m] ([`crate::fault_observer`]), the channel that sees
//!   actuator faults (a stuck amplifier, a gain loss);
//! - the innovation e_j = y_j − θ̂⁻_j [rad], the channel that sees encoder jumps at once.
//!
//! Each channel is divided by a per-joint *scale* (physical units) and fed to the decision rule
//! of the options (in normalised units; the default fixed threshold of 1 makes the scales the
//! thresholds). The default scales ([`Scales::from_model`]) bound what the observer gets wrong
//! on a fault-free arm whose model is right, whatever its motor figures:
//! - torque: the sum of the worst cases of every error term of τ̂_f (derived there, from the
//!   bounds of [`crate::bounds`]): the stick band (`friction_factor × N·Fs_j`), the encoder
//!   quantisation (`(S/2)·Σ_k M̄_jk·res_k`), the Gaussian noise, and a margin for the observer's
//!   own transient error during fast, saturated moves;
//! - innovation: `max(innovation_counts × resolution_j, gaussian_sigmas × σ)`, a few encoder
//!   counts (quantisation error is at most half a count) or a multiple of the Gaussian noise.
//!
//! Per-channel thresholds may then be calibrated on fault-free runs ([`crate::calibrate`]).
//! On the first alarm (any channel rising while none was up) the isolator starts its test
//! ([`crate::isolation`]); its verdict comes `window_s` later.

use crate::adaptive::{AdaptiveBound, ModelUncertainty};
use crate::alarm::{AlarmBank, AlarmEvent, ChannelOutput};
use crate::bounds::{ErrorGains, mass_matrix_bound};
use crate::campaign::NoiseOptions;
use crate::decision::RuleSpec;
use crate::error::{Result, invalid, non_negative, positive};
use crate::fault_observer::{FaultObserver, ObserverOptions, check};
use crate::isolation::{Diagnosis, IsolationOptions, Isolator};
use ftarm_dynamics::Model;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Default multiple of the Coulomb level N·Fs in the torque scale: 2, the exact worst case of
/// the friction the observer can get wrong (the true friction and the observer's smooth term
/// both lie in [−N·Fs, N·Fs]; see [`Scales::from_model`]).
pub const DEFAULT_FRICTION_FACTOR: f64 = 2.0;
/// Default multiple of the quantisation bound (S/2)·Σ_k M̄_jk·res_k in the torque scale.
pub const DEFAULT_QUANTISATION_FACTOR: f64 = 1.0;
/// Default relative margin of the torque scale for the observer's transient error (the
/// second-order terms [`Scales::from_model`] neglects).
pub const DEFAULT_TRANSIENT_MARGIN: f64 = 0.25;
/// Default encoder counts in the innovation scale.
pub const DEFAULT_INNOVATION_COUNTS: f64 = 4.0;
/// Default multiple of the Gaussian noise σ in the innovation scale.
pub const DEFAULT_GAUSSIAN_SIGMAS: f64 = 5.0;

/// How the default per-joint scales are derived from the model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScaleOptions {
    /// Multiple of N·Fs_j in the torque scale. Default [`DEFAULT_FRICTION_FACTOR`].
    pub friction_factor: f64,
    /// Multiple of the quantisation bound in the torque scale (quantised encoders only).
    /// Default [`DEFAULT_QUANTISATION_FACTOR`].
    pub quantisation_factor: f64,
    /// The torque scale is (1 + this) × the sum of the bounded terms. Default
    /// [`DEFAULT_TRANSIENT_MARGIN`].
    pub transient_margin: f64,
    /// Innovation scale ≥ this × encoder resolution. Default [`DEFAULT_INNOVATION_COUNTS`].
    pub innovation_counts: f64,
    /// Innovation scale ≥ this × Gaussian σ, and the torque scale holds this × the standard
    /// deviation the noise gives τ̂_f. Default [`DEFAULT_GAUSSIAN_SIGMAS`].
    pub gaussian_sigmas: f64,
}

impl Default for ScaleOptions {
    fn default() -> Self {
        Self {
            friction_factor: DEFAULT_FRICTION_FACTOR,
            quantisation_factor: DEFAULT_QUANTISATION_FACTOR,
            transient_margin: DEFAULT_TRANSIENT_MARGIN,
            innovation_counts: DEFAULT_INNOVATION_COUNTS,
            gaussian_sigmas: DEFAULT_GAUSSIAN_SIGMAS,
        }
    }
}

/// Per-joint normalisation of the two residual channels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scales {
    /// Torque channel scale per joint [N·m].
    pub torque: Vec<f64>,
    /// Innovation channel scale per joint [rad].
    pub innovation: Vec<f64>,
}

/// The terms of the default torque scale of each joint [N·m] ([`Scales::from_model`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TorqueBound {
    /// The stick band: `friction_factor × N·Fs_j`.
    pub friction: Vec<f64>,
    /// The encoder quantisation: `quantisation_factor × (S/2)·Σ_k M̄_jk·res_k`.
    pub quantisation: Vec<f64>,
    /// The Gaussian noise: `gaussian_sigmas × σ·‖h‖₂·√(Σ_k M̄_jk²)`.
    pub gaussian: Vec<f64>,
    /// The scale: `(1 + transient_margin)` × the sum of the three.
    pub total: Vec<f64>,
}

impl TorqueBound {
    /// The terms for `model` with `noise`, its observer `observer` sampled every `dt` [s].
    pub fn new(
        model: &Model,
        noise: &NoiseOptions,
        dt: f64,
        observer: &ObserverOptions,
        opts: &ScaleOptions,
    ) -> Result<Self> {
        non_negative("friction_factor", opts.friction_factor)?;
        non_negative("quantisation_factor", opts.quantisation_factor)?;
        non_negative("transient_margin", opts.transient_margin)?;
        non_negative("gaussian_sigmas", opts.gaussian_sigmas)?;
        let n = model.dof();
        let g = ErrorGains::new(observer.bandwidth, dt)?;
        let m = mass_matrix_bound(model)?;
        let res = model.encoder_resolution();
        let q = if noise.quantise {
            opts.quantisation_factor
        } else {
            0.0
        };
        let friction: Vec<f64> = (0..n)
            .map(|j| opts.friction_factor * g.unknown_input_l1 * model.coulomb_joint()[j])
            .collect();
        let quantisation: Vec<f64> = (0..n)
            .map(|j| q * 0.5 * g.noise_l1 * (0..n).map(|k| m[(j, k)] * res[k]).sum::<f64>())
            .collect();
        let gaussian: Vec<f64> = (0..n)
            .map(|j| {
                let rms = (0..n).map(|k| m[(j, k)].powi(2)).sum::<f64>().sqrt();
                opts.gaussian_sigmas * noise.gaussian_std_rad * g.noise_l2 * rms
            })
            .collect();
        let total = (0..n)
            .map(|j| (1.0 + opts.transient_margin) * (friction[j] + quantisation[j] + gaussian[j]))
            .collect();
        Ok(Self {
            friction,
            quantisation,
            gaussian,
            total,
        })
    }
}

impl Scales {
    /// The default scales of `model` measured with `noise`, for its observer `observer`
    /// sampled every `dt` [s]. The torque scale of joint j bounds |τ̂_f,j| on a fault-free arm
    /// whose model is right ([`TorqueBound`] gives the terms):
    ///
    /// 1. **The stick band.** τ̂_f estimates every torque the model leaves out; the only one on
    ///    a right model is Coulomb friction's: the true friction (sliding, or the sticking
    ///    torque of a joint at rest, Karnopp) and the observer's smooth N·Fs·tanh(θ̂̇/σ) both
    ///    lie in [−N·Fs, N·Fs], so their difference is at most 2·N·Fs (hence
    ///    [`DEFAULT_FRICTION_FACTOR`]), and d → d̂ has ℓ1 gain 1 ([`crate::bounds`]): no
    ///    overshoot adds to it. τ̂_f = M·d̂ with d = M⁻¹·τ carries it joint by joint as long as
    ///    M moves slowly against ω ([`crate::fault_observer`], "Structure").
    /// 2. **The quantisation.** An encoder error |n_k| ≤ res_k/2 reaches d̂_k with ℓ1 gain S
    ///    (2.5·10⁴ s⁻² at ω = 200 rad/s, T = 1 ms: [`crate::bounds::ErrorGains`]) and τ̂_f,j
    ///    through M: |τ̂_f,j| ≤ (S/2)·Σ_k |M_jk|·res_k ≤ (S/2)·Σ_k M̄_jk·res_k, with M̄ the bound
    ///    of M over every configuration ([`crate::bounds::mass_matrix_bound`]). On the UR5 with
    ///    joint-side Coulomb friction of 0.2 N·m this term is larger than the friction's:
    ///    the cause of the 14 false alarms a friction-only scale raised.
    /// 3. **The Gaussian noise** of σ: d̂_k gets the standard deviation σ·‖h‖₂ and τ̂_f,j at most
    ///    σ·‖h‖₂·√(Σ_k M̄_jk²) (independent encoders); `gaussian_sigmas` of it.
    /// 4. **The saturation** adds no term: the observer clamps the commanded voltage at the
    ///    amplifier's range as the amplifier does, so a saturated command is modelled exactly.
    /// 5. **The transient error** of fast moves: the observer holds M(θ̂ₖ) over its prediction
    ///    step, which reads as an acceleration error of about (T/3)·M⁻¹·Ṁ·θ̈, and its model
    ///    terms are evaluated at the estimate, off by the estimation error (C·δθ̇, the
    ///    friction's slope is inside term 1). Both are second order (a product of two motion
    ///    terms, with no static bound: the model has no speed limit), so they get the
    ///    relative `transient_margin` (default 25 %); `tests/it/default_scales.rs` measures the
    ///    fault-free peak of |τ̂_f| against the terms on four arms with their friction and gear
    ///    ratios varied over a decade.
    ///
    /// Errors: a non-finite or non-positive scale (a joint with neither friction nor
    /// quantisation nor noise: give the scales), negative options.
    pub fn from_model(
        model: &Model,
        noise: &NoiseOptions,
        dt: f64,
        observer: &ObserverOptions,
        opts: &ScaleOptions,
    ) -> Result<Self> {
        positive("innovation_counts", opts.innovation_counts)?;
        let n = model.dof();
        let torque = TorqueBound::new(model, noise, dt, observer, opts)?.total;
        if let Some(j) = torque.iter().position(|t| !t.is_finite() || *t <= 0.0) {
            return Err(invalid(
                "scales.torque",
                format!(
                    "joint {} has no Coulomb friction, quantisation or noise to scale the torque channel by; give the scales",
                    j + 1
                ),
            ));
        }
        let innovation = (0..n)
            .map(|j| {
                (opts.innovation_counts * model.encoder_resolution()[j])
                    .max(opts.gaussian_sigmas * noise.gaussian_std_rad)
            })
            .collect();
        Ok(Self { torque, innovation })
    }
}

/// Tunables of [`Monitor`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MonitorOptions {
    /// The fault-torque observer.
    #[serde(default)]
    pub observer: ObserverOptions,
    /// The decision rule, on normalised residuals (x / scale). Default fixed threshold 1.
    pub rule: RuleSpec,
    /// Per-channel thresholds overriding the rule's (2n values: torque channels of joints 1…n,
    /// then innovation channels), e.g. from calibration. Default none.
    #[serde(default)]
    pub channel_thresholds: Option<Vec<f64>>,
    /// Per-joint scales.
    pub scales: Scales,
    /// Consecutive exceeding samples before an alarm. Default 2.
    pub persistence: usize,
    /// The isolator.
    #[serde(default)]
    pub isolation: IsolationOptions,
    /// The stated model uncertainty of the adaptive torque threshold ([`crate::adaptive`]):
    /// each torque channel's threshold grows by the bound β_j(t) it gives. Default none (the
    /// fixed threshold alone).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adaptive: Option<ModelUncertainty>,
}

/// Default persistence [samples].
pub const DEFAULT_PERSISTENCE: usize = 2;

impl MonitorOptions {
    /// Defaults for `model` measured with `noise`, sampled at the default period (1 ms,
    /// [`ftarm_control::design::DEFAULT_PERIOD`]): [`Self::for_model_at`].
    pub fn for_model(model: &Model, noise: &NoiseOptions) -> Result<Self> {
        Self::for_model_at(model, noise, ftarm_control::design::DEFAULT_PERIOD)
    }

    /// Defaults for `model` measured with `noise` and sampled every `dt` [s]: default
    /// observer, fixed threshold 1 on the default scales ([`Scales::from_model`]), persistence
    /// [`DEFAULT_PERSISTENCE`], default isolation.
    pub fn for_model_at(model: &Model, noise: &NoiseOptions, dt: f64) -> Result<Self> {
        let observer = ObserverOptions::default();
        Ok(Self {
            observer,
            rule: RuleSpec::Fixed { threshold: 1.0 },
            channel_thresholds: None,
            scales: Scales::from_model(model, noise, dt, &observer, &ScaleOptions::default())?,
            persistence: DEFAULT_PERSISTENCE,
            isolation: IsolationOptions::default(),
            adaptive: None,
        })
    }

    /// The rule of every channel (torque channels of joints 1…n, then innovation channels).
    pub fn channel_rules(&self, n: usize) -> Result<Vec<RuleSpec>> {
        match &self.channel_thresholds {
            None => Ok(vec![self.rule.clone(); 2 * n]),
            Some(h) if h.len() == 2 * n => {
                for &v in h {
                    positive("channel_thresholds", v)?;
                }
                Ok(h.iter().map(|&v| self.rule.with_threshold(v)).collect())
            }
            Some(h) => Err(invalid(
                "channel_thresholds",
                format!("{} values for {} channels", h.len(), 2 * n),
            )),
        }
    }
}

/// What the monitor says at one sample (vectors of the arm's n joints).
#[derive(Debug, Clone, PartialEq)]
pub struct MonitorSample {
    /// Time [s].
    pub t: f64,
    /// Innovation y − θ̂⁻ [rad].
    pub innovation: DVector<f64>,
    /// Fault-torque estimate τ̂_f [N·m].
    pub tau_f: DVector<f64>,
    /// Position estimate θ̂ (corrected) [rad].
    pub q_hat: DVector<f64>,
    /// Torque channel alarms, per joint.
    pub torque_alarm: Vec<bool>,
    /// Innovation channel alarms, per joint.
    pub innovation_alarm: Vec<bool>,
    /// Torque thresholds in N·m at this sample (scale × the rule's threshold, plus the
    /// adaptive bound).
    pub torque_threshold: DVector<f64>,
    /// The adaptive bound β_j(t) on the model error's share of τ̂_f [N·m] ([`crate::adaptive`];
    /// zero without [`MonitorOptions::adaptive`]).
    pub torque_bound: DVector<f64>,
    /// Innovation thresholds in rad at this sample.
    pub innovation_threshold: DVector<f64>,
    /// Whether any alarm is up.
    pub alarm: bool,
    /// An alarm event raised at this sample: (channel, event); channel j < n is joint j's
    /// torque channel, n + j its innovation channel.
    pub raised: Option<(usize, AlarmEvent)>,
    /// A diagnosis completed at this sample.
    pub diagnosis: Option<Diagnosis>,
}

impl MonitorSample {
    /// A sample of `n` joints at t = 0 with nothing in it.
    pub fn zeros(n: usize) -> Self {
        Self {
            t: 0.0,
            innovation: DVector::zeros(n),
            tau_f: DVector::zeros(n),
            q_hat: DVector::zeros(n),
            torque_alarm: vec![false; n],
            innovation_alarm: vec![false; n],
            torque_threshold: DVector::zeros(n),
            torque_bound: DVector::zeros(n),
            innovation_threshold: DVector::zeros(n),
            alarm: false,
            raised: None,
            diagnosis: None,
        }
    }

    /// Number of joints n.
    pub fn dof(&self) -> usize {
        self.tau_f.len()
    }
}

/// Observer, decision channels, alarms and isolator; see the module docs. Sized at run time
/// on the model's joints.
#[derive(Debug, Clone)]
pub struct Monitor {
    n: usize,
    observer: FaultObserver,
    bank: AlarmBank,
    isolator: Isolator,
    adaptive: Option<AdaptiveBound>,
    torque_scale: DVector<f64>,
    innovation_scale: DVector<f64>,
    x: Vec<f64>,
    out: Vec<ChannelOutput>,
    was_alarm: bool,
    diagnoses: Vec<Diagnosis>,
    events: Vec<(usize, AlarmEvent)>,
    /// The sample [`Self::step`] returns.
    last: MonitorSample,
}

impl Monitor {
    /// A monitor of `model` sampled every `dt` [s]; `noise` is what the encoders add (it sets the
    /// isolator's weights).
    pub fn new(
        model: &Model,
        dt: f64,
        noise: &NoiseOptions,
        opts: &MonitorOptions,
    ) -> Result<Self> {
        let n = model.dof();
        let observer = FaultObserver::new(model, dt, opts.observer)?;
        check(&opts.scales.torque, n, "scales.torque")?;
        check(&opts.scales.innovation, n, "scales.innovation")?;
        let torque_scale = DVector::from_column_slice(&opts.scales.torque);
        let innovation_scale = DVector::from_column_slice(&opts.scales.innovation);
        for s in torque_scale.iter().chain(innovation_scale.iter()) {
            positive("scales", *s)?;
        }
        let noise_std: Vec<f64> = (0..n)
            .map(|j| {
                let q = if noise.quantise {
                    model.encoder_resolution()[j] / 12f64.sqrt()
                } else {
                    0.0
                };
                // A noise-free, unquantised encoder still has rounding: keep the weights finite.
                (q * q + noise.gaussian_std_rad.powi(2))
                    .sqrt()
                    .max(1e-3 * model.encoder_resolution()[j])
            })
            .collect();
        let isolator = Isolator::new(&observer.gains(), dt, &noise_std, opts.isolation)?;
        let bank = AlarmBank::new(&opts.channel_rules(n)?, opts.persistence)?;
        let adaptive = opts
            .adaptive
            .map(|u| AdaptiveBound::new(model, dt, &opts.observer, u))
            .transpose()?;
        Ok(Self {
            n,
            observer,
            bank,
            isolator,
            adaptive,
            torque_scale,
            innovation_scale,
            x: vec![0.0; 2 * n],
            out: vec![ChannelOutput::default(); 2 * n],
            was_alarm: false,
            diagnoses: Vec::new(),
            events: Vec::new(),
            last: MonitorSample::zeros(n),
        })
    }

    /// Number of joints n.
    pub fn dof(&self) -> usize {
        self.n
    }

    /// Starts a run from θ̂ = `q0` [rad], θ̂̇ = `qd0` [rad/s], forgetting alarms and diagnoses.
    pub fn reset(&mut self, q0: &[f64], qd0: &[f64]) -> Result<()> {
        self.observer.reset(q0, qd0)?;
        self.bank.reset();
        self.isolator.reset();
        if let Some(a) = &mut self.adaptive {
            a.reset();
        }
        self.was_alarm = false;
        self.diagnoses.clear();
        self.events.clear();
        Ok(())
    }

    /// One sample at time `t` [s]: measured positions `y` [rad], the voltages `v` [V] commanded
    /// for the coming period, and the schedule `s ≥ 0` for adaptive rules (0 otherwise).
    /// Returns the sample, kept in the monitor until the next step ([`Self::step_into`] writes
    /// it elsewhere). Allocates nothing, except on an alarm's rise (M⁻¹ for the isolator) and
    /// when an event or a diagnosis is recorded.
    pub fn step(&mut self, t: f64, y: &[f64], v: &[f64], s: f64) -> Result<&MonitorSample> {
        let mut out = std::mem::replace(&mut self.last, MonitorSample::zeros(0));
        let r = self.step_into(t, y, v, s, &mut out);
        self.last = out;
        r?;
        Ok(&self.last)
    }

    /// [`Self::step`] writing the sample into `out` (sized for n joints, e.g. by
    /// [`MonitorSample::zeros`]).
    pub fn step_into(
        &mut self,
        t: f64,
        y: &[f64],
        v: &[f64],
        s: f64,
        out: &mut MonitorSample,
    ) -> Result<()> {
        let n = self.n;
        if out.dof() != n {
            return Err(invalid(
                "sample",
                format!("sized for {} joints, the monitor has {n}", out.dof()),
            ));
        }
        let o = self.observer.step(y, v)?;
        let diagnosis = self.isolator.push(t, o.innovation.as_slice());
        if let Some(d) = diagnosis {
            self.diagnoses.push(d);
        }
        let beta = match &mut self.adaptive {
            Some(a) => Some(a.step(o, v)?),
            None => None,
        };
        for j in 0..n {
            // The adaptive bound is what the model error may explain: only the rest of |τ̂_f|
            // reaches the rule, so the threshold is h·scale + β.
            let t = o.tau_f[j];
            let t = beta.map_or(t, |b| t.signum() * (t.abs() - b[j]).max(0.0));
            self.x[j] = t / self.torque_scale[j];
            self.x[n + j] = o.innovation[j] / self.innovation_scale[j];
        }
        let alarm = self.bank.step(t, &self.x, s, &mut self.out);
        let mut raised = None;
        for (c, ch) in self.out.iter().enumerate() {
            if let Some(e) = ch.raised {
                raised.get_or_insert((c, e));
                self.events.push((c, e));
            }
        }
        if alarm && !self.was_alarm {
            // M is positive definite on any finite state; inverted only here, at the alarm's rise,
            // so the per-tick path carries no inverse. A singular M (non-finite estimate) falls
            // back to the identity pattern rather than panicking.
            let m_inv =
                o.m.clone()
                    .try_inverse()
                    .unwrap_or_else(|| DMatrix::identity(n, n));
            self.isolator.trigger(&m_inv);
        }
        self.was_alarm = alarm;
        out.t = t;
        out.innovation.copy_from(&o.innovation);
        out.tau_f.copy_from(&o.tau_f);
        out.q_hat.copy_from(&o.q);
        for j in 0..n {
            out.torque_alarm[j] = self.out[j].active;
            out.innovation_alarm[j] = self.out[n + j].active;
            out.torque_bound[j] = self.adaptive.as_ref().map_or(0.0, |a| a.bound()[j]);
            out.torque_threshold[j] =
                self.out[j].decision.threshold * self.torque_scale[j] + out.torque_bound[j];
            out.innovation_threshold[j] =
                self.out[n + j].decision.threshold * self.innovation_scale[j];
        }
        out.alarm = alarm;
        out.raised = raised;
        out.diagnosis = diagnosis;
        Ok(())
    }

    /// The sample of the last [`Self::step`].
    pub fn last(&self) -> &MonitorSample {
        &self.last
    }
    /// Every diagnosis so far.
    pub fn diagnoses(&self) -> &[Diagnosis] {
        &self.diagnoses
    }
    /// Every alarm event so far: (channel, event).
    pub fn events(&self) -> &[(usize, AlarmEvent)] {
        &self.events
    }
    /// The observer.
    pub fn observer(&self) -> &FaultObserver {
        &self.observer
    }
    /// The isolator.
    pub fn isolator(&self) -> &Isolator {
        &self.isolator
    }
}
