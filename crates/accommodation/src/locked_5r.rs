//! Closed-form locked-joint inverse kinematics of the paper's 5R arm, derived from eq. 8.
//!
//! Eq. 8 puts the arm in the vertical plane at azimuth θ1. In that plane, with the radial
//! coordinate `r = Px cosθ1 + Py sinθ1` and the height `h = Pz − R1` taken as a complex number
//! `r + i h`, the tool point is
//!
//! ```text
//! T(θ2, θ3, θ4) = D3 e^{iθ2} + D4 e^{i(θ2+θ3)} + R5 e^{i(θ234 − π/2)},   θ234 = θ2 + θ3 + θ4,
//! ```
//!
//! the off-plane component `−Px sinθ1 + Py cosθ1` is zero, the approach vector `a` has pitch
//! θ234 in the plane, and θ5 turns `s`, `n` about `a` (the yaw). (The paper's §5.1 formula for
//! θ3 locked at 0 takes `B4 = Px − R5 cosθ1 sinθ24 − D3`, whose `−D3` term does not follow from
//! eq. 8 — paper-notes #7; the expressions here are re-derived from eq. 8.)
//!
//! With one of joints 2, 3, 4 locked at `c` the planar part has two free joints:
//!
//! * **orientation first** fixes θ234 = pitch (and θ5 = yaw, θ1 = atan2(Py, Px)), which leaves one
//!   free angle `t` carrying the wrist `W = (r, h) − R5 e^{i(pitch − π/2)}` on a circle; the
//!   nearest point is the angle pointing at `W`, clamped to the interval the two joints' limits
//!   allow. For joint 3 locked: `θ2 = atan2(W_h, W_r) − atan2(D4 sin c, D3 + D4 cos c)`,
//!   `θ4 = pitch − c − θ2`, position error `| |W| − |D3 + D4 e^{ic}| |`. At the paper's
//!   operating point this is θ ≈ (60°, 18.3°, 0°, −8.3°, 0°) with ≈ 5.1 cm of error — the
//!   paper's (60°, 18°, 0°, −8°, 0°) to its rounding (paper-notes #6).
//! * **position first** is a planar two-link problem `T = B + e^{i(κ+γa)}(u + e^{iγb} w)`:
//!   exact solutions (two branches, law of cosines), and, when none lies within the limits, the
//!   minimum of the distance over the rectangle of joint limits, found among its stationary
//!   points: the stretched/folded configurations, each edge (one joint on a limit, the other
//!   pointing at the target, clamped), and the corners. At the paper's case both exact branches
//!   violate joint 4's limits (θ4 ≈ −38.4° or ≈ 218.4°), and the optimum puts θ4 on −35° with
//!   θ2 ≈ 16.6°, leaving ≈ 5.1 mm.
//!
//! θ1 is taken as atan2(Py, Px) + kπ within its limits, or a limit (the minimiser of the distance
//! from P to the swept plane over θ1), so for joints 2–4 the result is the global lexicographic
//! optimum within the limits; with joint 1 or 5 locked the planar part is redundant, and the
//! closed form only gives a good start (§4.1's solution in the locked plane or with the locked
//! yaw), marked `optimal = false`.

use crate::angle::{clamp_on_circle, lex_better, representative_in};
use crate::error::{AccommodationError, Result};
use crate::task::{Lock, Priority, Target, eq8_rotation, pitch_yaw_of};
use ftarm_kinematics::{Chain, Limits};
use nalgebra::{Complex, Isometry3, Translation3, Vector3};
use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// The 5R arm of eq. 8: lengths and limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arm5R {
    /// R1: height of the shoulder above the base [m].
    pub r1: f64,
    /// D3: upper arm [m].
    pub d3: f64,
    /// D4: forearm [m].
    pub d4: f64,
    /// R5: wrist to tool [m].
    pub r5: f64,
    /// Limits of joints 1…5 [rad].
    pub limits: [Limits; 5],
}

/// A closed-form locked-joint solution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ClosedForm {
    /// All five joint angles, the locked one included [rad].
    pub q: [f64; 5],
    /// Position error [m].
    pub position_error: f64,
    /// Orientation error [rad].
    pub orientation_error: f64,
    /// Whether the closed form is the proven lexicographic optimum within the limits (joints
    /// 2–4 locked) or only a start for the numeric solver (joints 1, 5 locked).
    pub optimal: bool,
}

