//! The detection scenario of any arm (§4.3.1; Fig. 7 is the paper's case): the closed-loop move
//! θ0 → θe, a fault at its onset, the monitor watching.
//!
//! [`detection_scenario`] runs it with the detection stage and returns a serialisable
//! [`DetectionReport`] and the time series ([`DetectionSeries`]: t, θ, θ̂, the paper's residual
//! r = y − θ̂ per joint, the fault-torque estimate and innovations with their thresholds, alarm
//! flags). Writing files and plots is the caller's business. The caller gives the start, the
//! target, the fault and the duration ([`DetectionOptions::new`]); the paper's case (from θ0 = 0
//! to its Cartesian target, the amplifier of joint 3 stuck at +5 V from t = 3 s, 3.5 s) is its
//! scenario file `fixtures/scenarios/detection.json`, not a default here.
//!
//! The report measures the paper's description of r (Fig. 7): large during the motion — the
//! linear model is wrong away from θe —, almost nil once the arm has settled, large after the
//! fault. It also measures what thresholding r itself would do (a fixed threshold raises false
//! alarms during the motion; a threshold that grows with the distance to θe does not) next to
//! the detection stage the project uses, the nonlinear fault-torque observer
//! ([`crate::fault_observer`]), whose residuals stay small during the motion.
//!
//! ```
//! use ftarm_control::{Arm, Target};
//! use ftarm_dynamics::{Fault, FaultKind};
//! use ftarm_fdi::{DetectionOptions, detection_scenario};
//! let arm = Arm::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/sirts.json"))
//!     .unwrap();
//! // Start at rest at θe; amplifier 3 stuck at +5 V from 0.1 s; 0.2 s.
//! let q_e = [60.0, -4.0, 45.0, -31.0, 0.0].map(f64::to_radians).to_vec();
//! let stuck = FaultKind::AmplifierStuck { joint: 2, voltage: 5.0 };
//! let opts = DetectionOptions::new(q_e.clone(), Target::Joints(q_e), Fault::new(stuck, 0.1), 0.2);
//! let r = detection_scenario(&arm, &opts).unwrap().report;
//! assert_eq!(r.false_alarms, 0);
//! assert_eq!(r.isolated_joint, Some(3));
//! ```

use crate::campaign::NoiseOptions;
use crate::decision::{AdaptiveThreshold, DecisionRule, FixedThreshold};
use crate::error::{Result, invalid, positive};
use crate::isolation::Diagnosis;
use crate::monitor::MonitorOptions;
use crate::monitored_loop::{LoopOptions, MonitoredLoop};
use crate::record::Component;
use ftarm_control::{Arm, DesignOptions, Implementation, OperatingPoint, Target, design};
use ftarm_dynamics::{Fault, FaultSet, SimOptions};
use serde::Serialize;

/// Window before the fault over which the settled value of r is averaged [s].
const SETTLED_WINDOW: f64 = 0.25;
/// The transient ends when |r − settled| falls below this fraction of its peak.
const TRANSIENT_FRACTION: f64 = 0.05;

/// Options of [`detection_scenario`]. [`DetectionOptions::new`] takes the caller's case (start,
/// target, fault, duration); the rest has arm-neutral defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct DetectionOptions {
    /// Initial joint angles θ0 [rad], one per joint.
    pub q0: Vec<f64>,
    /// The operating point's target.
    pub target: Target,
    /// The fault.
    pub fault: Fault,
    /// Simulated duration [s].
    pub duration: f64,
    /// Digital (1 ms) or continuous. Default digital.
    pub implementation: Implementation,
    /// The simulated arm's options (its `quantize_encoders` is overridden by `noise.quantise`).
    pub sim: SimOptions,
    /// Encoder quantisation (default on) and Gaussian noise (default off).
    pub noise: NoiseOptions,
    /// Seed of the Gaussian noise.
    pub noise_seed: u64,
    /// Controller and linear-observer design; `None` (default):
    /// [`crate::campaign_sim::default_design_options`] for the arm at its operating point, at
    /// `period`.
    pub design: Option<DesignOptions>,
    /// Sampling period of the default design (when `design` is `None`) [s]. Default 1 ms.
    pub period: f64,
    /// The detection stage; `None` (default): [`MonitorOptions::for_model_at`] at the
    /// design's period.
    pub monitor: Option<MonitorOptions>,
    /// Thresholds for the decision on the paper's residual r (comparison only).
    pub paper_rule: PaperRule,
    /// Record every k-th tick in the series. Default 1.
    pub record_every: usize,
}

