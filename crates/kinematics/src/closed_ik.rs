//! Closed-form inverse kinematics of the paper's 5R arm (§4.1), derived from eq. 8.
//!
//! Input: the tool position P, the pitch θ234 = θ2 + θ3 + θ4 and the yaw θ5 ([`Sirts5r::ik`]),
//! or a full tool pose ([`Sirts5r::ik_pose`]). Output: every solution, each flagged
//! within/outside the joint limits (eq. 7).
//!
//! Derivation (docs/kinematics.md has it in full). Eq. 8 gives
//! `Px sin θ1 − Py cos θ1 = 0`, so θ1 = atan2(Py, Px) or θ1 + 180° (the arm reaching back over
//! the base). Along the radial direction ρ = Px cos θ1 + Py sin θ1 and the vertical,
//!
//! ```text
//! Z2 = ρ − R5 sin θ234       = D3 cos θ2 + D4 cos θ23
//! Z1 = Pz − R1 + R5 cos θ234 = D3 sin θ2 + D4 sin θ23
//! ```
//!
//! so cos θ3 = (Z1² + Z2² − D3² − D4²) / (2 D3 D4) (both elbow branches ±acos), and with
//! B1 = D3 + D4 cos θ3, B2 = D4 sin θ3: sin θ2 = (Z1 B1 − Z2 B2)/(B1² + B2²),
//! cos θ2 = (Z1 B2 + Z2 B1)/(B1² + B2²) — the paper's printed formulas, which agree with eq. 8;
//! only its arctan of the ratio loses the quadrant, so θ2 = atan2. θ4 = θ234 − θ2 − θ3.
//!
//! The base flipped by 180° reaches the same tool pose with the pitch negated and the yaw
//! turned by 180°: from eq. 8, a(θ1 + π, −θ234) = a(θ1, θ234), and s, n agree when θ5 → θ5 + π.
//! [`Sirts5r::ik`] describes the target with θ1 = atan2(Py, Px) (the paper's choice), so on the
//! flipped branch the solution's own θ234 is the negated pitch.

use crate::error::{KinematicsError, Result};
use crate::sirts5r::{SIRTS_DOF, Sirts5r};
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use std::f64::consts::PI;

/// Tolerances of the closed-form IK.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosedIkOptions {
    /// Distance from the base axis below which the position does not determine θ1 [m].
    /// Default 1e-12.
    pub axis_tolerance: f64,
    /// Largest position error [m] a solution may have, and how far the wrist centre may lie
    /// outside the annulus [|D3 − D4|, D3 + D4] and still count as reachable (then clamped
    /// onto it). Default 1e-9.
    pub position_tolerance: f64,
    /// Largest orientation error [rad] a full target pose may have from the orientations the
    /// arm can take at that position ([`Sirts5r::ik_pose`]). Default 1e-9.
    pub orientation_tolerance: f64,
}

impl Default for ClosedIkOptions {
    fn default() -> Self {
        Self {
            axis_tolerance: 1e-12,
            position_tolerance: 1e-9,
            orientation_tolerance: 1e-9,
        }
    }
}

/// Which way the base turns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Base {
    /// θ1 = atan2(Py, Px): the arm faces the target (the paper's choice).
    Front,
    /// θ1 = atan2(Py, Px) + 180°: the arm reaches back over the base.
    Back,
}

/// Where the elbow sits relative to the line from the shoulder (joint 2) to the wrist (joint 4),
/// seen in the world's vertical direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Elbow {
    /// Above the shoulder–wrist line.
    Up,
    /// Below it (the paper's θe, θ3 = 45° facing the target, is elbow down).
    Down,
    /// On the line (θ3 = 0 or 180°): both branches coincide.
    Straight,
}

/// One closed-form solution.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedIkSolution {
    /// Joint angles θ1…θ5 [rad]. Each is the 2π-equivalent inside its limits when there is one,
    /// otherwise wrapped into (−π, π].
    pub q: [f64; SIRTS_DOF],
    /// Base branch.
    pub base: Base,
    /// Elbow branch.
    pub elbow: Elbow,
    /// Whether θ3 ≥ 0 (the paper keeps θ3 = +acos(A/B)).
    pub theta3_positive: bool,
    /// The paper's choice: base [`Base::Front`] and θ3 ≥ 0.
    pub paper_choice: bool,
    /// Whether every angle lies inside its limits (eq. 7, closed).
    pub within_limits: bool,
    /// The joints (0-based) outside their limits.
    pub violations: Vec<usize>,
    /// Distance between eq. 8 at `q` and the target position [m] (rounding only).
    pub position_error: f64,
    /// Rotation angle between eq. 8 at `q` and the target orientation [rad] (rounding only).
    pub orientation_error: f64,
}

/// All closed-form solutions for one target.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedIkSolutions {
    /// The solutions: base front then back, θ3 ≥ 0 first within each.
    pub solutions: Vec<ClosedIkSolution>,
    /// The target pose solved for.
    pub target: Isometry3<f64>,
    /// True when neither the position nor the approach vector fixes θ1 (both on the base axis):
    /// then every θ1 works with a matching θ5, and the solutions use θ1 = 0.
    pub theta1_free: bool,
}

