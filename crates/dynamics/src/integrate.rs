//! Integrators for ẋ = f(t, x): fixed-step classical Runge–Kutta 4 and the adaptive embedded
//! Dormand–Prince 5(4) pair (Dormand & Prince 1980; Hairer, Nørsett & Wanner, *Solving ODEs I*,
//! §II.4–5) with error control, step limits, and typed errors when the state becomes
//! non-finite or the step underflows — never a silent NaN. Both keep their stage buffers and
//! allocate nothing per step.

use crate::error::{DynamicsError, Result};
use serde::{Deserialize, Serialize};

/// The right-hand side f(t, x, ẋ) of an ODE.
pub type Rhs<'a> = dyn FnMut(f64, &[f64], &mut [f64]) -> Result<()> + 'a;

/// Maps a non-finite stage state to the integrator's error at time `t`.
fn stage_error(e: DynamicsError, t: f64) -> DynamicsError {
    match e {
        DynamicsError::NonFiniteInput { what, index, .. } if what == "x" => {
            DynamicsError::NonFiniteState { t, index }
        }
        e => e,
    }
}

fn check_finite(x: &[f64], t: f64) -> Result<()> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(DynamicsError::NonFiniteState { t, index }),
        None => Ok(()),
    }
}

/// Classical fourth-order Runge–Kutta with its stage buffers.
#[derive(Debug, Clone)]
pub struct Rk4 {
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
}

impl Rk4 {
    /// Buffers for a state of dimension `dim`.
    pub fn new(dim: usize) -> Self {
        Self {
            k1: vec![0.0; dim],
            k2: vec![0.0; dim],
            k3: vec![0.0; dim],
            k4: vec![0.0; dim],
            tmp: vec![0.0; dim],
        }
    }

    /// One step of size `h` [s] from (t, x), in place.
    pub fn step(&mut self, f: &mut Rhs<'_>, t: f64, x: &mut [f64], h: f64) -> Result<()> {
        let n = x.len();
        f(t, x, &mut self.k1).map_err(|e| stage_error(e, t))?;
        for i in 0..n {
            self.tmp[i] = x[i] + 0.5 * h * self.k1[i];
        }
        f(t + 0.5 * h, &self.tmp, &mut self.k2).map_err(|e| stage_error(e, t))?;
        for i in 0..n {
            self.tmp[i] = x[i] + 0.5 * h * self.k2[i];
        }
        f(t + 0.5 * h, &self.tmp, &mut self.k3).map_err(|e| stage_error(e, t))?;
        for i in 0..n {
            self.tmp[i] = x[i] + h * self.k3[i];
        }
        f(t + h, &self.tmp, &mut self.k4).map_err(|e| stage_error(e, t))?;
        for i in 0..n {
            x[i] += h / 6.0 * (self.k1[i] + 2.0 * (self.k2[i] + self.k3[i]) + self.k4[i]);
        }
        check_finite(x, t + h)
    }

    /// The number of equal steps no longer than `max_step` that [`Self::integrate`] takes over
    /// `span` [s] (0 for an empty span).
    pub fn steps(span: f64, max_step: f64) -> usize {
        if span <= 0.0 {
            return 0;
        }
        // A span that is a whole number of `max_step`s up to rounding (t accumulated in
        // floating point: (t + 1 ms) − t is rarely 1 ms exactly) takes that number of steps,
        // not one more of a third the length.
        ((span / max_step) * (1.0 - SPAN_ROUNDING)).ceil().max(1.0) as usize
    }

    /// Integrates from `t0` to `t1` in equal steps no longer than `max_step` [s].
    pub fn integrate(
        &mut self,
        f: &mut Rhs<'_>,
        t0: f64,
        t1: f64,
        x: &mut [f64],
        max_step: f64,
    ) -> Result<usize> {
        let span = t1 - t0;
        let steps = Self::steps(span, max_step);
        if steps == 0 {
            return Ok(0);
        }
        let h = span / steps as f64;
        for s in 0..steps {
            self.step(f, t0 + s as f64 * h, x, h)?;
        }
        Ok(steps)
    }
}

