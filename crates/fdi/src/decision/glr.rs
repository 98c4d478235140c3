//! Windowed GLR for a mean change of unknown size (Basseville & Nikiforov 1993, §2.4).
//!
//! For Gaussian samples of std σ whose mean may jump from μ₀ by an unknown ν at an unknown time
//! j, maximising the likelihood ratio over ν gives, for a change of age m = k − j + 1,
//! `(Σᵢ₌ⱼᵏ (xᵢ − μ₀))² / (2σ² m)`; the GLR statistic is its maximum over the ages
//! 1 ≤ m ≤ W (the window bounds the search, so each step costs O(W)).

use super::{Decision, DecisionRule, assert_threshold};
use crate::error::{Result, invalid, positive};

/// Windowed GLR; see the module docs.
#[derive(Debug, Clone, PartialEq)]
pub struct Glr {
    h: f64,
    mean: f64,
    /// 1 / (2σ²).
    inv_two_var: f64,
    /// The last W centred samples, a ring buffer (allocated once).
    ring: Vec<f64>,
    /// Index of the most recent sample in `ring`.
    head: usize,
    /// Number of valid samples in `ring`.
    len: usize,
}

impl Glr {
    /// Threshold `h` > 0 [log-likelihood], nominal mean μ₀, noise std σ > 0, window W ≥ 1
    /// samples.
    pub fn new(h: f64, mean: f64, sigma: f64, window: usize) -> Result<Self> {
        positive("threshold", h)?;
        if !mean.is_finite() {
            return Err(invalid("mean", format!("{mean} is not finite")));
        }
        positive("sigma", sigma)?;
        if window == 0 {
            return Err(invalid("window", "must be at least 1 sample"));
        }
        Ok(Self {
            h,
            mean,
            inv_two_var: 0.5 / (sigma * sigma),
            ring: vec![0.0; window],
            head: window - 1,
            len: 0,
        })
    }
}

impl DecisionRule for Glr {
    fn step(&mut self, x: f64, _s: f64) -> Decision {
        let w = self.ring.len();
        self.head = (self.head + 1) % w;
        self.ring[self.head] = x - self.mean;
        self.len = (self.len + 1).min(w);
        let mut sum = 0.0;
        let mut g = 0.0_f64;
        let mut idx = self.head;
        for m in 1..=self.len {
            sum += self.ring[idx];
            let v = sum * sum * self.inv_two_var / m as f64;
            // A NaN sample makes every later age NaN; keep it visible rather than dropping it.
            if v.is_nan() || v > g {
                g = if v.is_nan() { f64::INFINITY } else { v };
            }
            idx = if idx == 0 { w - 1 } else { idx - 1 };
        }
        Decision::against(g, self.h)
    }
    fn threshold(&self) -> f64 {
        self.h
    }
    fn set_threshold(&mut self, h: f64) {
        assert_threshold(h);
        self.h = h;
    }
    fn reset(&mut self) {
        self.len = 0;
        self.ring.iter_mut().for_each(|v| *v = 0.0);
    }
}