impl Arm5R {
    /// Recognises the 5R structure of eq. 8 in a chain: reads R1, D3, D4, R5 from four
    /// configurations, then checks eq. 8 against the chain's forward kinematics at a set of
    /// fixed configurations (position to 1e-9 m, rotation to 1e-9 rad).
    pub fn from_chain(chain: &Chain) -> Result<Self> {
        if chain.dof() != 5 {
            return Err(AccommodationError::NotApplicable {
                reason: format!("eq. 8 is a 5-joint arm, this chain has {}", chain.dof()),
            });
        }
        let p = |q: [f64; 5]| chain.forward_unchecked(&q).translation.vector;
        let h = FRAC_PI_2;
        // Eq. 8 at q = 0: P = (D3 + D4, 0, R1 − R5); at θ4 = 90°: (R5 + D3 + D4, 0, R1);
        // at θ3 = 90°: (R5 + D3, 0, R1 + D4).
        let p0 = p([0.0; 5]);
        let p4 = p([0.0, 0.0, 0.0, h, 0.0]);
        let p3 = p([0.0, 0.0, h, 0.0, 0.0]);
        let r5 = p4.x - p0.x;
        let r1 = p4.z;
        let d4 = p3.z - r1;
        let d3 = p3.x - r5;
        let mut limits = [Limits { min: 0.0, max: 0.0 }; 5];
        for (l, j) in limits.iter_mut().zip(chain.joints()) {
            *l = j.limits;
        }
        let arm = Self {
            r1,
            d3,
            d4,
            r5,
            limits,
        };
        if !(d3 > 0.0 && d4 > 0.0 && r5 >= 0.0 && r1.is_finite()) {
            return Err(AccommodationError::NotApplicable {
                reason: format!("lengths D3 = {d3}, D4 = {d4}, R5 = {r5} do not fit eq. 8"),
            });
        }
        // Fixed, irregular check configurations [rad].
        const CHECKS: [[f64; 5]; 6] = [
            [0.3, -0.7, 1.1, 0.4, -2.0],
            [1.9, 0.2, -0.5, 2.3, 0.8],
            [-2.5, 1.3, 0.9, -1.7, 3.0],
            [1.04, -0.0698, 0.77, -0.5411, 0.0],
            [0.1, 2.9, -2.8, 0.05, -0.6],
            [-1.2, -1.4, 2.2, 1.6, 1.4],
        ];
        for q in CHECKS {
            let x = chain.forward_unchecked(&q);
            let y = arm.pose(&q);
            let dp = (x.translation.vector - y.translation.vector).norm();
            let dr = x.rotation.angle_to(&y.rotation);
            if !(dp < 1e-9 && dr < 1e-9) {
                return Err(AccommodationError::NotApplicable {
                    reason: format!(
                        "the chain's forward kinematics differs from eq. 8 by {dp:.3e} m, \
                         {dr:.3e} rad"
                    ),
                });
            }
        }
        Ok(arm)
    }

    /// Tool pose by eq. 8 (`s, n, a, P`).
    pub fn pose(&self, q: &[f64; 5]) -> Isometry3<f64> {
        let [t1, t2, t3, t4, t5] = *q;
        let t23 = t2 + t3;
        let t234 = t23 + t4;
        let radial = self.r5 * t234.sin() + self.d3 * t2.cos() + self.d4 * t23.cos();
        let p = Vector3::new(
            radial * t1.cos(),
            radial * t1.sin(),
            -self.r5 * t234.cos() + self.d3 * t2.sin() + self.d4 * t23.sin() + self.r1,
        );
        Isometry3::from_parts(Translation3::from(p), eq8_rotation(t1, t234, t5))
    }