impl DetectionOptions {
    /// The move from `q0` [rad] to `target` with `fault`, for `duration` [s]: digital at the
    /// default period, quantised encoders, the default design and detection stage for the arm,
    /// the default [`PaperRule`], every tick recorded.
    pub fn new(q0: Vec<f64>, target: Target, fault: Fault, duration: f64) -> Self {
        Self {
            q0,
            target,
            fault,
            duration,
            implementation: Implementation::Discrete,
            sim: SimOptions::default(),
            noise: NoiseOptions::default(),
            noise_seed: 0,
            design: None,
            period: ftarm_control::design::DEFAULT_PERIOD,
            monitor: None,
            paper_rule: PaperRule::default(),
            record_every: 1,
        }
    }
}

/// Thresholds on the paper's residual |r_j|, for comparison with the detection stage.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PaperRule {
    /// Fixed threshold, in encoder counts of each joint. Default 4 (as the innovation channel).
    pub counts: f64,
    /// Growth of the adaptive threshold with the distance ‖θ̂ − θe‖: h·(1 + a·d) [1/rad].
    /// Default 2000 /rad.
    pub schedule_gain: f64,
}

impl Default for PaperRule {
    fn default() -> Self {
        Self {
            counts: 4.0,
            schedule_gain: 2000.0,
        }
    }
}

/// The recorded time series (radians inside).
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct DetectionSeries {
    /// Times [s].
    pub t: Vec<f64>,
    /// True angles θ [rad].
    pub theta: Vec<Vec<f64>>,
    /// Measured angles y [rad].
    pub y: Vec<Vec<f64>>,
    /// The control observer's estimate θ̂ [rad].
    pub theta_hat: Vec<Vec<f64>>,
    /// The paper's residual r = y − θ̂[k|k−1] [rad].
    pub residual: Vec<Vec<f64>>,
    /// Fault-torque estimate τ̂_f [N·m].
    pub tau_f: Vec<Vec<f64>>,
    /// Torque thresholds [N·m].
    pub tau_threshold: Vec<Vec<f64>>,
    /// The true actuator fault torque (what τ̂_f estimates; the monitor never sees it) [N·m].
    pub tau_f_true: Vec<Vec<f64>>,
    /// Innovation of the fault-torque observer [rad].
    pub innovation: Vec<Vec<f64>>,
    /// Innovation thresholds [rad].
    pub innovation_threshold: Vec<Vec<f64>>,
    /// Per-joint alarm flag (torque or innovation channel up).
    pub alarm: Vec<Vec<bool>>,
    /// Commanded voltages [V].
    pub v_command: Vec<Vec<f64>>,
    /// Applied voltages [V].
    pub v_applied: Vec<Vec<f64>>,
}

impl DetectionSeries {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// What thresholding the paper's residual r would do.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PaperResidualSummary {
    /// Largest |r_j| before the fault, per joint [rad].
    pub peak_before_fault_rad: Vec<f64>,
    /// The value r settles to before the fault: its mean over the last 0.25 s before the fault,
    /// per joint [rad]. Not zero: the arm settles where Coulomb friction holds it, a little off
    /// θe, and the linear model has no friction to explain the holding torque.
    pub settled_rad: Vec<f64>,
    /// End of the motion transient: the last time before the fault at which
    /// max_j |r_j − settled_j| exceeds 5 % of its pre-fault peak [s] (the paper: "about
    /// 0.75 s").
    pub transient_end_s: f64,
    /// Largest |r_j − settled_j| between the end of the transient and the fault, per joint
    /// [rad] ("almost nil").
    pub max_settled_deviation_rad: Vec<f64>,
    /// Largest |r_j| after the fault, per joint [rad] ("significant").
    pub max_after_fault_rad: Vec<f64>,
    /// Fixed thresholds used, per joint [rad].
    pub fixed_threshold_rad: Vec<f64>,
    /// Alarm events before the fault with the fixed threshold (all during the motion).
    pub fixed_false_alarms: usize,
    /// First alarm at or after the fault with the fixed threshold [s].
    pub fixed_detection_s: Option<f64>,
    /// Alarm events before the fault with the threshold h·(1 + a·‖θ̂ − θe‖).
    pub adaptive_false_alarms: usize,
    /// First alarm at or after the fault with the adaptive threshold [s].
    pub adaptive_detection_s: Option<f64>,
}

