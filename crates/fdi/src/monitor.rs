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
//! thresholds). The default scales come from what the observer's model leaves out:
//! - torque: `friction_factor × N·Fs_j`. The observer's smooth Coulomb term cannot know the
//!   sticking torque of a joint at rest, anywhere in [−N·Fs, N·Fs]; so τ̂_f carries up to N·Fs of
//!   model error without any fault;
//! - innovation: `max(innovation_counts × resolution_j, gaussian_sigmas × σ)`, a few encoder
//!   counts (quantisation error is at most half a count) or a multiple of the Gaussian noise.
//!
//! Per-channel thresholds may then be calibrated on fault-free runs ([`crate::calibrate`]).
//! On the first alarm (any channel rising while none was up) the isolator starts its test
//! ([`crate::isolation`]); its verdict comes `window_s` later.

use crate::alarm::{AlarmBank, AlarmEvent, ChannelOutput};
use crate::campaign::NoiseOptions;
use crate::decision::RuleSpec;
use crate::error::{Result, invalid, non_negative, positive};
use crate::fault_observer::{FaultObserver, ObserverOptions, check};
use crate::isolation::{Diagnosis, IsolationOptions, Isolator};
use ftarm_dynamics::Model;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Default multiple of the Coulomb level N·Fs in the torque scale.
pub const DEFAULT_FRICTION_FACTOR: f64 = 2.0;
/// Default encoder counts in the innovation scale.
pub const DEFAULT_INNOVATION_COUNTS: f64 = 4.0;
/// Default multiple of the Gaussian noise σ in the innovation scale.
pub const DEFAULT_GAUSSIAN_SIGMAS: f64 = 5.0;

/// How the default per-joint scales are derived from the model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScaleOptions {
    /// Torque scale = this × N·Fs_j. Default [`DEFAULT_FRICTION_FACTOR`].
    pub friction_factor: f64,
    /// Innovation scale ≥ this × encoder resolution. Default [`DEFAULT_INNOVATION_COUNTS`].
    pub innovation_counts: f64,
    /// Innovation scale ≥ this × Gaussian σ. Default [`DEFAULT_GAUSSIAN_SIGMAS`].
    pub gaussian_sigmas: f64,
}

impl Default for ScaleOptions {
    fn default() -> Self {
        Self {
            friction_factor: DEFAULT_FRICTION_FACTOR,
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

impl Scales {
    /// The default scales of `model` measured with `noise` (see the module docs).
    pub fn from_model(model: &Model, noise: &NoiseOptions, opts: &ScaleOptions) -> Result<Self> {
        positive("friction_factor", opts.friction_factor)?;
        positive("innovation_counts", opts.innovation_counts)?;
        non_negative("gaussian_sigmas", opts.gaussian_sigmas)?;
        let n = model.dof();
        let torque = (0..n)
            .map(|j| opts.friction_factor * model.coulomb_joint()[j])
            .collect::<Vec<_>>();
        if let Some(j) = torque.iter().position(|t| t.is_nan() || *t <= 0.0) {
            return Err(invalid(
                "scales.torque",
                format!(
                    "joint {} has no Coulomb friction to scale the torque channel by; give the scales",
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
}

/// Default persistence [samples].
pub const DEFAULT_PERSISTENCE: usize = 2;

impl MonitorOptions {
    /// Defaults for `model` measured with `noise`: default observer, fixed threshold 1 on the
    /// default scales, persistence [`DEFAULT_PERSISTENCE`], default isolation.
    pub fn for_model(model: &Model, noise: &NoiseOptions) -> Result<Self> {
        Ok(Self {
            observer: ObserverOptions::default(),
            rule: RuleSpec::Fixed { threshold: 1.0 },
            channel_thresholds: None,
            scales: Scales::from_model(model, noise, &ScaleOptions::default())?,
            persistence: DEFAULT_PERSISTENCE,
            isolation: IsolationOptions::default(),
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
    /// Torque thresholds in N·m at this sample (scale × the rule's threshold).
    pub torque_threshold: DVector<f64>,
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
        Ok(Self {
            n,
            observer,
            bank,
            isolator,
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
        for j in 0..n {
            self.x[j] = o.tau_f[j] / self.torque_scale[j];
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
            out.torque_threshold[j] = self.out[j].decision.threshold * self.torque_scale[j];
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
