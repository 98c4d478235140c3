//! Isolation: which joint, actuator or sensor — a GLR test on the fault signatures of the
//! observer's innovations (Willsky & Jones 1976; Basseville & Nikiforov 1993, §7.2).
//!
//! The estimation error of the [`crate::fault_observer`] is, joint by joint, the same linear
//! system (the discrete triple integrator with the correction gains). So each fault hypothesis
//! leaves a known *signature* on the innovation sequence eₖ ∈ ℝⁿ from its onset k₀ on:
//!
//! | hypothesis | innovation eᵢ(k), k ≥ k₀ | magnitude ν |
//! |---|---|---|
//! | actuator of joint j (a torque step) | ν·(M⁻¹)ᵢⱼ·σ_A(k − k₀) | [N·m] |
//! | encoder of joint j (an offset f_m) | ν·δᵢⱼ·σ_S(k − k₀) | [rad] |
//!
//! where σ_A is the innovation of one joint's error system after a unit acceleration step
//! between two samples, σ_S after a unit step of its measurement. The two differ where it
//! matters: a measurement step appears whole in the first innovation (σ_S(0) = 1), while a torque
//! has to be integrated twice by the arm before the encoder sees it (σ_A(0) = T²/2, growing
//! from there). A torque step and an encoder offset can be indistinguishable in steady state — an
//! integral observer absorbs both — so the test uses the transient right after the onset,
//! and the *spatial* pattern: a sensor fault stays on its joint, an actuator fault spreads
//! through M⁻¹.
//!
//! When the detector raises an alarm, the isolator waits `window` more samples, then, for
//! every hypothesis h (2n of them) and onset k₀ within `onset_search` samples before the alarm,
//! fits ν by weighted least squares (weights 1/σᵢ², the per-joint measurement noise) and
//! computes the log-likelihood ratio against "no fault":
//!
//! ```text
//! GLR(h, k₀) = (Σₖ Σᵢ wᵢ·uᵢ·eᵢ(k)·σ(k − k₀))² / (Σᵢ wᵢ·uᵢ² · Σₖ σ(k − k₀)²)
//! ```
//!
//! The diagnosis is the maximiser, with its onset estimate and magnitude ν̂.

use crate::error::{Result, invalid, positive};
use crate::fault_observer::transition;
use crate::record::FaultLocation;
use nalgebra::{DMatrix, RowVector3, Vector3};
use serde::{Deserialize, Serialize};

/// Tunables of [`Isolator`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IsolationOptions {
    /// How long before the alarm the onset may lie [s]. Default 20 ms.
    pub onset_search_s: f64,
    /// How long after the alarm innovations are collected before deciding [s] (at least one
    /// sample). Default 8 ms: about 1.6/ω for the default observer bandwidth, long enough for
    /// the actuator signature to rise well above the quantisation.
    pub window_s: f64,
}

impl Default for IsolationOptions {
    fn default() -> Self {
        Self {
            onset_search_s: 0.02,
            window_s: 0.008,
        }
    }
}

/// The isolator's verdict.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Diagnosis {
    /// Where the fault is.
    pub location: FaultLocation,
    /// Time of the alarm that started the test [s].
    pub alarm_time: f64,
    /// Time the verdict was reached [s].
    pub time: f64,
    /// Estimated onset: the time of the first sample the fault affects [s].
    pub onset_estimate: f64,
    /// Estimated magnitude: torque [N·m] for an actuator, offset [rad] for a sensor.
    pub magnitude: f64,
    /// GLR of the verdict.
    pub glr: f64,
    /// The second-best location and its GLR (how clear-cut the verdict is).
    pub runner_up: Option<(FaultLocation, f64)>,
}