/// The scenario's summary: the paper's figures and the detection stage's.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DetectionReport {
    /// The injected fault, as text.
    pub fault: String,
    /// Fault onset [s].
    pub fault_time: f64,
    /// First alarm at or after the onset [s].
    pub detection_time: Option<f64>,
    /// `detection_time − fault_time` [s].
    pub detection_delay: Option<f64>,
    /// The channel that raised it: `torque j` or `innovation j` (joints from 1).
    pub detecting_channel: Option<String>,
    /// The isolated joint (from 1).
    pub isolated_joint: Option<usize>,
    /// Actuator or sensor.
    pub isolated_component: Option<Component>,
    /// The full diagnosis of the detection alarm.
    pub diagnosis: Option<Diagnosis>,
    /// `diagnosis.time − fault_time` [s].
    pub isolation_delay: Option<f64>,
    /// Alarm events before the onset (false alarms).
    pub false_alarms: usize,
    /// First time the faulty joint leaves its limits, if it does [s] (the paper's joint 3 passes
    /// +105°).
    pub joint_limit_exceeded_s: Option<f64>,
    /// `discrete` or `continuous`.
    pub implementation: &'static str,
    /// Tick period of the loop and monitor [s].
    pub dt: f64,
    /// Whether the encoders were quantised.
    pub quantised: bool,
    /// Gaussian noise on the encoders [rad].
    pub gaussian_std_rad: f64,
    /// The detection stage's settings.
    pub monitor: MonitorOptions,
    /// The operating point θe [rad].
    pub q_e: Vec<f64>,
    /// Where the controller's integral action came from (`default`: on derived poles, the
    /// control crate's `IntegralChoice::Auto`); `None` without integral action.
    pub integral_source: Option<ftarm_control::IntegralSource>,
    /// The paper's residual.
    pub paper_residual: PaperResidualSummary,
}

/// A run of the scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct DetectionRun {
    /// The summary.
    pub report: DetectionReport,
    /// The time series.
    pub series: DetectionSeries,
}