    /// The locked-joint solution for `target` with joint `lock.joint` held at `lock.angle`,
    /// under `priority` ([`Priority::Pose`] is solved as position first; whether the pose is
    /// met is for the caller to judge from the errors). See the module docs for the derivation.
    pub fn solve_locked(
        &self,
        target: &Target,
        lock: Lock,
        priority: Priority,
    ) -> Result<ClosedForm> {
        target.validate()?;
        lock.check(5, |j| self.limits[j])?;
        let orientation_first = priority == Priority::OrientationFirst;
        let p = target.position;
        let mut theta1s: Vec<f64> = Vec::new();
        if lock.joint == 0 {
            theta1s.push(lock.angle);
        } else {
            let l1 = self.limits[0];
            let alpha = if p.x == 0.0 && p.y == 0.0 {
                0.0
            } else {
                p.y.atan2(p.x)
            };
            for k in -3..=3 {
                let t = alpha + f64::from(k) * PI;
                if l1.contains(t) {
                    theta1s.push(t);
                }
            }
            theta1s.push(l1.min);
            theta1s.push(l1.max);
        }
        let mut best: Option<ClosedForm> = None;
        for &t1 in &theta1s {
            let (s1, c1) = t1.sin_cos();
            let w = Complex::new(p.x * c1 + p.y * s1, p.z - self.r1);
            let (pitch, yaw) = pitch_yaw_of(&target.orientation, t1);
            let t5 = if lock.joint == 4 {
                lock.angle
            } else {
                clamp_on_circle(yaw, self.limits[4].min, self.limits[4].max)
            };
            let planar = match (lock.joint, orientation_first) {
                (1..=3, false) => self.planar_position_first(lock.joint - 1, lock.angle, w),
                (1..=3, true) => {
                    self.planar_orientation_first(lock.joint - 1, lock.angle, w, pitch)
                }
                _ => self.planar_free_seed(w, pitch),
            };
            for t in planar {
                let q = [t1, t[0], t[1], t[2], t5];
                let x = self.pose(&q);
                let ep = target.position_error(&x);
                let eo = target.orientation_error(&x);
                let cand = ClosedForm {
                    q,
                    position_error: ep,
                    orientation_error: eo,
                    optimal: (1..=3).contains(&lock.joint),
                };
                let better = match &best {
                    None => true,
                    Some(b) if orientation_first => {
                        lex_better(eo, ep, b.orientation_error, b.position_error, 1e-12, 1e-12)
                    }
                    Some(b) => {
                        lex_better(ep, eo, b.position_error, b.orientation_error, 1e-12, 1e-12)
                    }
                };
                if better {
                    best = Some(cand);
                }
            }
        }
        best.ok_or_else(|| AccommodationError::NotApplicable {
            reason: "no configuration within the limits".into(),
        })
    }

    /// Planar limits of joints 2, 3, 4.
    fn planar_limits(&self) -> [Limits; 3] {
        [self.limits[1], self.limits[2], self.limits[3]]
    }

    /// Position first with planar joint `k` (0 = joint 2) locked at `c`: every stationary point
    /// of the distance over the limit rectangle of the two free joints (module docs).
    fn planar_position_first(&self, k: usize, c: f64, target: Complex<f64>) -> Vec<[f64; 3]> {
        let (kappa, base, u, w, ia, ib) = self.planar_bodies(k, c);
        let cis = |a: f64| Complex::from_polar(1.0, a);
        let lim = self.planar_limits();
        let (la, lb) = (lim[ia], lim[ib]);
        let v = target - base;
        let arg = |z: Complex<f64>| if z.norm() == 0.0 { 0.0 } else { z.arg() };
        // γa pointing the body u + e^{iγb} w at v.
        let aim_a = |gb: f64| arg(v) - arg(u + cis(gb) * w) - kappa;
        // γb pointing w at v seen from the second joint.
        let aim_b = |ga: f64| arg(cis(-(kappa + ga)) * v - u) - arg(w);
        let mut raw: Vec<(f64, f64, bool)> = Vec::new(); // (γa, γb, must already be inside)
        let m = (u.conj() * w).norm();
        let mu = arg(u.conj() * w);
        let mut gbs = vec![-mu, PI - mu];
        if m > 0.0 {
            let cosg = (v.norm_sqr() - u.norm_sqr() - w.norm_sqr()) / (2.0 * m);
            if cosg.abs() <= 1.0 {
                let g = cosg.acos();
                gbs.push(g - mu);
                gbs.push(-g - mu);
            }
        }
        for gb in gbs {
            raw.push((aim_a(gb), gb, true));
        }
        for gb in [lb.min, lb.max] {
            raw.push((clamp_on_circle(aim_a(gb), la.min, la.max), gb, false));
        }
        for ga in [la.min, la.max] {
            raw.push((ga, clamp_on_circle(aim_b(ga), lb.min, lb.max), false));
        }
        for ga in [la.min, la.max] {
            for gb in [lb.min, lb.max] {
                raw.push((ga, gb, false));
            }
        }
        let mut out = Vec::new();
        for (ga, gb, interior) in raw {
            let (ga, gb) = if interior {
                match (
                    representative_in(ga, la.min, la.max),
                    representative_in(gb, lb.min, lb.max),
                ) {
                    (Some(a), Some(b)) => (a, b),
                    _ => continue,
                }
            } else {
                (ga, gb)
            };
            let mut t = [0.0; 3];
            t[k] = c;
            t[ia] = ga;
            t[ib] = gb;
            out.push(t);
        }
        out
    }

