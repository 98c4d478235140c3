//! Excitation trajectories: finite Fourier series (Swevers, Ganseman, Tükel, De Schutter & Van
//! Brussel 1997, "Optimal robot excitation and identification"),
//!
//!   q_j(t) = q_j0 + Σ_{l=1..L} a_jl/(ω_f·l)·sin(ω_f·l·t) − b_jl/(ω_f·l)·cos(ω_f·l·t),
//!
//! periodic with period T = 2π/ω_f, so that a log can average periods and differentiate
//! without end effects. [`design`] chooses the coefficients that minimise the condition number
//! of the base regressor stacked along one period, within the joints' position, velocity and
//! acceleration limits, by a seeded random search with local refinement (Swevers et al. solve
//! the same problem with a constrained nonlinear optimiser; a search keeps the limits exact and
//! needs no gradient). It does **not** check self-collision or the workspace's obstacles.

use crate::base::BaseParameters;
use crate::error::{IdentError, Result};
use crate::regressor::Regressor;
use nalgebra::DMatrix;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A finite Fourier series per joint.
#[derive(Debug, Clone, PartialEq)]
pub struct FourierTrajectory {
    /// Period T [s].
    pub period: f64,
    /// Offsets q_j0 [rad].
    pub offset: Vec<f64>,
    /// Sine coefficients a_jl [rad/s], joint-major (L per joint).
    pub a: Vec<Vec<f64>>,
    /// Cosine coefficients b_jl [rad/s].
    pub b: Vec<Vec<f64>>,
}

/// (q, q̇, q̈) at one instant.
pub type Sample = (Vec<f64>, Vec<f64>, Vec<f64>);

impl FourierTrajectory {
    /// Number of harmonics L.
    pub fn harmonics(&self) -> usize {
        self.a.first().map_or(0, Vec::len)
    }

    /// q, q̇, q̈ at time `t` (analytic derivatives of the series).
    pub fn at(&self, t: f64) -> Sample {
        let wf = 2.0 * std::f64::consts::PI / self.period;
        let n = self.offset.len();
        let (mut q, mut qd, mut qdd) = (self.offset.clone(), vec![0.0; n], vec![0.0; n]);
        for j in 0..n {
            for l in 0..self.harmonics() {
                let w = wf * (l + 1) as f64;
                let (s, c) = (w * t).sin_cos();
                let (a, b) = (self.a[j][l], self.b[j][l]);
                q[j] += a / w * s - b / w * c;
                qd[j] += a * c + b * s;
                qdd[j] += -a * w * s + b * w * c;
            }
        }
        (q, qd, qdd)
    }

    /// `samples` instants evenly over one period.
    pub fn sampled(&self, samples: usize) -> Vec<Sample> {
        (0..samples)
            .map(|k| self.at(self.period * k as f64 / samples as f64))
            .collect()
    }
}

/// Bounds a trajectory must respect, per joint.
#[derive(Debug, Clone, PartialEq)]
pub struct Bounds {
    /// Position limits [rad] (min, max).
    pub position: Vec<(f64, f64)>,
    /// Speed limit |q̇| [rad/s].
    pub velocity: Vec<f64>,
    /// Acceleration limit |q̈| [rad/s²].
    pub acceleration: Vec<f64>,
}

impl Bounds {
    /// The robot's joint limits (one turn for a continuous joint) with the same speed and
    /// acceleration limits on every joint.
    pub fn uniform(robot: &ftarm_kinematics::Robot, velocity: f64, acceleration: f64) -> Self {
        let joints = robot.chain().joints();
        Self {
            position: joints
                .iter()
                .map(|j| (j.limits.span().min, j.limits.span().max))
                .collect(),
            velocity: vec![velocity; joints.len()],
            acceleration: vec![acceleration; joints.len()],
        }
    }
}

/// The design's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DesignOptions {
    /// Harmonics L.
    pub harmonics: usize,
    /// Period T [s].
    pub period: f64,
    /// Samples of a period the condition number is evaluated on (and the limits checked on).
    pub samples: usize,
    /// Candidates tried (random starts and refinements together).
    pub iterations: usize,
    /// Seed.
    pub seed: u64,
}

impl Default for DesignOptions {
    /// 5 harmonics over 10 s, 200 samples, 2000 candidates, seed 0.
    fn default() -> Self {
        Self {
            harmonics: 5,
            period: 10.0,
            samples: 200,
            iterations: 2000,
            seed: 0,
        }
    }
}

