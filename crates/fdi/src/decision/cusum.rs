//! Two-sided CUSUM (Page 1954; Basseville & Nikiforov 1993, §2.2).
//!
//! For Gaussian samples of std σ whose mean may jump from μ₀ to μ₀ ± ν, the log-likelihood
//! ratio of one sample is `s⁺ = (ν/σ²)(x − μ₀ − ν/2)` (upward) and
//! `s⁻ = (ν/σ²)(μ₀ − x − ν/2)` (downward). Page's recursion
//!
//! ```text
//! g⁺ₖ = max(0, g⁺ₖ₋₁ + s⁺ₖ),   g⁻ₖ = max(0, g⁻ₖ₋₁ + s⁻ₖ),   alarm when max(g⁺, g⁻) > h
//! ```
//!
//! is the optimal (Lorden) detector of that change. The sums are not reset at an alarm: the
//! statistic stays high while the change persists, and the alarm logic counts rising edges. So
//! the score does not depend on `h`, which calibration needs.

use super::{Decision, DecisionRule, assert_threshold};
use crate::error::{Result, positive};

/// Two-sided Page CUSUM; see the module docs.
#[derive(Debug, Clone, PartialEq)]
pub struct Cusum {
    h: f64,
    mean: f64,
    shift: f64,
    /// ν/σ² [1/residual units].
    gain: f64,
    up: f64,
    down: f64,
}

impl Cusum {
    /// Threshold `h` > 0 [log-likelihood], nominal mean μ₀, noise std σ > 0, shift ν > 0
    /// [residual units].
    pub fn new(h: f64, mean: f64, sigma: f64, shift: f64) -> Result<Self> {
        positive("threshold", h)?;
        if !mean.is_finite() {
            return Err(crate::error::invalid(
                "mean",
                format!("{mean} is not finite"),
            ));
        }
        positive("sigma", sigma)?;
        positive("shift", shift)?;
        Ok(Self {
            h,
            mean,
            shift,
            gain: shift / (sigma * sigma),
            up: 0.0,
            down: 0.0,
        })
    }

    /// The upward and downward sums (g⁺, g⁻).
    pub fn sums(&self) -> (f64, f64) {
        (self.up, self.down)
    }
}

impl DecisionRule for Cusum {
    fn step(&mut self, x: f64, _s: f64) -> Decision {
        let d = x - self.mean;
        let half = 0.5 * self.shift;
        // f64::max ignores a NaN operand; a NaN sample is made to trip the alarm instead.
        if d.is_nan() {
            self.up = f64::INFINITY;
        } else {
            self.up = (self.up + self.gain * (d - half)).max(0.0);
            self.down = (self.down + self.gain * (-d - half)).max(0.0);
        }
        let g = self.up.max(self.down);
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
        self.up = 0.0;
        self.down = 0.0;
    }
}
