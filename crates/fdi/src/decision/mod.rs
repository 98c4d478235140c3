//! Decision rules: from a residual sample to "exceeded / not exceeded", behind one trait.
//!
//! A rule turns each residual sample `x` (and an optional non-negative *schedule* value `s`, the
//! operating condition an adaptive threshold depends on) into a [`Decision`]. Every rule has one
//! tunable threshold `h` and computes a *score* that does not depend on `h`, with
//! `exceeded ⇔ score > h`. That makes calibration generic: run the rule on fault-free data,
//! collect scores, choose `h` ([`crate::calibrate`]).
//!
//! | rule | statistic | reference |
//! |---|---|---|
//! | [`FixedThreshold`] | `|x|` against `h` | the paper's §4.3 decision |
//! | [`AdaptiveThreshold`] | `|x|` against `h·(1 + a·s) + b·σ̂` | threshold scheduled on the operating condition and on a moving noise estimate |
//! | [`Cusum`] | two-sided Page CUSUM of a mean shift `ν` | Page 1954; Basseville & Nikiforov 1993, §2.2 |
//! | [`Glr`] | windowed GLR of a mean change of unknown size | Basseville & Nikiforov 1993, §2.4 |
//!
//! Persistence (k consecutive exceedances before an alarm) is not a rule but the alarm logic on
//! top of one: [`crate::alarm`].

mod adaptive;
mod cusum;
mod glr;
mod threshold;

pub use adaptive::AdaptiveThreshold;
pub use cusum::Cusum;
pub use glr::Glr;
pub use threshold::FixedThreshold;

use crate::error::Result;
use serde::{Deserialize, Serialize};

/// One decision on one residual sample.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Decision {
    /// The rule's test statistic, in the units it is plotted in (residual units for the
    /// threshold rules, log-likelihood units for CUSUM and GLR).
    pub statistic: f64,
    /// The threshold the statistic was compared against, same units as `statistic`.
    pub threshold: f64,
    /// The threshold-free score: `exceeded ⇔ score > h` for the rule's threshold `h`.
    pub score: f64,
    /// Whether the statistic exceeds the threshold.
    pub exceeded: bool,
}

impl Decision {
    /// The decision of a rule whose score is its statistic, compared with `threshold`. A NaN
    /// statistic counts as exceeding: a broken sensor path must not silence the detector.
    pub fn against(statistic: f64, threshold: f64) -> Self {
        Self {
            statistic,
            threshold,
            score: statistic,
            exceeded: statistic > threshold || statistic.is_nan(),
        }
    }
}

/// A decision rule on one scalar residual channel.
///
/// `step` is called once per sample, in time order; rules keep whatever memory they need
/// (CUSUM sums, GLR windows, noise estimates) and allocate nothing per step.
pub trait DecisionRule {
    /// Feeds one residual sample `x` with the schedule value `s ≥ 0` (ignored by rules that
    /// do not adapt) and returns the decision.
    fn step(&mut self, x: f64, s: f64) -> Decision;
    /// The threshold `h`, in score units.
    fn threshold(&self) -> f64;
    /// Replaces the threshold `h` (e.g. after calibration). `h` must be finite and > 0.
    fn set_threshold(&mut self, h: f64);
    /// Forgets the past (sums, windows, noise estimates), as at the start of a run.
    fn reset(&mut self);
}