impl ClosedIkSolutions {
    /// The paper's solution (base front, θ3 ≥ 0), within limits or not.
    pub fn paper_choice(&self) -> Option<&ClosedIkSolution> {
        self.solutions.iter().find(|s| s.paper_choice)
    }

    /// The solutions inside the joint limits.
    pub fn within_limits(&self) -> impl Iterator<Item = &ClosedIkSolution> {
        self.solutions.iter().filter(|s| s.within_limits)
    }
}

impl Sirts5r {
    /// The tool pose that position `p` [m], pitch θ234 and yaw θ5 [rad] describe through eq. 8,
    /// with θ1 = atan2(Py, Px) (θ1 = 0 when P is on the base axis).
    pub fn target_pose(&self, p: &Vector3<f64>, pitch: f64, yaw: f64) -> Isometry3<f64> {
        let theta1 = if p.x.hypot(p.y) > 0.0 {
            p.y.atan2(p.x)
        } else {
            0.0
        };
        pose(p, &Self::rotation(theta1, pitch, yaw))
    }

    /// §4.1: every solution for tool position `p` [m], pitch θ234 and yaw θ5 [rad] (the target
    /// pose of [`Sirts5r::target_pose`]), with the default [`ClosedIkOptions`].
    ///
    /// Errors: [`KinematicsError::Unreachable`] with the distance of the wrist centre outside
    /// the annulus [|D3 − D4|, D3 + D4] when the position cannot be reached with that
    /// orientation; [`KinematicsError::InvalidTarget`] when an input is not finite.
    pub fn ik(&self, p: &Vector3<f64>, pitch: f64, yaw: f64) -> Result<ClosedIkSolutions> {
        if !(p.iter().all(|v| v.is_finite()) && pitch.is_finite() && yaw.is_finite()) {
            return Err(non_finite_target());
        }
        self.ik_pose(&self.target_pose(p, pitch, yaw))
    }

    /// Every solution reaching the full tool pose `x_0e`, with the default options.
    pub fn ik_pose(&self, x_0e: &Isometry3<f64>) -> Result<ClosedIkSolutions> {
        self.ik_pose_with(x_0e, &ClosedIkOptions::default())
    }

    /// Every solution reaching the full tool pose `x_0e`. A 5-joint arm cannot take every
    /// orientation: when the pose's approach vector does not lie in the vertical plane through
    /// P (or the rotation about it does not match), the error is
    /// [`KinematicsError::Unreachable`] with the orientation error that remains.
    pub fn ik_pose_with(
        &self,
        x_0e: &Isometry3<f64>,
        opts: &ClosedIkOptions,
    ) -> Result<ClosedIkSolutions> {
        let p = x_0e.translation.vector;
        let r = x_0e.rotation.to_rotation_matrix().into_inner();
        if !(p.iter().all(|v| v.is_finite()) && r.iter().all(|v| v.is_finite())) {
            return Err(non_finite_target());
        }
        let a = r.column(2).into_owned();
        let mut theta1_free = false;
        let theta1 = if p.x.hypot(p.y) > opts.axis_tolerance {
            p.y.atan2(p.x)
        } else if a.x.hypot(a.y) > opts.axis_tolerance {
            a.y.atan2(a.x)
        } else {
            theta1_free = true;
            0.0
        };
        let mut solutions = Vec::with_capacity(4);
        for (base, t1) in [(Base::Front, theta1), (Base::Back, theta1 + PI)] {
            let (s1, c1) = t1.sin_cos();
            // a = (sin θ234 cos θ1, sin θ234 sin θ1, −cos θ234) (eq. 8).
            let pitch = (a.x * c1 + a.y * s1).atan2(-a.z);
            // [s n a] = R(θ1, θ234, 0) · Rz(θ5).
            let m = Self::rotation(t1, pitch, 0.0).transpose() * r;
            let yaw = m[(1, 0)].atan2(m[(0, 0)]);
            let reached = Self::rotation(t1, pitch, yaw);
            let orientation_error = rotation_angle(&(reached.transpose() * r));
            if orientation_error > opts.orientation_tolerance {
                return Err(KinematicsError::Unreachable {
                    position_error: 0.0,
                    orientation_error,
                    reason: "a 5-joint arm keeps its approach vector in the vertical plane \
                             through the tool position, with the tool's x axis in that plane \
                             rotated by θ5 about it"
                        .to_owned(),
                });
            }
            self.position_branches(&p, &r, base, [t1, pitch, yaw], opts, &mut solutions)?;
        }
        Ok(ClosedIkSolutions {
            solutions,
            target: *x_0e,
            theta1_free,
        })
    }