/// A designed excitation.
#[derive(Debug, Clone)]
pub struct Design {
    /// The trajectory.
    pub trajectory: FourierTrajectory,
    /// Condition number of its base regressor over one period.
    pub condition: f64,
}

/// The largest factor ≤ 1 that brings `t`'s amplitudes within `bounds` (the offsets sit at
/// the middle of the position ranges), checked on `samples` instants.
fn fit_within(t: &mut FourierTrajectory, bounds: &Bounds, samples: usize) {
    let path = t.sampled(samples);
    for j in 0..t.offset.len() {
        let (lo, hi) = bounds.position[j];
        let half = 0.5 * (hi - lo);
        let (mut pos, mut vel, mut acc) = (0.0f64, 0.0f64, 0.0f64);
        for (q, qd, qdd) in &path {
            pos = pos.max((q[j] - t.offset[j]).abs());
            vel = vel.max(qd[j].abs());
            acc = acc.max(qdd[j].abs());
        }
        // 5 % margin: the limits are checked on samples, the series is continuous.
        let k = [
            half / pos,
            bounds.velocity[j] / vel,
            bounds.acceleration[j] / acc,
        ]
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(1.0f64, f64::min)
            * 0.95;
        for l in 0..t.harmonics() {
            t.a[j][l] *= k;
            t.b[j][l] *= k;
        }
    }
}

/// Condition number of the base regressor stacked along `t`.
fn condition(reg: &Regressor, base: &BaseParameters, t: &FourierTrajectory, samples: usize) -> f64 {
    let n = reg.dof();
    let mut w = DMatrix::zeros(samples * n, base.rank());
    let mut y = DMatrix::zeros(n, reg.parameters());
    for (k, (q, qd, qdd)) in t.sampled(samples).iter().enumerate() {
        if reg.compute_into(q, qd, qdd, &mut y).is_err() {
            return f64::INFINITY;
        }
        w.view_mut((k * n, 0), (n, base.rank()))
            .copy_from(&base.reduce(&y));
    }
    let sv = w.svd(false, false).singular_values;
    let min = sv.min();
    if min > 0.0 {
        sv.max() / min
    } else {
        f64::INFINITY
    }
}

/// The excitation of least condition number found within `bounds` (module docs).
pub fn design(
    reg: &Regressor,
    base: &BaseParameters,
    bounds: &Bounds,
    opts: &DesignOptions,
) -> Result<Design> {
    let n = reg.dof();
    if opts.harmonics == 0
        || opts.samples * n < base.rank()
        || opts.period.is_nan()
        || opts.period <= 0.0
    {
        return Err(IdentError::Signal {
            reason: format!(
                "an excitation of {} harmonics over {} s sampled {} times cannot excite {} base \
                 parameters",
                opts.harmonics,
                opts.period,
                opts.samples,
                base.rank()
            ),
        });
    }
    let offset: Vec<f64> = bounds
        .position
        .iter()
        .map(|(lo, hi)| 0.5 * (lo + hi))
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let mut best: Option<Design> = None;
    for it in 0..opts.iterations {
        // Half random starts, half perturbations of the best so far.
        let mut t = match (&best, it % 2) {
            (Some(b), 1) => {
                let mut t = b.trajectory.clone();
                let j = rng.random_range(0..n);
                for l in 0..opts.harmonics {
                    t.a[j][l] += rng.random_range(-0.3..0.3) * bounds.velocity[j];
                    t.b[j][l] += rng.random_range(-0.3..0.3) * bounds.velocity[j];
                }
                t
            }
            _ => FourierTrajectory {
                period: opts.period,
                offset: offset.clone(),
                a: (0..n)
                    .map(|j| {
                        (0..opts.harmonics)
                            .map(|_| rng.random_range(-1.0..1.0) * bounds.velocity[j])
                            .collect()
                    })
                    .collect(),
                b: (0..n)
                    .map(|j| {
                        (0..opts.harmonics)
                            .map(|_| rng.random_range(-1.0..1.0) * bounds.velocity[j])
                            .collect()
                    })
                    .collect(),
            },
        };
        fit_within(&mut t, bounds, opts.samples);
        let c = condition(reg, base, &t, opts.samples);
        if best.as_ref().is_none_or(|b| c < b.condition) {
            best = Some(Design {
                trajectory: t,
                condition: c,
            });
        }
    }
    best.filter(|b| b.condition.is_finite())
        .ok_or_else(|| IdentError::Signal {
            reason: "no candidate excitation excites every base parameter".to_owned(),
        })
}