/// Runs the detection scenario on `arm` (any number of joints, any axes; see the module
/// docs).
pub fn detection_scenario(arm: &Arm, opts: &DetectionOptions) -> Result<DetectionRun> {
    let n = arm.dof();
    let mut su = Setup::new(arm, opts)?;
    let dt = su.ml.dt();
    let ticks = (opts.duration / dt).round() as u64;
    let fault_time = opts.fault.onset;
    let mut paper = PaperThresholds::new(&su.model, opts, su.monitor.persistence)?;
    let mut series = DetectionSeries::default();
    let Tally {
        peak,
        max_after,
        r_hist,
        rs,
        detection,
        false_alarms,
        limit_exceeded,
    } = run_ticks(&mut su, opts, &mut paper, &mut series, ticks)?;
    let (settled, transient_end, settled_dev) = settled_residual(&r_hist, &rs, fault_time, n);
    let diagnosis = detection.and_then(|(td, _)| {
        su.ml
            .monitor()
            .diagnoses()
            .iter()
            .find(|d| d.alarm_time >= td - 1e-12)
            .copied()
    });
    let channel = |c: usize| {
        if c < n {
            format!("torque {}", c + 1)
        } else {
            format!("innovation {}", c - n + 1)
        }
    };
    let (monitor, op, integral_source) = (su.monitor, su.op, su.integral_source);
    let report = DetectionReport {
        fault: opts.fault.kind.to_string(),
        fault_time,
        detection_time: detection.map(|d| d.0),
        detection_delay: detection.map(|d| d.0 - fault_time),
        detecting_channel: detection.map(|d| channel(d.1)),
        isolated_joint: diagnosis.map(|d| d.location.joint + 1),
        isolated_component: diagnosis.map(|d| d.location.component),
        isolation_delay: diagnosis.map(|d| d.time - fault_time),
        diagnosis,
        false_alarms,
        joint_limit_exceeded_s: limit_exceeded,
        implementation: match opts.implementation {
            Implementation::Discrete => "discrete",
            Implementation::Continuous { .. } => "continuous",
        },
        dt,
        quantised: opts.noise.quantise,
        gaussian_std_rad: opts.noise.gaussian_std_rad,
        monitor,
        q_e: op.q_e.as_slice().to_vec(),
        integral_source,
        paper_residual: PaperResidualSummary {
            peak_before_fault_rad: peak,
            settled_rad: settled,
            transient_end_s: transient_end,
            max_settled_deviation_rad: settled_dev,
            max_after_fault_rad: max_after,
            fixed_threshold_rad: paper.fixed_h,
            fixed_false_alarms: paper.fixed_false,
            fixed_detection_s: paper.fixed_det,
            adaptive_false_alarms: paper.adaptive_false,
            adaptive_detection_s: paper.adaptive_det,
        },
    };
    Ok(DetectionRun { report, series })
}

/// What the ticks leave for the report: the paper's residual's peak before and largest value
/// after the fault per joint, its history before the fault (time and max over joints, and the
/// vectors), the monitor's first detection after the fault (time, channel), its false alarms
/// before, and when the faulty joint first left its limits.
struct Tally {
    peak: Vec<f64>,
    max_after: Vec<f64>,
    r_hist: Vec<(f64, f64)>,
    rs: Vec<Vec<f64>>,
    detection: Option<(f64, usize)>,
    false_alarms: usize,
    limit_exceeded: Option<f64>,
}

/// Runs the scenario's `ticks`, recording every `opts.record_every`-th into `series`.
fn run_ticks(
    su: &mut Setup,
    opts: &DetectionOptions,
    paper: &mut PaperThresholds,
    series: &mut DetectionSeries,
    ticks: u64,
) -> Result<Tally> {
    let n = su.model.dof();
    let fault_time = opts.fault.onset;
    let fault_joint = opts.fault.kind.joint();
    let mut peak = vec![0.0f64; n];
    let mut r_hist: Vec<(f64, f64)> = Vec::with_capacity(ticks as usize); // (t, max_j |r_j|)
    let mut rs: Vec<Vec<f64>> = Vec::with_capacity(ticks as usize);
    let mut max_after = vec![0.0f64; n];
    let mut detection: Option<(f64, usize)> = None;
    let mut false_alarms = 0usize;
    let mut limit_exceeded = None;
    for _ in 0..ticks {
        let tk = su.ml.tick()?;
        let t = tk.t;
        let m = &tk.monitor;
        let before = t < fault_time;
        if before && m.raised.is_some() {
            false_alarms += 1;
        }
        // An alarm raised at or after the fault time: one still up from a false alarm before
        // it does not count as detecting the fault.
        if !before
            && detection.is_none()
            && let Some((c, _)) = m.raised
        {
            detection = Some((t, c));
        }
        let qf = tk.q[fault_joint];
        if limit_exceeded.is_none() && (qf > su.limits.max || qf < su.limits.min) {
            limit_exceeded = Some(t);
        }
        // The paper's residual.
        let r: Vec<f64> = tk.residual.iter().copied().collect();
        paper.step(t, &r, tk.distance, before)?;
        for j in 0..n {
            if before {
                peak[j] = peak[j].max(r[j].abs());
            } else {
                max_after[j] = max_after[j].max(r[j].abs());
            }
        }
        if tk.k % opts.record_every as u64 == 0 {
            record(series, tk, &r, n);
        }
        if before {
            r_hist.push((t, r.iter().fold(0.0f64, |a, v| a.max(v.abs()))));
            rs.push(r);
        }
    }
    Ok(Tally {
        peak,
        max_after,
        r_hist,
        rs,
        detection,
        false_alarms,
        limit_exceeded,
    })
}

