//! Joint-space rest-to-rest trajectories with velocity and acceleration limits, all joints
//! synchronised to finish together (Biagiotti & Melchiorri 2008, ch. 2–3; Siciliano et al.
//! 2009, §4.2):
//!
//! * **quintic**: `q(t) = q0 + Δ·s(τ)`, `s = 10τ³ − 15τ⁴ + 6τ⁵`, `τ = t/T` — zero velocity and
//!   acceleration at both ends; peak speed `15|Δ|/(8T)` at τ = ½, peak acceleration
//!   `10|Δ|/(√3·T²)` at τ = ½ ∓ √3/6, so the shortest duration meeting joint j's limits is
//!   `T_j = max(15|Δ_j|/(8 v_j), √(10|Δ_j|/(√3 a_j)))`;
//! * **trapezoidal** velocity: accelerate at `a_j`, cruise, decelerate. The time-optimal
//!   duration of joint j is `|Δ|/v + v/a` when `|Δ| ≥ v²/a` (reaching the cruise speed), else
//!   `2√(|Δ|/a)` (triangular). Every joint is then slowed to the common `T = max_j T_j` by
//!   lowering its cruise speed to `v_c = (aT − √(a²T² − 4a|Δ|))/2`, which keeps `a_j` and
//!   stays below `v_j`.
//!
//! The locked joint of a reduced arm simply has Δ = 0 (it stays where the brake holds it).

use crate::error::{AccommodationError, Result};
use serde::{Deserialize, Serialize};

/// The velocity profile.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Profile {
    /// Quintic polynomial (smooth acceleration).
    #[default]
    Quintic,
    /// Trapezoidal velocity (bang–coast–bang acceleration).
    Trapezoidal,
}

/// Per-joint limits of a trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryLimits {
    /// Largest speed of each joint [rad/s].
    pub velocity: Vec<f64>,
    /// Largest acceleration of each joint [rad/s²].
    pub acceleration: Vec<f64>,
}

impl TrajectoryLimits {
    /// The same limits on all `n` joints.
    pub fn uniform(n: usize, velocity: f64, acceleration: f64) -> Self {
        Self {
            velocity: vec![velocity; n],
            acceleration: vec![acceleration; n],
        }
    }
}

/// One joint's trapezoid: cruise speed and acceleration time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct Trapezoid {
    /// Signed cruise speed [rad/s].
    v: f64,
    /// Signed acceleration [rad/s²].
    a: f64,
    /// Acceleration (and deceleration) time [s].
    ta: f64,
}

/// A planned rest-to-rest joint trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointTrajectory {
    /// Start [rad].
    pub q0: Vec<f64>,
    /// End [rad].
    pub q1: Vec<f64>,
    /// Duration T [s].
    pub duration: f64,
    /// The profile.
    pub profile: Profile,
    trapezoids: Vec<Trapezoid>,
}

/// Position, speed and acceleration at one instant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryPoint {
    /// Joint angles [rad].
    pub q: Vec<f64>,
    /// Joint speeds [rad/s].
    pub qd: Vec<f64>,
    /// Joint accelerations [rad/s²].
    pub qdd: Vec<f64>,
}

impl JointTrajectory {
    /// Plans the shortest synchronised trajectory from `q0` to `q1` within `limits`.
    /// Panics if the lengths differ (API misuse); errors on non-finite positions or limits that
    /// are not positive.
    #[track_caller]
    pub fn plan(
        q0: &[f64],
        q1: &[f64],
        limits: &TrajectoryLimits,
        profile: Profile,
    ) -> Result<Self> {
        let n = q0.len();
        assert_eq!(q1.len(), n, "q1 has the wrong length");
        assert_eq!(
            limits.velocity.len(),
            n,
            "velocity limits have the wrong length"
        );
        assert_eq!(
            limits.acceleration.len(),
            n,
            "acceleration limits have the wrong length"
        );
        check_inputs(q0, q1, limits)?;
        let mut t: f64 = 0.0;
        for j in 0..n {
            let d = (q1[j] - q0[j]).abs();
            let (v, a) = (limits.velocity[j], limits.acceleration[j]);
            let tj = match profile {
                Profile::Quintic => {
                    (15.0 * d / (8.0 * v)).max((10.0 * d / (3f64.sqrt() * a)).sqrt())
                }
                Profile::Trapezoidal => {
                    if d >= v * v / a {
                        d / v + v / a
                    } else {
                        2.0 * (d / a).sqrt()
                    }
                }
            };
            t = t.max(tj);
        }
        let trapezoids = (0..n)
            .map(|j| {
                let delta = q1[j] - q0[j];
                let d = delta.abs();
                if d == 0.0 || t == 0.0 {
                    return Trapezoid {
                        v: 0.0,
                        a: 0.0,
                        ta: 0.0,
                    };
                }
                let a = limits.acceleration[j];
                let disc = (a * a * t * t - 4.0 * a * d).max(0.0);
                let vc = 0.5 * (a * t - disc.sqrt());
                Trapezoid {
                    v: vc * delta.signum(),
                    a: a * delta.signum(),
                    ta: vc / a,
                }
            })
            .collect();
        Ok(Self {
            q0: q0.to_vec(),
            q1: q1.to_vec(),
            duration: t,
            profile,
            trapezoids,
        })
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.q0.len()
    }

