//! Signals for identification: zero-phase low-pass filtering and differentiation of logged
//! joint positions (and torques), then explicit decimation.
//!
//! The filter is a digital Butterworth low-pass of order N (bilinear transform with the cut-off
//! pre-warped, Oppenheim & Schafer, *Discrete-Time Signal Processing*, §7.1), as cascaded
//! second-order sections, run forward and backward (zero phase, the squared magnitude) with odd
//! reflection padding and steady-state initial conditions: what scipy's
//! `sosfiltfilt(butter(N, fc, fs=fs, output="sos"), x)` does, and checked against it. Written
//! here because no well-kept Rust crate offers a zero-phase filter (`biquad` gives the sections
//! but neither the design of order N nor the padded forward–backward pass).
//!
//! Derivatives use second-order finite differences on a uniform grid: central inside, one-sided
//! second-order at both ends (numpy's `gradient(x, dt, edge_order=2)`).

use crate::error::{IdentError, Result};
use nalgebra::Complex;

/// One second-order section, b0 b1 b2 / (1 a1 a2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Section {
    /// Numerator.
    pub b: [f64; 3],
    /// Denominator a1, a2 (a0 = 1).
    pub a: [f64; 2],
}

/// A Butterworth low-pass as second-order sections.
#[derive(Debug, Clone, PartialEq)]
pub struct Butterworth {
    /// Its sections, in cascade.
    pub sections: Vec<Section>,
    /// Order N.
    pub order: usize,
}

impl Butterworth {
    /// The order-`order` low-pass with cut-off `cutoff_hz` at sampling rate `fs_hz`.
    pub fn low_pass(order: usize, cutoff_hz: f64, fs_hz: f64) -> Result<Self> {
        if !(1..=16).contains(&order) {
            return Err(IdentError::Signal {
                reason: format!("filter order {order}: choose 1 to 16"),
            });
        }
        if !(fs_hz.is_finite() && cutoff_hz > 0.0 && cutoff_hz < fs_hz / 2.0) {
            return Err(IdentError::Signal {
                reason: format!(
                    "cut-off {cutoff_hz} Hz: must lie between 0 and half the sampling rate \
                     ({} Hz)",
                    fs_hz / 2.0
                ),
            });
        }
        // Analog prototype poles, scaled by the pre-warped cut-off (fs normalised to 2, as in
        // scipy: s-plane frequency 4·tan(π·fc/fs)), then mapped by z = (4 + s)/(4 − s).
        let warped = 4.0 * (std::f64::consts::PI * cutoff_hz / fs_hz).tan();
        let n = order as f64;
        let mut sections = Vec::new();
        for k in 0..order / 2 {
            let theta = std::f64::consts::PI * (2.0 * k as f64 + n + 1.0) / (2.0 * n);
            let s = Complex::new(theta.cos(), theta.sin()) * warped;
            let z = (Complex::new(4.0, 0.0) + s) / (Complex::new(4.0, 0.0) - s);
            sections.push(unity_dc([1.0, 2.0, 1.0], [-2.0 * z.re, z.norm_sqr()]));
        }
        if order % 2 == 1 {
            let z = (4.0 - warped) / (4.0 + warped);
            sections.push(unity_dc([1.0, 1.0, 0.0], [-z, 0.0]));
        }
        Ok(Self { sections, order })
    }

    /// The padding of the forward–backward pass: 3 × the number of taps (scipy's padlen).
    pub fn padding(&self) -> usize {
        let odd = usize::from(self.order % 2 == 1);
        3 * (2 * self.sections.len() + 1 - odd)
    }

    /// `x` filtered forward and backward (zero phase); `x` must be longer than
    /// [`Butterworth::padding`].
    pub fn filtfilt(&self, x: &[f64]) -> Result<Vec<f64>> {
        let pad = self.padding();
        if x.len() <= pad {
            return Err(IdentError::Signal {
                reason: format!(
                    "{} samples: the order-{} filter needs more than {pad}",
                    x.len(),
                    self.order
                ),
            });
        }
        let (first, last) = (x[0], x[x.len() - 1]);
        let mut ext = Vec::with_capacity(x.len() + 2 * pad);
        ext.extend((1..=pad).rev().map(|i| 2.0 * first - x[i]));
        ext.extend_from_slice(x);
        ext.extend((1..=pad).map(|i| 2.0 * last - x[x.len() - 1 - i]));
        self.run(&mut ext);
        ext.reverse();
        self.run(&mut ext);
        ext.reverse();
        Ok(ext[pad..pad + x.len()].to_vec())
    }

    /// One pass in place (transposed direct form II), each section started in the steady state
    /// of a constant input equal to the first sample.
    fn run(&self, x: &mut [f64]) {
        let mut gain = x[0];
        for s in &self.sections {
            let dc = (s.b[0] + s.b[1] + s.b[2]) / (1.0 + s.a[0] + s.a[1]);
            let out = gain * dc;
            let mut z2 = s.b[2] * gain - s.a[1] * out;
            let mut z1 = s.b[1] * gain - s.a[0] * out + z2;
            for v in x.iter_mut() {
                let y = s.b[0] * *v + z1;
                z1 = s.b[1] * *v - s.a[0] * y + z2;
                z2 = s.b[2] * *v - s.a[1] * y;
                *v = y;
            }
            gain = out;
        }
    }
}

/// A section with its numerator scaled to unit gain at DC.
fn unity_dc(b: [f64; 3], a: [f64; 2]) -> Section {
    let k = (1.0 + a[0] + a[1]) / (b[0] + b[1] + b[2]);
    Section {
        b: b.map(|v| v * k),
        a,
    }
}

/// dx/dt on a uniform grid of step `dt`: second-order central differences inside, second-order
/// one-sided ones at the ends (at least 3 samples).
pub fn derivative(x: &[f64], dt: f64) -> Result<Vec<f64>> {
    let n = x.len();
    if n < 3 || !(dt.is_finite() && dt > 0.0) {
        return Err(IdentError::Signal {
            reason: format!(
                "differentiation needs 3 samples or more and a positive step (got {n} samples, dt = {dt} s)"
            ),
        });
    }
    let mut d = vec![0.0; n];
    d[0] = (-3.0 * x[0] + 4.0 * x[1] - x[2]) / (2.0 * dt);
    for i in 1..n - 1 {
        d[i] = (x[i + 1] - x[i - 1]) / (2.0 * dt);
    }
    d[n - 1] = (3.0 * x[n - 1] - 4.0 * x[n - 2] + x[n - 3]) / (2.0 * dt);
    Ok(d)
}

/// Every `k`-th sample, from the first (after filtering: decimation is explicit).
pub fn decimate(x: &[f64], k: usize) -> Vec<f64> {
    x.iter().step_by(k.max(1)).copied().collect()
}
