//! Fixed threshold: alarm when `|x| > h` (the paper's decision stage, §4.3.1).

use super::{Decision, DecisionRule, assert_threshold};
use crate::error::{Result, positive};

/// `|x| > h`, sample by sample, with no memory.
#[derive(Debug, Clone, PartialEq)]
pub struct FixedThreshold {
    h: f64,
}

impl FixedThreshold {
    /// A fixed threshold `h` [residual units], finite and > 0.
    pub fn new(h: f64) -> Result<Self> {
        positive("threshold", h)?;
        Ok(Self { h })
    }
}

impl DecisionRule for FixedThreshold {
    fn step(&mut self, x: f64, _s: f64) -> Decision {
        Decision::against(x.abs(), self.h)
    }
    fn threshold(&self) -> f64 {
        self.h
    }
    fn set_threshold(&mut self, h: f64) {
        assert_threshold(h);
        self.h = h;
    }
    fn reset(&mut self) {}
}