    /// Position, speed, acceleration at time `t` [s] from the start (held at the ends outside
    /// [0, T]), written into the slices. Panics on wrong lengths.
    #[track_caller]
    pub fn sample_into(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        let n = self.dof();
        assert!(
            q.len() == n && qd.len() == n && qdd.len() == n,
            "wrong lengths"
        );
        let tt = self.duration;
        if t <= 0.0 || tt == 0.0 {
            q.copy_from_slice(&self.q0);
            qd.fill(0.0);
            qdd.fill(0.0);
            if tt == 0.0 && t > 0.0 {
                q.copy_from_slice(&self.q1);
            }
            return;
        }
        if t >= tt {
            q.copy_from_slice(&self.q1);
            qd.fill(0.0);
            qdd.fill(0.0);
            return;
        }
        match self.profile {
            Profile::Quintic => {
                let s = t / tt;
                let (s2, s3) = (s * s, s * s * s);
                let pos = 10.0 * s3 - 15.0 * s3 * s + 6.0 * s3 * s2;
                let vel = (30.0 * s2 - 60.0 * s3 + 30.0 * s2 * s2) / tt;
                let acc = (60.0 * s - 180.0 * s2 + 120.0 * s3) / (tt * tt);
                for j in 0..n {
                    let d = self.q1[j] - self.q0[j];
                    q[j] = self.q0[j] + d * pos;
                    qd[j] = d * vel;
                    qdd[j] = d * acc;
                }
            }
            Profile::Trapezoidal => {
                for j in 0..n {
                    let tz = self.trapezoids[j];
                    if tz.a == 0.0 {
                        q[j] = self.q0[j];
                        qd[j] = 0.0;
                        qdd[j] = 0.0;
                        continue;
                    }
                    if t < tz.ta {
                        q[j] = self.q0[j] + 0.5 * tz.a * t * t;
                        qd[j] = tz.a * t;
                        qdd[j] = tz.a;
                    } else if t <= tt - tz.ta {
                        q[j] = self.q0[j] + 0.5 * tz.a * tz.ta * tz.ta + tz.v * (t - tz.ta);
                        qd[j] = tz.v;
                        qdd[j] = 0.0;
                    } else {
                        let r = tt - t;
                        q[j] = self.q1[j] - 0.5 * tz.a * r * r;
                        qd[j] = tz.a * r;
                        qdd[j] = -tz.a;
                    }
                }
            }
        }
    }

    /// Position, speed, acceleration at time `t` [s].
    pub fn sample(&self, t: f64) -> TrajectoryPoint {
        let n = self.dof();
        let mut p = TrajectoryPoint {
            q: vec![0.0; n],
            qd: vec![0.0; n],
            qdd: vec![0.0; n],
        };
        self.sample_into(t, &mut p.q, &mut p.qd, &mut p.qdd);
        p
    }

    /// Peak speed of each joint [rad/s] (analytic).
    pub fn peak_velocity(&self) -> Vec<f64> {
        (0..self.dof())
            .map(|j| {
                let d = (self.q1[j] - self.q0[j]).abs();
                if self.duration == 0.0 {
                    return 0.0;
                }
                match self.profile {
                    Profile::Quintic => 15.0 * d / (8.0 * self.duration),
                    Profile::Trapezoidal => self.trapezoids[j].v.abs(),
                }
            })
            .collect()
    }

    /// Peak acceleration of each joint [rad/s²] (analytic).
    pub fn peak_acceleration(&self) -> Vec<f64> {
        (0..self.dof())
            .map(|j| {
                let d = (self.q1[j] - self.q0[j]).abs();
                if self.duration == 0.0 {
                    return 0.0;
                }
                match self.profile {
                    Profile::Quintic => 10.0 * d / (3f64.sqrt() * self.duration * self.duration),
                    Profile::Trapezoidal => self.trapezoids[j].a.abs(),
                }
            })
            .collect()
    }
}

/// Each joint's limits are positive and finite, and its ends finite.
fn check_inputs(q0: &[f64], q1: &[f64], limits: &TrajectoryLimits) -> Result<()> {
    let n = q0.len();
    for j in 0..n {
        for (what, v) in [
            ("velocity", limits.velocity[j]),
            ("acceleration", limits.acceleration[j]),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(AccommodationError::InvalidTrajectoryLimit {
                    joint: j,
                    what: what.into(),
                    value: v,
                });
            }
        }
        for (what, v) in [("trajectory start", q0[j]), ("trajectory end", q1[j])] {
            if !v.is_finite() {
                return Err(AccommodationError::InvalidInput {
                    what: format!("{what}, joint {}", j + 1),
                    value: v,
                });
            }
        }
    }
    Ok(())
}