/// What the scenario runs: the model, the operating point, the monitor's options, the
/// monitored loop, where the integral action came from, and the faulty joint's limits.
struct Setup {
    model: std::sync::Arc<ftarm_dynamics::Model>,
    op: OperatingPoint,
    monitor: MonitorOptions,
    ml: MonitoredLoop,
    integral_source: Option<ftarm_control::IntegralSource>,
    limits: ftarm_kinematics::Limits,
}

impl Setup {
    fn new(arm: &Arm, opts: &DetectionOptions) -> Result<Self> {
        let n = arm.dof();
        positive("duration", opts.duration)?;
        if opts.record_every == 0 {
            return Err(invalid("record_every", "must be at least 1"));
        }
        let model = arm.model().clone();
        let q0 = opts.q0.clone();
        if q0.len() != n {
            return Err(invalid(
                "q0",
                format!("{} angles for a {n}-joint arm", q0.len()),
            ));
        }
        let op: OperatingPoint = opts.target.operating_point(arm, &q0)?;
        let design_opts = match &opts.design {
            Some(d) => d.clone(),
            None => {
                crate::campaign_sim::default_design_options(arm, op.q_e.as_slice(), opts.period)?
            }
        };
        let d = design(arm, &op, &design_opts)?;
        let integral_source = d.integral_source;
        let monitor = match &opts.monitor {
            Some(m) => m.clone(),
            None => MonitorOptions::for_model_at(&model, &opts.noise, design_opts.dt)?,
        };
        let loop_opts = LoopOptions {
            implementation: opts.implementation,
            sim: opts.sim,
            faults: FaultSet::new().with(opts.fault),
            noise: opts.noise,
            noise_seed: opts.noise_seed,
        };
        let ml = MonitoredLoop::new(d, model.clone(), &q0, &loop_opts, &monitor)?;
        let fault_joint = opts.fault.kind.joint();
        let limits = arm
            .robot()
            .chain()
            .joints()
            .get(fault_joint)
            .map(|j| j.limits)
            .ok_or_else(|| {
                invalid(
                    "fault",
                    format!("joint {} of a {n}-joint arm", fault_joint + 1),
                )
            })?;
        Ok(Setup {
            model,
            op,
            monitor,
            ml,
            integral_source,
            limits,
        })
    }
}

/// The paper's residual under a fixed and an adaptive threshold (per joint, persistence as
/// the monitor's), with the false alarms before the fault and the first detection after it.
struct PaperThresholds {
    fixed_h: Vec<f64>,
    fixed: Vec<FixedThreshold>,
    adaptive: Vec<AdaptiveThreshold>,
    fixed_alarm: crate::alarm::PersistentAlarm,
    adaptive_alarm: crate::alarm::PersistentAlarm,
    fixed_false: usize,
    fixed_det: Option<f64>,
    adaptive_false: usize,
    adaptive_det: Option<f64>,
}

impl PaperThresholds {
    fn new(
        model: &ftarm_dynamics::Model,
        opts: &DetectionOptions,
        persistence: usize,
    ) -> Result<Self> {
        let n = model.dof();
        let res = model.encoder_resolution();
        let fixed_h: Vec<f64> = (0..n).map(|j| opts.paper_rule.counts * res[j]).collect();
        let fixed: Vec<FixedThreshold> = fixed_h
            .iter()
            .map(|&h| FixedThreshold::new(h))
            .collect::<Result<_>>()?;
        let adaptive: Vec<AdaptiveThreshold> = fixed_h
            .iter()
            .map(|&h| AdaptiveThreshold::new(h, opts.paper_rule.schedule_gain, 0.0, 1))
            .collect::<Result<_>>()?;
        Ok(PaperThresholds {
            fixed_h,
            fixed,
            adaptive,
            fixed_alarm: crate::alarm::PersistentAlarm::new(persistence)?,
            adaptive_alarm: crate::alarm::PersistentAlarm::new(persistence)?,
            fixed_false: 0,
            fixed_det: None,
            adaptive_false: 0,
            adaptive_det: None,
        })
    }

