//! The trade-off between detection and false alarms when the model is wrong: the uncertainty
//! level against the threshold, for the fixed and the adaptive threshold, on the same runs.
//!
//! For each uncertainty level r (the relative half-range of every link and drive figure,
//! [`UncertaintySpec::uniform`]; r = 0 is the perfect model) two sets of runs are simulated
//! with the campaign's own machinery ([`CampaignSetup::trace`]):
//! - **faulty runs**: the campaign's faults, onsets, start offsets and noise (its spec, without
//!   its fault-free slots), each run's true arm drawn at level r;
//! - **fault-free task runs**: as long as a real task (`task_duration_s`), moving between
//!   waypoints and holding ([`crate::task`]), their true arms drawn at level r, for the stated
//!   number of fault-free hours.
//!
//! The seeds are the same at every level, and a draw's directions do not depend on r (common
//! random numbers): a curve differs from the next by the level alone.
//!
//! Each run feeds one monitor (the default scales, no calibration) and is scored at every
//! threshold multiplier m at once: a channel alarms when its statistic exceeds m for the
//! monitor's persistence (p consecutive samples), and clears at the first sample that does
//! not, the rule of [`crate::alarm`]. The statistic of a torque channel is |τ̂_f,j| / H_j for the
//! **fixed** threshold and max(|τ̂_f,j| − β_j, 0) / H_j for the **adaptive** one, β the bound of
//! the stated uncertainty ([`crate::adaptive`], [`ModelUncertainty::from_spec`] of the level's
//! block); an innovation channel's is |ν_j| / Hν_j for both. H is the channel's default
//! threshold in physical units ([`CampaignSetup::threshold`]), so m = 1 is the monitor as
//! shipped. Exceeding m for p samples is the running minimum of the last p statistics
//! exceeding m, so one pass serves every m.
//!
//! Scored as the campaign statistics ([`crate::stats`]): a fault is detected when an alarm
//! rises within the deadline after its onset; effective when its true effect exceeds its
//! channel's default threshold H (the same faults at every m); false alarms are the alarm
//! rises of the fault-free task runs, per fault-free hour, with the one-sided 95 % Poisson
//! bound.

use crate::adaptive::ModelUncertainty;
use crate::campaign::CampaignSpec;
use crate::campaign_sim::CampaignSetup;
use crate::error::{Result, invalid, non_negative, positive};
use crate::record::InjectedFault;
use crate::stats::{poisson_upper95, quantile};
use crate::task::TaskSpec;
use crate::uncertainty::UncertaintySpec;
use crate::{LoopTick, MonitorOptions};
use ftarm_control::Arm;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Salt of the fault-free task runs' seed, apart from the faulty runs'.
const TASK_SEED_SALT: u64 = 0x7a5c_0000_0000_0023;

/// Most runs a sweep may ask for (a resource budget checked before anything runs).
pub const MAX_SWEEP_RUNS: usize = 10_000_000;

/// What to sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Uncertainty levels r, each in [0, 1) (0: the perfect model).
    pub levels: Vec<f64>,
    /// Threshold multipliers m > 0 (1: the default thresholds).
    pub multipliers: Vec<f64>,
    /// Faulty runs per level (the campaign's faults, in its order).
    pub faulty_runs: usize,
    /// Fault-free task hours per level (one value > 0 per level).
    pub fault_free_hours: Vec<f64>,
    /// Duration of one fault-free task run [s].
    pub task_duration_s: f64,
    /// The task of the fault-free runs.
    pub task: TaskSpec,
}

impl SweepSpec {
    /// Refuses a level outside [0, 1), a multiplier that is not a positive number, hours that
    /// do not match the levels, a bad task, and more runs than [`MAX_SWEEP_RUNS`].
    pub fn validate(&self) -> Result<()> {
        if self.levels.is_empty() {
            return Err(invalid("levels", "is empty"));
        }
        for &r in &self.levels {
            non_negative("levels", r)?;
            if r >= 1.0 {
                return Err(invalid("levels", format!("{r} is not below 1")));
            }
        }
        if self.multipliers.is_empty() {
            return Err(invalid("multipliers", "is empty"));
        }
        for &m in &self.multipliers {
            positive("multipliers", m)?;
        }
        if self.fault_free_hours.len() != self.levels.len() {
            return Err(invalid(
                "fault_free_hours",
                format!(
                    "{} values for {} levels",
                    self.fault_free_hours.len(),
                    self.levels.len()
                ),
            ));
        }
        if self.faulty_runs == 0 {
            return Err(invalid("faulty_runs", "must be at least 1"));
        }
        for &h in &self.fault_free_hours {
            positive("fault_free_hours", h)?;
        }
        positive("task_duration_s", self.task_duration_s)?;
        self.task.validate()?;
        let runs: f64 = self
            .fault_free_hours
            .iter()
            .map(|h| (h * 3600.0 / self.task_duration_s).ceil() + self.faulty_runs as f64)
            .sum();
        if runs > MAX_SWEEP_RUNS as f64 {
            return Err(invalid(
                "fault_free_hours",
                format!("{runs} runs in all, more than {MAX_SWEEP_RUNS}"),
            ));
        }
        Ok(())
    }

