//! A real task's motion for long fault-free runs: the arm moves between waypoints and holds at
//! each, as a pick-and-place or inspection cycle does, instead of resting at the operating point.
//! A false-alarm rate measured at rest says little about a monitor whose model error grows with
//! the motion; these runs put the motion in.
//!
//! The task starts with a hold at θe; each move goes from the last waypoint to a new one drawn
//! uniformly within ± `amplitude_deg` of θe per joint (kept `LIMIT_MARGIN_RAD` inside the
//! joint's limits), along the minimum-jerk profile s(τ) = 10τ³ − 15τ⁴ + 6τ⁵, τ = (t − t₀)/T
//! (Flash & Hogan, "The coordination of arm movements", *J. Neurosci.* 5(7), 1985), which
//! starts and ends at rest with zero acceleration; durations of moves and holds are drawn
//! uniformly from their ranges. Everything comes from one seed, so a run's task is replayable.
//!
//! ```
//! use ftarm_fdi::task::TaskSpec;
//! let spec = TaskSpec { amplitude_deg: 10.0, move_s: [0.5, 1.0], hold_s: [0.5, 1.0] };
//! spec.validate().unwrap();
//! let q_e = [0.0, 0.5];
//! let lim = [(-3.0, 3.0), (-3.0, 3.0)];
//! let task = spec.draw(7, &q_e, &lim, 20.0);
//! let (mut q, mut qd, mut qdd) = ([0.0; 2], [0.0; 2], [0.0; 2]);
//! task.sample(0.0, &mut q, &mut qd, &mut qdd);
//! assert_eq!(q, q_e); // it starts holding at θe
//! assert!(task.moves() >= 10); // 20 s of moves and holds of at most 2 s together
//! ```

use crate::error::{Result, invalid, non_negative};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// How far inside its limits a waypoint stays [rad] (5°).
pub const LIMIT_MARGIN_RAD: f64 = 5.0 * std::f64::consts::PI / 180.0;

/// The task of a campaign's runs: moves and holds around the operating point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskSpec {
    /// Largest waypoint offset from θe, per joint [deg].
    pub amplitude_deg: f64,
    /// Range of a move's duration [s].
    pub move_s: [f64; 2],
    /// Range of a hold's duration [s].
    pub hold_s: [f64; 2],
}

impl TaskSpec {
    /// Refuses a negative or non-finite amplitude, and duration ranges that are not
    /// `0 < min ≤ max` (a move of zero duration would be a step).
    pub fn validate(&self) -> Result<()> {
        non_negative("task.amplitude_deg", self.amplitude_deg)?;
        if self.amplitude_deg > 180.0 {
            return Err(invalid(
                "task.amplitude_deg",
                format!("{} degrees is more than half a turn", self.amplitude_deg),
            ));
        }
        for (name, [lo, hi]) in [("task.move_s", self.move_s), ("task.hold_s", self.hold_s)] {
            if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi) {
                return Err(invalid(
                    name,
                    format!("[{lo}, {hi}] is not a range 0 < min ≤ max of seconds"),
                ));
            }
        }
        Ok(())
    }

    /// The task of one run over `duration_s`, from `seed`, around `q_e` [rad], with the joints'
    /// `limits` (min, max) [rad] (infinite for a continuous joint).
    pub fn draw(&self, seed: u64, q_e: &[f64], limits: &[(f64, f64)], duration_s: f64) -> Task {
        let n = q_e.len();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let span = |rng: &mut ChaCha8Rng, [lo, hi]: [f64; 2]| {
            if hi > lo {
                rng.random_range(lo..=hi)
            } else {
                lo
            }
        };
        let amp = self.amplitude_deg.to_radians();
        let mut moves = Vec::new();
        let mut from = q_e.to_vec();
        let mut t = span(&mut rng, self.hold_s);
        while t < duration_s {
            let to: Vec<f64> = (0..n)
                .map(|j| {
                    let u: f64 = rng.random_range(-1.0..=1.0);
                    let (lo, hi) = limits.get(j).copied().unwrap_or((f64::MIN, f64::MAX));
                    let (lo, hi) = (lo + LIMIT_MARGIN_RAD, hi - LIMIT_MARGIN_RAD);
                    let w = q_e[j] + amp * u;
                    if lo <= hi { w.clamp(lo, hi) } else { q_e[j] }
                })
                .collect();
            let duration = span(&mut rng, self.move_s);
            moves.push(Move {
                start: t,
                duration,
                from: std::mem::replace(&mut from, to.clone()),
                to,
            });
            t += duration + span(&mut rng, self.hold_s);
        }
        Task {
            q_e: q_e.to_vec(),
            moves,
        }
    }
}

/// One minimum-jerk move.
#[derive(Debug, Clone, PartialEq)]
struct Move {
    start: f64,
    duration: f64,
    from: Vec<f64>,
    to: Vec<f64>,
}

/// A drawn task: the reference θr(t), θ̇r(t), θ̈r(t) of every joint.
#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    q_e: Vec<f64>,
    moves: Vec<Move>,
}

impl Task {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.q_e.len()
    }

    /// Number of moves.
    pub fn moves(&self) -> usize {
        self.moves.len()
    }

    /// Total time spent moving [s] (the rest of the run is holds).
    pub fn moving_s(&self) -> f64 {
        self.moves.iter().map(|m| m.duration).sum()
    }

    /// The reference at time `t` [s] into `q` [rad], `qd` [rad/s], `qdd` [rad/s²] (each of
    /// the task's n joints).
    pub fn sample(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        // The last move started at or before t (the moves are in time order).
        let k = self.moves.partition_point(|m| m.start <= t);
        let Some(m) = k.checked_sub(1).map(|k| &self.moves[k]) else {
            q.copy_from_slice(&self.q_e);
            qd.fill(0.0);
            qdd.fill(0.0);
            return;
        };
        let tau = ((t - m.start) / m.duration).min(1.0);
        // s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ and its derivatives with respect to t.
        let (t2, t3) = (tau * tau, tau * tau * tau);
        let s = t3 * (10.0 - 15.0 * tau + 6.0 * t2);
        let ds = 30.0 * t2 * (1.0 - tau) * (1.0 - tau) / m.duration;
        let dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (m.duration * m.duration);
        for j in 0..q.len() {
            let d = m.to[j] - m.from[j];
            q[j] = m.from[j] + s * d;
            qd[j] = ds * d;
            qdd[j] = dds * d;
        }
    }
}