/// Relative slack of [`Rk4::integrate`]'s step count: far above the rounding of a time
/// accumulated over 10⁹ steps, far below any intended fraction of a step.
const SPAN_ROUNDING: f64 = 1e-9;

/// Tunables of the Dormand–Prince 5(4) integrator.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DormandPrinceOptions {
    /// Relative tolerance. Default 1e-8.
    pub rtol: f64,
    /// Absolute tolerance [state units]. Default 1e-10.
    pub atol: f64,
    /// First step tried [s]. Default 1e-4.
    pub h_init: f64,
    /// Smallest step allowed before [`DynamicsError::StepUnderflow`] [s]. Default 1e-12.
    pub h_min: f64,
    /// Largest step [s]. Default 1e-2.
    pub h_max: f64,
    /// Step-size safety factor. Default 0.9.
    pub safety: f64,
}

impl Default for DormandPrinceOptions {
    fn default() -> Self {
        Self {
            rtol: 1e-8,
            atol: 1e-10,
            h_init: 1e-4,
            h_min: 1e-12,
            h_max: 1e-2,
            safety: 0.9,
        }
    }
}

/// Counters of an adaptive integration.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct StepStats {
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected steps.
    pub rejected: usize,
}

const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// b − b̂: fifth-order minus embedded fourth-order weights.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

/// Adaptive Dormand–Prince 5(4) with its stage buffers and the step size carried over between
/// calls.
#[derive(Debug, Clone)]
pub struct DormandPrince {
    k: [Vec<f64>; 7],
    tmp: Vec<f64>,
    x_new: Vec<f64>,
    /// Options.
    pub options: DormandPrinceOptions,
    h: f64,
    /// Counters since construction.
    pub stats: StepStats,
}

impl DormandPrince {
    /// Buffers for a state of dimension `dim`.
    pub fn new(dim: usize, options: DormandPrinceOptions) -> Self {
        Self {
            k: std::array::from_fn(|_| vec![0.0; dim]),
            tmp: vec![0.0; dim],
            x_new: vec![0.0; dim],
            h: options.h_init,
            options,
            stats: StepStats::default(),
        }
    }

    /// Checks the options.
    pub fn validate(o: &DormandPrinceOptions) -> Result<()> {
        let ok = o.rtol >= 0.0
            && o.atol >= 0.0
            && (o.rtol > 0.0 || o.atol > 0.0)
            && o.h_min > 0.0
            && o.h_max >= o.h_min
            && o.h_init > 0.0
            && o.safety > 0.0
            && o.safety <= 1.0
            && [o.rtol, o.atol, o.h_min, o.h_max, o.h_init]
                .iter()
                .all(|v| v.is_finite());
        if ok {
            Ok(())
        } else {
            Err(DynamicsError::InvalidOption {
                field: "dormand_prince".into(),
                reason: format!(
                    "need tolerances ≥ 0 (not both 0), 0 < h_min ≤ h_max, h_init > 0, 0 < safety ≤ 1: {o:?}"
                ),
            })
        }
    }

    /// Integrates from `t0` to `t1` (exactly), in place, under error control.
    pub fn integrate(
        &mut self,
        f: &mut Rhs<'_>,
        t0: f64,
        t1: f64,
        x: &mut [f64],
    ) -> Result<StepStats> {
        let o = self.options;
        let mut stats = StepStats::default();
        let mut t = t0;
        // The right-hand side may change between calls (a fault switching): no FSAL across calls.
        f(t, x, &mut self.k[0]).map_err(|e| stage_error(e, t))?;
        while t < t1 {
            let mut h = self.h.clamp(o.h_min, o.h_max);
            let last = t + h >= t1 || t1 - (t + h) < o.h_min;
            if last {
                h = t1 - t;
            }
            let err = if self.stages(f, t, h, x)? {
                self.error_norm(h, x)
            } else {
                f64::INFINITY
            };
            if err <= 1.0 {
                t = if last { t1 } else { t + h };
                x.copy_from_slice(&self.x_new);
                check_finite(x, t)?;
                let (first, rest) = self.k.split_at_mut(1);
                first[0].copy_from_slice(&rest[5]);
                stats.accepted += 1;
                let fac = if err == 0.0 {
                    5.0
                } else {
                    (o.safety * err.powf(-0.2)).clamp(0.2, 5.0)
                };
                if !last {
                    self.h = (h * fac).min(o.h_max);
                } else {
                    // Keep the step the controller would take, not the truncated last one.
                    self.h = self.h.max(h * fac).min(o.h_max);
                }
            } else {
                stats.rejected += 1;
                let fac = if err.is_finite() {
                    (o.safety * err.powf(-0.2)).clamp(0.2, 1.0)
                } else {
                    0.2
                };
                let h_new = h * fac;
                if h_new < o.h_min {
                    return Err(DynamicsError::StepUnderflow {
                        t,
                        step: h_new,
                        min_step: o.h_min,
                        error_ratio: err,
                    });
                }
                self.h = h_new;
            }
        }
        self.stats.accepted += stats.accepted;
        self.stats.rejected += stats.rejected;
        Ok(stats)
    }