    /// Fault-free task runs at level `i`.
    pub fn fault_free_runs(&self, i: usize) -> usize {
        (self.fault_free_hours[i] * 3600.0 / self.task_duration_s).ceil() as usize
    }
}

/// One point of a curve: the monitor at one threshold multiplier.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepPoint {
    /// Threshold multiplier m.
    pub multiplier: f64,
    /// Effective faults detected within the deadline.
    pub detected_effective: usize,
    /// Effective faults.
    pub effective: usize,
    /// Faults detected within the deadline, effective or not.
    pub detected: usize,
    /// Faulty runs.
    pub faulty: usize,
    /// Median delay of the detected effective faults [s].
    pub delay_median_s: Option<f64>,
    /// 95th percentile of the same [s].
    pub delay_p95_s: Option<f64>,
    /// False alarms in the fault-free task runs.
    pub false_alarms: usize,
    /// False alarms per fault-free hour.
    pub false_alarms_per_hour: f64,
    /// One-sided 95 % upper bound of the same [1/h].
    pub false_alarms_upper95_per_hour: f64,
}

impl SweepPoint {
    /// The detection rate of the effective faults (1 without any).
    pub fn detection_rate(&self) -> f64 {
        if self.effective == 0 {
            1.0
        } else {
            self.detected_effective as f64 / self.effective as f64
        }
    }
}

/// One uncertainty level of one arm: both curves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LevelSweep {
    /// Uncertainty level r.
    pub level: f64,
    /// Faulty runs.
    pub faulty_runs: usize,
    /// Fault-free task runs.
    pub fault_free_runs: usize,
    /// Their fault-free hours.
    pub fault_free_hours: f64,
    /// The adaptive threshold's stated uncertainty (none at r = 0).
    pub stated: Option<ModelUncertainty>,
    /// The fixed threshold, one point per multiplier.
    pub fixed: Vec<SweepPoint>,
    /// The adaptive threshold, one point per multiplier.
    pub adaptive: Vec<SweepPoint>,
}

impl LevelSweep {
    /// The point of `curve` with the most effective faults detected among those whose false
    /// alarms' 95 % upper bound is at most `fa_per_hour` (ties: the smaller multiplier).
    pub fn best_within(curve: &[SweepPoint], fa_per_hour: f64) -> Option<&SweepPoint> {
        curve
            .iter()
            .filter(|p| p.false_alarms_upper95_per_hour <= fa_per_hour)
            .max_by(|a, b| {
                a.detected_effective
                    .cmp(&b.detected_effective)
                    .then(b.multiplier.total_cmp(&a.multiplier))
            })
    }
}

/// What the monitor did in one run, at every multiplier.
#[derive(Debug, Clone, Default)]
struct RuleTrace {
    false_alarms: Vec<usize>,
    detection_s: Vec<Option<f64>>,
}

/// One run's outcome.
#[derive(Debug, Clone)]
struct RunOutcome {
    fault: Option<InjectedFault>,
    effective: bool,
    fault_free_s: f64,
    fixed: RuleTrace,
    adaptive: RuleTrace,
}

/// Scores one rule's statistics at every multiplier: running minimum of the last p samples per
/// channel, an alarm rise at m when it crosses m upwards.
struct Scorer<'a> {
    multipliers: &'a [f64],
    p: usize,
    window: Vec<Vec<f64>>,
    previous: Vec<f64>,
    trace: RuleTrace,
}

impl<'a> Scorer<'a> {
    fn new(multipliers: &'a [f64], p: usize, channels: usize) -> Self {
        Self {
            multipliers,
            p,
            window: vec![Vec::with_capacity(p); channels],
            previous: vec![0.0; channels],
            trace: RuleTrace {
                false_alarms: vec![0; multipliers.len()],
                detection_s: vec![None; multipliers.len()],
            },
        }
    }