    /// The elbow branches for one base branch: θ2, θ3, θ4 from the radial/vertical equations.
    fn position_branches(
        &self,
        p: &Vector3<f64>,
        r: &Matrix3<f64>,
        base: Base,
        [t1, pitch, yaw]: [f64; 3],
        opts: &ClosedIkOptions,
        out: &mut Vec<ClosedIkSolution>,
    ) -> Result<()> {
        let l = self.lengths();
        let (s1, c1) = t1.sin_cos();
        let (s234, c234) = pitch.sin_cos();
        let z2 = p.x * c1 + p.y * s1 - l.r5 * s234;
        let z1 = p.z - l.r1 + l.r5 * c234;
        let reach = z1.hypot(z2);
        let (inner, outer) = ((l.d3 - l.d4).abs(), l.d3 + l.d4);
        let outside = (reach - outer).max(inner - reach);
        if outside > opts.position_tolerance {
            return Err(KinematicsError::Unreachable {
                position_error: outside,
                orientation_error: 0.0,
                reason: format!(
                    "the wrist centre lies {reach:.6} m from the shoulder, outside the annulus \
                     [{inner:.6}, {outer:.6}] m that |D3 ± D4| allow"
                ),
            });
        }
        let cos3 = ((z1 * z1 + z2 * z2 - l.d3 * l.d3 - l.d4 * l.d4) / (2.0 * l.d3 * l.d4))
            .clamp(-1.0, 1.0);
        let t3_pos = cos3.acos();
        let branches: &[f64] = if t3_pos == 0.0 || t3_pos == PI {
            &[t3_pos]
        } else {
            &[t3_pos, -t3_pos]
        };
        for &t3 in branches {
            let (s3, c3) = t3.sin_cos();
            let b1 = l.d3 + l.d4 * c3;
            let b2 = l.d4 * s3;
            // The paper's sin θ2 and cos θ2 (both over B1² + B2², which atan2 does not need).
            let t2 = (z1 * b1 - z2 * b2).atan2(z1 * b2 + z2 * b1);
            let t4 = pitch - t2 - t3;
            let (q, violations) = self.within_limits([t1, t2, t3, t4, yaw]);
            let reached = self.forward(&q);
            let position_error = (reached.p - p).norm();
            let orientation_error = rotation_angle(&(reached.rotation_matrix().transpose() * r));
            let elbow = if branches.len() == 1 || s3 == 0.0 {
                Elbow::Straight
            } else {
                elbow_side(l.d3, l.d4, t2, t3)
            };
            let theta3_positive = t3 >= 0.0;
            out.push(ClosedIkSolution {
                q,
                base,
                elbow,
                theta3_positive,
                paper_choice: base == Base::Front && theta3_positive,
                within_limits: violations.is_empty(),
                violations,
                position_error,
                orientation_error,
            });
        }
        Ok(())
    }

    /// Raw joint angles wrapped into each joint's limits where a turn brings them in (else to
    /// (−π, π]), with the joints still outside.
    fn within_limits(&self, raw: [f64; SIRTS_DOF]) -> ([f64; SIRTS_DOF], Vec<usize>) {
        let mut q = [0.0; SIRTS_DOF];
        for (i, (v, lim)) in raw.iter().zip(self.limits()).enumerate() {
            q[i] = lim.wrap_into(*v).unwrap_or_else(|| wrap_pi(*v));
        }
        let violations: Vec<usize> = q
            .iter()
            .zip(self.limits())
            .enumerate()
            .filter(|(_, (v, lim))| !lim.contains(**v))
            .map(|(i, _)| i)
            .collect();
        (q, violations)
    }
}

/// Which side of the shoulder–wrist line a bent elbow is on, in world terms: the cross product
/// of (wrist − shoulder) and (elbow − shoulder) in the arm plane is −D3·D4·sin θ3; the arm
/// plane's radial axis points along ±(cos θ1, sin θ1).
fn elbow_side(d3: f64, d4: f64, t2: f64, t3: f64) -> Elbow {
    let wrist_radial = d3 * t2.cos() + d4 * (t2 + t3).cos();
    let side = t3.sin() * wrist_radial.signum();
    if side > 0.0 { Elbow::Down } else { Elbow::Up }
}

fn pose(p: &Vector3<f64>, r: &Matrix3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(*p),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r)),
    )
}

/// Rotation angle of a rotation matrix [rad], accurate near 0 (atan2 of the skew and trace parts).
pub(crate) fn rotation_angle(m: &Matrix3<f64>) -> f64 {
    let skew = Vector3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    );
    (0.5 * skew.norm()).atan2(0.5 * (m.trace() - 1.0))
}

/// `v` wrapped into (−π, π] [rad]: the one angle of (−π, π] that differs from `v` by a multiple
/// of 2π (π itself for an odd multiple of π).
pub fn wrap_pi(v: f64) -> f64 {
    let w = (v + PI).rem_euclid(std::f64::consts::TAU) - PI;
    if w == -PI { PI } else { w }
}

fn non_finite_target() -> KinematicsError {
    KinematicsError::InvalidTarget {
        reason: "position, pitch, yaw and rotation must be finite".to_owned(),
    }
}