/// Innovation signatures σ_A (unit acceleration step) and σ_S (unit measurement step) of the
/// current-estimator error system with gains `l` and period `dt` [s], `len` samples from the
/// onset.
pub fn signatures(l: &Vector3<f64>, dt: f64, len: usize) -> (Vec<f64>, Vec<f64>) {
    let phi = transition(dt);
    let h = RowVector3::new(1.0, 0.0, 0.0);
    // Actuator: the acceleration error e_d jumps by 1 in the interval before sample k₀;
    // e⁻ₖ = Φ·e⁺ₖ₋₁, innovation H·e⁻ₖ, e⁺ₖ = e⁻ₖ − l·innovation.
    let mut sig_a = Vec::with_capacity(len);
    let mut e = Vector3::new(0.0, 0.0, 1.0);
    for _ in 0..len {
        let prior = phi * e;
        let nu = (h * prior)[0];
        sig_a.push(nu);
        e = prior - l * nu;
    }
    // Sensor: y = H·x + b with b = 1 from k₀ on; the state error starts at zero.
    let mut sig_s = Vec::with_capacity(len);
    let mut e = Vector3::zeros();
    for k in 0..len {
        let prior = if k == 0 { e } else { phi * e };
        let nu = (h * prior)[0] + 1.0;
        sig_s.push(nu);
        e = prior - l * nu;
    }
    (sig_a, sig_s)
}

#[derive(Debug, Clone, Copy)]
struct Pending {
    /// Sample count at the alarm.
    at: u64,
    alarm_time: f64,
}

/// The GLR isolator over the innovations of the last `onset_search_s + window_s`; see the
/// module docs. Sized at run time on the number of joints.
#[derive(Debug, Clone)]
pub struct Isolator {
    options: IsolationOptions,
    n: usize,
    /// `onset_search_s` in samples.
    onset_search: usize,
    /// `window_s` in samples (≥ 1).
    window: usize,
    sig_a: Vec<f64>,
    sig_s: Vec<f64>,
    weights: Vec<f64>,
    /// The last `len` innovations, n values each, slot after slot.
    ring: Vec<f64>,
    times: Vec<f64>,
    /// Samples pushed so far.
    count: u64,
    pending: Option<Pending>,
    /// M(θ̂)⁻¹ at the pending test's alarm.
    m_inv: DMatrix<f64>,
}

impl Isolator {
    /// An isolator for an observer with gains `l` sampled every `dt` [s]; `noise_std[i]` is the
    /// measurement noise of joint i [rad] (> 0; e.g. resolution/√12 for a quantised encoder).
    /// The number of joints is `noise_std.len()` (at least 1).
    pub fn new(
        l: &Vector3<f64>,
        dt: f64,
        noise_std: &[f64],
        options: IsolationOptions,
    ) -> Result<Self> {
        positive("dt", dt)?;
        let n = noise_std.len();
        if n == 0 {
            return Err(invalid("noise_std", "no joint"));
        }
        for &s in noise_std {
            positive("noise_std", s)?;
        }
        if !(options.onset_search_s.is_finite() && options.onset_search_s >= 0.0) {
            return Err(invalid(
                "isolation.onset_search_s",
                format!("{} s must be finite and >= 0", options.onset_search_s),
            ));
        }
        positive("isolation.window_s", options.window_s)?;
        let onset_search = (options.onset_search_s / dt).round() as usize;
        let window = ((options.window_s / dt).round() as usize).max(1);
        let len = onset_search + window + 1;
        let (sig_a, sig_s) = signatures(l, dt, len);
        Ok(Self {
            options,
            n,
            onset_search,
            window,
            sig_a,
            sig_s,
            weights: noise_std.iter().map(|s| 1.0 / (s * s)).collect(),
            ring: vec![0.0; len * n],
            times: vec![0.0; len],
            count: 0,
            pending: None,
            m_inv: DMatrix::identity(n, n),
        })
    }

    /// Number of joints n.
    pub fn dof(&self) -> usize {
        self.n
    }
    /// The signatures (σ_A, σ_S).
    pub fn signatures(&self) -> (&[f64], &[f64]) {
        (&self.sig_a, &self.sig_s)
    }
    /// The options.
    pub fn options(&self) -> &IsolationOptions {
        &self.options
    }
    /// Whether a test is under way.
    pub fn busy(&self) -> bool {
        self.pending.is_some()
    }