    /// The statistic `x` of channel `c` at the tick `k` (time `t`), the fault's onset `onset`.
    fn push(&mut self, c: usize, k: u64, x: f64, t: f64, onset: f64) {
        let w = &mut self.window[c];
        let slot = (k as usize) % self.p;
        if w.len() < self.p {
            w.push(x);
        } else {
            w[slot] = x;
        }
        let y = if w.len() < self.p {
            0.0
        } else {
            w.iter().copied().fold(f64::INFINITY, f64::min)
        };
        let prev = std::mem::replace(&mut self.previous[c], y);
        for (i, &m) in self.multipliers.iter().enumerate() {
            if prev <= m && y > m {
                if t < onset {
                    self.trace.false_alarms[i] += 1;
                } else if self.trace.detection_s[i].is_none() {
                    self.trace.detection_s[i] = Some(t);
                }
            }
        }
    }
}

/// The sweep of one arm over `spec`'s levels, from the campaign `base` (its faults, seed,
/// timing, operating point, controller and noise). `progress` is called once per finished run.
pub fn sweep_arm(
    arm: &Arm,
    base: &CampaignSpec,
    spec: &SweepSpec,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<LevelSweep>> {
    spec.validate()?;
    let setups: Vec<(CampaignSetup, CampaignSetup)> = spec
        .levels
        .iter()
        .enumerate()
        .map(|(i, _)| level_setups(arm, base, spec, i))
        .collect::<Result<_>>()?;
    // Every run of every level in one parallel pass (the long task runs first, so that the
    // last to finish are short).
    let mut jobs: Vec<(usize, bool, usize)> = Vec::new();
    for (i, (f, t)) in setups.iter().enumerate() {
        jobs.extend((0..t.spec().runs).map(|id| (i, false, id)));
        jobs.extend((0..f.spec().runs).map(|id| (i, true, id)));
    }
    let outcomes: Vec<RunOutcome> = jobs
        .par_iter()
        .map(|&(i, faulty, id)| {
            let (f, t) = &setups[i];
            let r = score_run(if faulty { f } else { t }, id, &spec.multipliers);
            progress();
            r
        })
        .collect::<Result<_>>()?;
    Ok(spec
        .levels
        .iter()
        .enumerate()
        .map(|(i, &r)| {
            let mine: Vec<&RunOutcome> = jobs
                .iter()
                .zip(&outcomes)
                .filter(|((l, _, _), _)| *l == i)
                .map(|(_, o)| o)
                .collect();
            summarise_level(r, &setups[i], &mine, spec, base.deadline_s)
        })
        .collect())
}

/// The two campaigns of level `i`: the faulty runs (`base`'s faults, no fault-free slot) and
/// the fault-free task runs (their own seed), each run's true arm drawn at the level's
/// uniform uncertainty (none at r = 0).
pub fn level_campaigns(
    base: &CampaignSpec,
    spec: &SweepSpec,
    i: usize,
) -> (CampaignSpec, CampaignSpec) {
    let r = spec.levels[i];
    let uncertainty = (r > 0.0).then(|| UncertaintySpec::uniform(r));
    let faulty = CampaignSpec {
        runs: spec.faulty_runs,
        fault_free_per_cycle: 0,
        uncertainty: uncertainty.clone(),
        task: None,
        ..base.clone()
    };
    let task = CampaignSpec {
        runs: spec.fault_free_runs(i),
        seed: base.seed ^ TASK_SEED_SALT,
        duration_s: spec.task_duration_s,
        families: Vec::new(),
        fault_free_per_cycle: 1,
        uncertainty,
        task: Some(spec.task),
        ..base.clone()
    };
    (faulty, task)
}

/// The monitor of level r: the default options for `arm` (default scales, threshold 1, no
/// calibration) plus, for r > 0, the adaptive bound of the level's stated uncertainty.
pub fn level_monitor(arm: &Arm, base: &CampaignSpec, r: f64) -> Result<MonitorOptions> {
    let n = arm.dof();
    let mut monitor = MonitorOptions::for_model_at(arm.model(), &base.noise, base.dt_s)?;
    monitor.adaptive = (r > 0.0).then(|| {
        ModelUncertainty::from_spec(&UncertaintySpec::uniform(r), arm.model().link_mass(n - 1))
    });
    Ok(monitor)
}

/// The faulty and the fault-free task setups of level `i`.
fn level_setups(
    arm: &Arm,
    base: &CampaignSpec,
    spec: &SweepSpec,
    i: usize,
) -> Result<(CampaignSetup, CampaignSetup)> {
    let (faulty, task) = level_campaigns(base, spec, i);
    let monitor = level_monitor(arm, base, spec.levels[i])?;
    Ok((
        CampaignSetup::new(arm, &faulty, Some(monitor.clone()))?,
        CampaignSetup::new(arm, &task, Some(monitor))?,
    ))
}

/// Simulates run `id` of `setup` and scores it at every multiplier, for both rules.
fn score_run(setup: &CampaignSetup, id: usize, multipliers: &[f64]) -> Result<RunOutcome> {
    let n = setup.dof();
    let run = setup.spec().run_for(id, n);
    let h: Vec<f64> = (0..2 * n)
        .map(|c| setup.threshold(c).unwrap_or(1.0))
        .collect();
    let p = setup.monitor().persistence;
    let onset = run.fault.map_or(f64::INFINITY, |f| f.onset_s);
    let deadline = setup.spec().deadline_s;
    let mut fixed = Scorer::new(multipliers, p, 2 * n);
    let mut adaptive = Scorer::new(multipliers, p, 2 * n);
    let mut peak = 0.0f64;
    let mut end = 0.0;
    setup.trace(&run, |tk: &LoopTick| {
        let m = &tk.monitor;
        for j in 0..n {
            let tau = m.tau_f[j].abs();
            fixed.push(j, tk.k, tau / h[j], tk.t, onset);
            adaptive.push(
                j,
                tk.k,
                (tau - m.torque_bound[j]).max(0.0) / h[j],
                tk.t,
                onset,
            );
            let nu = m.innovation[j].abs() / h[n + j];
            fixed.push(n + j, tk.k, nu, tk.t, onset);
            adaptive.push(n + j, tk.k, nu, tk.t, onset);
        }
        if let Some(f) = run.fault
            && tk.t >= onset
        {
            peak = peak.max(tk.fault_torque[f.joint].abs());
        }
        end = tk.t + setup.spec().dt_s;
        // A faulty run is scored up to the deadline.
        tk.t < onset + deadline
    })?;
    let (_, effective) = setup.fault_effect(&run, peak);
    Ok(RunOutcome {
        fault: run.fault,
        effective: effective.unwrap_or(false),
        fault_free_s: if run.fault.is_some() { 0.0 } else { end },
        fixed: fixed.trace,
        adaptive: adaptive.trace,
    })
}

/// The two curves of one level from its runs.
fn summarise_level(
    r: f64,
    (faulty, task): &(CampaignSetup, CampaignSetup),
    runs: &[&RunOutcome],
    spec: &SweepSpec,
    deadline: f64,
) -> LevelSweep {
    let hours = runs.iter().map(|o| o.fault_free_s).sum::<f64>() / 3600.0;
    let curve = |rule: fn(&RunOutcome) -> &RuleTrace| -> Vec<SweepPoint> {
        (0..spec.multipliers.len())
            .map(|k| point(spec.multipliers[k], k, runs, rule, hours, deadline))
            .collect()
    };
    LevelSweep {
        level: r,
        faulty_runs: runs.iter().filter(|o| o.fault.is_some()).count(),
        fault_free_runs: runs.iter().filter(|o| o.fault.is_none()).count(),
        fault_free_hours: hours,
        stated: faulty.monitor().adaptive.or(task.monitor().adaptive),
        fixed: curve(|o| &o.fixed),
        adaptive: curve(|o| &o.adaptive),
    }
}

/// The point of multiplier `m` (index `k`) of one rule.
fn point(
    m: f64,
    k: usize,
    runs: &[&RunOutcome],
    rule: fn(&RunOutcome) -> &RuleTrace,
    hours: f64,
    deadline: f64,
) -> SweepPoint {
    let mut p = SweepPoint {
        multiplier: m,
        detected_effective: 0,
        effective: 0,
        detected: 0,
        faulty: 0,
        delay_median_s: None,
        delay_p95_s: None,
        false_alarms: 0,
        false_alarms_per_hour: 0.0,
        false_alarms_upper95_per_hour: f64::INFINITY,
    };
    let mut delays = Vec::new();
    for o in runs {
        let tr = rule(o);
        match o.fault {
            None => p.false_alarms += tr.false_alarms[k],
            Some(f) => {
                p.faulty += 1;
                p.effective += usize::from(o.effective);
                let delay = tr.detection_s[k].map(|t| t - f.onset_s);
                if let Some(d) = delay.filter(|d| *d <= deadline) {
                    p.detected += 1;
                    if o.effective {
                        p.detected_effective += 1;
                        delays.push(d);
                    }
                }
            }
        }
    }
    p.delay_median_s = quantile(&delays, 0.5);
    p.delay_p95_s = quantile(&delays, 0.95);
    if hours > 0.0 {
        p.false_alarms_per_hour = p.false_alarms as f64 / hours;
        p.false_alarms_upper95_per_hour = poisson_upper95(p.false_alarms) / hours;
    }
    p
}