    /// The planar sub-chain with joint `k` locked at `c`, as seen by the two free joints a, b
    /// (indices `ia`, `ib`): the offset κ of a's angle, the fixed base point, and the two
    /// bodies u (from a to b) and w (from b to the wrist), in the arm plane as complex numbers.
    #[allow(clippy::type_complexity)]
    fn planar_bodies(
        &self,
        k: usize,
        c: f64,
    ) -> (f64, Complex<f64>, Complex<f64>, Complex<f64>, usize, usize) {
        let i = Complex::new(0.0, 1.0);
        let cis = |a: f64| Complex::from_polar(1.0, a);
        match k {
            0 => (
                c,
                self.d3 * cis(c),
                Complex::new(self.d4, 0.0),
                -i * self.r5,
                1,
                2,
            ),
            1 => (
                0.0,
                Complex::new(0.0, 0.0),
                self.d3 + self.d4 * cis(c),
                self.r5 * cis(c - FRAC_PI_2),
                0,
                2,
            ),
            _ => (
                0.0,
                Complex::new(0.0, 0.0),
                Complex::new(self.d3, 0.0),
                self.d4 + self.r5 * cis(c - FRAC_PI_2),
                0,
                1,
            ),
        }
    }

    /// Orientation first with planar joint `k` locked at `c`: θ234 = pitch (or the nearest pitch
    /// the limits allow), one free angle pointing the wrist at its target, clamped.
    fn planar_orientation_first(
        &self,
        k: usize,
        c: f64,
        target: Complex<f64>,
        pitch: f64,
    ) -> Vec<[f64; 3]> {
        let cis = |a: f64| Complex::from_polar(1.0, a);
        let lim = self.planar_limits();
        let free: [usize; 2] = match k {
            0 => [1, 2],
            1 => [0, 2],
            _ => [0, 1],
        };
        let (fa, fb) = (lim[free[0]], lim[free[1]]);
        // θ234 = c + θa + θb ranges over c + [lo_a + lo_b, hi_a + hi_b].
        let (plo, phi) = (c + fa.min + fb.min, c + fa.max + fb.max);
        let mut pitches: Vec<f64> = (-2..=2)
            .map(|k| pitch + f64::from(k) * TAU)
            .filter(|p| *p >= plo && *p <= phi)
            .collect();
        if pitches.is_empty() {
            pitches.push(clamp_on_circle(pitch, plo, phi));
        }
        let arg = |z: Complex<f64>| if z.norm() == 0.0 { 0.0 } else { z.arg() };
        let mut out = Vec::new();
        for ps in pitches {
            let wrist = target - self.r5 * cis(ps - FRAC_PI_2);
            // Free angle t = θa; θb = ps − c − t.
            let t_star = match k {
                0 => arg(wrist - self.d3 * cis(c)) - c,
                1 => arg(wrist) - arg(self.d3 + self.d4 * cis(c)),
                _ => arg(wrist - self.d4 * cis(ps - c)),
            };
            let lo = fa.min.max(ps - c - fb.max);
            let hi = fa.max.min(ps - c - fb.min);
            let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, hi) };
            let t = clamp_on_circle(t_star, lo, hi);
            let mut th = [0.0; 3];
            th[k] = c;
            th[free[0]] = t;
            th[free[1]] = (ps - c - t).clamp(fb.min, fb.max);
            out.push(th);
        }
        out
    }

    /// §4.1's closed form in the plane (pitch held, both elbow branches), clamped into the
    /// limits: a start for the numeric solver when joint 1 or 5 is locked.
    fn planar_free_seed(&self, target: Complex<f64>, pitch: f64) -> Vec<[f64; 3]> {
        let cis = |a: f64| Complex::from_polar(1.0, a);
        let lim = self.planar_limits();
        let wrist = target - self.r5 * cis(pitch - FRAC_PI_2);
        let cos3 = ((wrist.norm_sqr() - self.d3 * self.d3 - self.d4 * self.d4)
            / (2.0 * self.d3 * self.d4))
            .clamp(-1.0, 1.0);
        let mut out = Vec::new();
        for sign in [1.0, -1.0] {
            let t3 = sign * cos3.acos();
            let t2 = wrist.arg() - (self.d3 + self.d4 * cis(t3)).arg();
            let t4 = pitch - t2 - t3;
            out.push([
                clamp_on_circle(t2, lim[0].min, lim[0].max),
                clamp_on_circle(t3, lim[1].min, lim[1].max),
                clamp_on_circle(t4, lim[2].min, lim[2].max),
            ]);
        }
        out
    }
}