    /// Stages 2…7 of a step of size `h` from (t, x), into `self.k[1..]`, the last stage's
    /// argument (the 5th-order solution, FSAL) left in `self.tmp`. False if a stage's state
    /// was not finite (the step is then rejected, not the run).
    fn stages(&mut self, f: &mut Rhs<'_>, t: f64, h: f64, x: &[f64]) -> Result<bool> {
        let n = x.len();
        for s in 1..7 {
            for i in 0..n {
                let mut acc = 0.0;
                for (r, a) in A[s].iter().enumerate().take(s) {
                    acc += a * self.k[r][i];
                }
                self.tmp[i] = x[i] + h * acc;
            }
            let (before, after) = self.k.split_at_mut(s);
            let _ = before;
            match f(t + C[s] * h, &self.tmp, &mut after[0]) {
                Ok(()) => {}
                Err(DynamicsError::NonFiniteInput { what, .. }) if what == "x" => {
                    return Ok(false);
                }
                Err(e) => return Err(e),
            }
        }
        Ok(true)
    }

    /// The step's error estimate, the RMS of h·Σ e_r·k_r scaled by atol + rtol·max(|x|,
    /// |x_new|) (Hairer, Nørsett & Wanner, *Solving ODEs I*, II.4), with `self.x_new` set to
    /// the 5th-order solution; ∞ if not finite.
    fn error_norm(&mut self, h: f64, x: &[f64]) -> f64 {
        let n = x.len();
        let o = self.options;
        // x_new is the stage-7 argument (b = row 7 of A, FSAL).
        self.x_new.copy_from_slice(&self.tmp);
        let mut sum = 0.0;
        for i in 0..n {
            let mut e = 0.0;
            for (r, c) in E.iter().enumerate() {
                e += c * self.k[r][i];
            }
            let sc = o.atol + o.rtol * x[i].abs().max(self.x_new[i].abs());
            let r = h * e / sc;
            sum += r * r;
        }
        let err = (sum / n.max(1) as f64).sqrt();
        if err.is_finite() { err } else { f64::INFINITY }
    }
}

/// How the simulator integrates between controller ticks.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "snake_case", deny_unknown_fields)]
pub enum Integrator {
    /// Fixed-step RK4 with equal substeps no longer than `max_step` [s].
    Rk4 {
        /// Longest substep [s]. Default 5e-4.
        max_step: f64,
    },
    /// Adaptive Dormand–Prince 5(4).
    DormandPrince(DormandPrinceOptions),
}

impl Default for Integrator {
    /// RK4 with substeps ≤ 0.5 ms.
    fn default() -> Self {
        Integrator::Rk4 { max_step: 5e-4 }
    }
}

impl Integrator {
    /// Checks the options.
    pub fn validate(&self) -> Result<()> {
        match self {
            Integrator::Rk4 { max_step } => {
                if *max_step > 0.0 && max_step.is_finite() {
                    Ok(())
                } else {
                    Err(DynamicsError::InvalidOption {
                        field: "rk4.max_step".into(),
                        reason: format!("{max_step} is not a positive number"),
                    })
                }
            }
            Integrator::DormandPrince(o) => DormandPrince::validate(o),
        }
    }
}