    /// Records the innovation `e` [rad] (n values) of the sample at time `t` [s]; returns the
    /// diagnosis when a test started `window_s` ago completes. Allocates nothing until then.
    ///
    /// Panics if `e` does not hold n values.
    #[track_caller]
    pub fn push(&mut self, t: f64, e: &[f64]) -> Option<Diagnosis> {
        assert_eq!(e.len(), self.n, "Isolator::push: wrong innovation length");
        let len = self.times.len();
        let slot = (self.count % len as u64) as usize;
        self.ring[slot * self.n..(slot + 1) * self.n].copy_from_slice(e);
        self.times[slot] = t;
        self.count += 1;
        let p = self.pending?;
        if self.count - 1 < p.at + self.window as u64 {
            return None;
        }
        self.pending = None;
        Some(self.decide(&p))
    }

    /// Starts a test: the alarm was raised at the last pushed sample, with M(θ̂)⁻¹ = `m_inv`
    /// there (n × n). Ignored while a test is under way.
    ///
    /// Panics if `m_inv` is not n × n.
    #[track_caller]
    pub fn trigger(&mut self, m_inv: &DMatrix<f64>) {
        assert_eq!(
            m_inv.shape(),
            (self.n, self.n),
            "Isolator::trigger: wrong M⁻¹ size"
        );
        if self.pending.is_none() && self.count > 0 {
            let len = self.times.len();
            let last = ((self.count - 1) % len as u64) as usize;
            self.m_inv.copy_from(m_inv);
            self.pending = Some(Pending {
                at: self.count - 1,
                alarm_time: self.times[last],
            });
        }
    }

    /// Forgets the history and any test under way.
    pub fn reset(&mut self) {
        self.count = 0;
        self.pending = None;
    }

    /// The innovation of absolute sample index `k` (must be in the ring).
    fn sample(&self, k: u64) -> &[f64] {
        let slot = (k % self.times.len() as u64) as usize;
        &self.ring[slot * self.n..(slot + 1) * self.n]
    }

    fn decide(&self, p: &Pending) -> Diagnosis {
        let n = self.n;
        let len = self.times.len() as u64;
        let end = self.count - 1; // last sample index
        let oldest = (self.count).saturating_sub(len);
        let first_onset = p.at.saturating_sub(self.onset_search as u64).max(oldest);
        let w = &self.weights;
        // Hypotheses: actuator j (spatial pattern M⁻¹ column j), sensor j (unit vector).
        let mut best: Vec<(f64, FaultLocation, f64, u64)> = Vec::with_capacity(2 * n);
        let mut u = vec![0.0; n];
        for j in 0..2 * n {
            let (loc, sig) = if j < n {
                for (i, ui) in u.iter_mut().enumerate() {
                    *ui = self.m_inv[(i, j)];
                }
                (FaultLocation::actuator(j), &self.sig_a)
            } else {
                u.fill(0.0);
                u[j - n] = 1.0;
                (FaultLocation::sensor(j - n), &self.sig_s)
            };
            let spatial: f64 = (0..n).map(|i| w[i] * u[i] * u[i]).sum();
            let mut top = (f64::NEG_INFINITY, 0.0, first_onset);
            for k0 in first_onset..=p.at {
                let mut num = 0.0;
                let mut ss = 0.0;
                for k in k0..=end {
                    let s = sig[(k - k0) as usize];
                    let e = self.sample(k);
                    let proj: f64 = (0..n).map(|i| w[i] * u[i] * e[i]).sum();
                    num += proj * s;
                    ss += s * s;
                }
                let den = spatial * ss;
                if den > 0.0 {
                    let glr = num * num / den;
                    if glr > top.0 {
                        top = (glr, num / den, k0);
                    }
                }
            }
            best.push((top.0, loc, top.1, top.2));
        }
        best.sort_by(|a, b| b.0.total_cmp(&a.0));
        let (glr, location, magnitude, k0) = best[0];
        Diagnosis {
            location,
            alarm_time: p.alarm_time,
            time: self.times[(end % len) as usize],
            onset_estimate: self.times[(k0 % len) as usize],
            magnitude,
            glr,
            runner_up: best.get(1).map(|b| (b.1, b.0)),
        }
    }
}