/// A rule as data: which rule, with which parameters. Scenario and campaign files name rules
/// this way; [`RuleSpec::build`] validates the parameters and gives a [`Rule`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "rule", rename_all = "snake_case", deny_unknown_fields)]
pub enum RuleSpec {
    /// `|x| > h`.
    Fixed {
        /// Threshold [residual units].
        threshold: f64,
    },
    /// `|x| > h·(1 + schedule_gain·s) + noise_gain·σ̂`.
    Adaptive {
        /// Threshold at `s = 0` with no noise term [residual units].
        threshold: f64,
        /// Growth of the threshold per unit of schedule [1/schedule units].
        schedule_gain: f64,
        /// Multiple of the moving RMS σ̂ added to the threshold (0 disables it).
        noise_gain: f64,
        /// Time constant of the moving RMS, in samples (≥ 1).
        noise_window: usize,
    },
    /// Two-sided CUSUM for a mean shift of ±`shift` in Gaussian noise of std `sigma`.
    Cusum {
        /// Threshold on the cumulative log-likelihood ratio.
        threshold: f64,
        /// Nominal mean of the residual [residual units].
        mean: f64,
        /// Noise standard deviation [residual units], > 0.
        sigma: f64,
        /// Smallest mean shift to detect quickly [residual units], > 0.
        shift: f64,
    },
    /// Windowed GLR for a mean change of unknown size in Gaussian noise of std `sigma`.
    Glr {
        /// Threshold on the log-likelihood ratio.
        threshold: f64,
        /// Nominal mean of the residual [residual units].
        mean: f64,
        /// Noise standard deviation [residual units], > 0.
        sigma: f64,
        /// Longest change age searched, in samples (≥ 1).
        window: usize,
    },
}

impl RuleSpec {
    /// Validates the parameters and builds the rule with a fresh state.
    pub fn build(&self) -> Result<Rule> {
        Ok(match *self {
            RuleSpec::Fixed { threshold } => Rule::Fixed(FixedThreshold::new(threshold)?),
            RuleSpec::Adaptive {
                threshold,
                schedule_gain,
                noise_gain,
                noise_window,
            } => Rule::Adaptive(AdaptiveThreshold::new(
                threshold,
                schedule_gain,
                noise_gain,
                noise_window,
            )?),
            RuleSpec::Cusum {
                threshold,
                mean,
                sigma,
                shift,
            } => Rule::Cusum(Cusum::new(threshold, mean, sigma, shift)?),
            RuleSpec::Glr {
                threshold,
                mean,
                sigma,
                window,
            } => Rule::Glr(Glr::new(threshold, mean, sigma, window)?),
        })
    }

    /// The same rule with another threshold `h`.
    pub fn with_threshold(&self, h: f64) -> RuleSpec {
        let mut s = self.clone();
        match &mut s {
            RuleSpec::Fixed { threshold }
            | RuleSpec::Adaptive { threshold, .. }
            | RuleSpec::Cusum { threshold, .. }
            | RuleSpec::Glr { threshold, .. } => *threshold = h,
        }
        s
    }

    /// The threshold `h` of this spec.
    pub fn threshold(&self) -> f64 {
        match *self {
            RuleSpec::Fixed { threshold }
            | RuleSpec::Adaptive { threshold, .. }
            | RuleSpec::Cusum { threshold, .. }
            | RuleSpec::Glr { threshold, .. } => threshold,
        }
    }
}

/// Any of the rules, dispatched without allocation (what [`RuleSpec::build`] returns).
#[derive(Debug, Clone)]
pub enum Rule {
    /// See [`FixedThreshold`].
    Fixed(FixedThreshold),
    /// See [`AdaptiveThreshold`].
    Adaptive(AdaptiveThreshold),
    /// See [`Cusum`].
    Cusum(Cusum),
    /// See [`Glr`].
    Glr(Glr),
}

macro_rules! dispatch {
    ($self:ident, $r:ident => $e:expr) => {
        match $self {
            Rule::Fixed($r) => $e,
            Rule::Adaptive($r) => $e,
            Rule::Cusum($r) => $e,
            Rule::Glr($r) => $e,
        }
    };
}

impl DecisionRule for Rule {
    fn step(&mut self, x: f64, s: f64) -> Decision {
        dispatch!(self, r => r.step(x, s))
    }
    fn threshold(&self) -> f64 {
        dispatch!(self, r => r.threshold())
    }
    fn set_threshold(&mut self, h: f64) {
        dispatch!(self, r => r.set_threshold(h))
    }
    fn reset(&mut self) {
        dispatch!(self, r => r.reset())
    }
}

/// Asserts that a threshold given through the trait is usable (API misuse otherwise).
#[track_caller]
pub(crate) fn assert_threshold(h: f64) {
    assert!(
        h.is_finite() && h > 0.0,
        "threshold must be finite and > 0, got {h}"
    );
}