    /// One sample of the residual `r` at `t`, with the distance to the operating point (the
    /// adaptive threshold's schedule); `before` the fault or not.
    fn step(&mut self, t: f64, r: &[f64], distance: f64, before: bool) -> Result<()> {
        let (mut fx, mut ad) = (false, false);
        for (j, &rj) in r.iter().enumerate() {
            fx |= self.fixed[j].step(rj, 0.0).exceeded;
            ad |= self.adaptive[j].step(rj, distance).exceeded;
        }
        if self.fixed_alarm.update(t, fx).is_some() && before {
            self.fixed_false += 1;
        }
        if self.adaptive_alarm.update(t, ad).is_some() && before {
            self.adaptive_false += 1;
        }
        if !before && self.fixed_det.is_none() && self.fixed_alarm.active() {
            self.fixed_det = Some(t);
        }
        if !before && self.adaptive_det.is_none() && self.adaptive_alarm.active() {
            self.adaptive_det = Some(t);
        }
        Ok(())
    }
}

/// One recorded sample of the series.
fn record(series: &mut DetectionSeries, tk: &crate::monitored_loop::LoopTick, r: &[f64], n: usize) {
    let m = &tk.monitor;
    let a = |v: &nalgebra::DVector<f64>| -> Vec<f64> { v.iter().copied().collect() };
    series.t.push(tk.t);
    series.theta.push(a(&tk.q));
    series.y.push(a(&tk.y));
    series.theta_hat.push(a(&tk.theta_hat));
    series.residual.push(r.to_vec());
    series.tau_f.push(a(&m.tau_f));
    series.tau_threshold.push(a(&m.torque_threshold));
    series.tau_f_true.push(a(&tk.fault_torque));
    series.innovation.push(a(&m.innovation));
    series.innovation_threshold.push(a(&m.innovation_threshold));
    series.alarm.push(
        (0..n)
            .map(|j| m.torque_alarm[j] || m.innovation_alarm[j])
            .collect(),
    );
    series.v_command.push(a(&tk.v_command));
    series.v_applied.push(a(&tk.v_applied));
}

/// The paper's residual before the fault: its settled value (the mean over the last
/// [`SETTLED_WINDOW`]), the end of the start-up transient (the last sample deviating from it
/// by more than [`TRANSIENT_FRACTION`] of the peak deviation), and each joint's largest
/// deviation after that.
fn settled_residual(
    r_hist: &[(f64, f64)],
    rs: &[Vec<f64>],
    fault_time: f64,
    n: usize,
) -> (Vec<f64>, f64, Vec<f64>) {
    let mut settled = vec![0.0f64; n];
    let last: Vec<&Vec<f64>> = r_hist
        .iter()
        .zip(rs)
        .filter(|((t, _), _)| *t >= fault_time - SETTLED_WINDOW)
        .map(|(_, r)| r)
        .collect();
    for r in &last {
        for j in 0..n {
            settled[j] += r[j] / last.len() as f64;
        }
    }
    let dev = |r: &Vec<f64>| (0..n).fold(0.0f64, |a, j| a.max((r[j] - settled[j]).abs()));
    let peak_dev = rs.iter().map(dev).fold(0.0f64, f64::max);
    let transient_end = r_hist
        .iter()
        .zip(rs)
        .rev()
        .find(|(_, r)| dev(r) > TRANSIENT_FRACTION * peak_dev)
        .map_or(0.0, |((t, _), _)| *t);
    let mut settled_dev = vec![0.0f64; n];
    for ((t, _), r) in r_hist.iter().zip(rs) {
        if *t > transient_end {
            for j in 0..n {
                settled_dev[j] = settled_dev[j].max((r[j] - settled[j]).abs());
            }
        }
    }
    (settled, transient_end, settled_dev)
}
