//! A serial chain of revolute joints, held the way rigid-body libraries hold it: for each joint a
//! constant placement in its parent's frame, then a rotation about a unit axis.
//!
//! Frame j (1-based, as in the paper) is the joint's frame after its rotation:
//! `X_0j = X_0(j−1) · placement_j · Rot(axis_j, q_j)`, and the tool `X_0E = X_0n · tool`.
//! With the modified DH of the paper these are exactly its frames R_j.

use crate::error::{KinematicsError, Result};
use nalgebra::{Isometry3, Matrix6xX, Point3, Unit, UnitQuaternion, Vector3};

/// Closed joint interval (eq. 7 of the paper; closed as in paper-notes #9).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Lower limit [rad].
    pub min: f64,
    /// Upper limit [rad].
    pub max: f64,
}

impl Limits {
    /// Whether `q` [rad] lies in `[min, max]`.
    pub fn contains(&self, q: f64) -> bool {
        q >= self.min && q <= self.max
    }
    /// `q` brought into `[min, max]`.
    pub fn clamp(&self, q: f64) -> f64 {
        q.clamp(self.min, self.max)
    }
    /// Width `max − min` [rad].
    pub fn width(&self) -> f64 {
        self.max - self.min
    }
    /// Middle of the interval [rad]; of [`Limits::span`] for a joint without limits (0 for a
    /// continuous joint).
    pub fn mid(&self) -> f64 {
        let s = self.span();
        0.5 * (s.min + s.max)
    }
    /// Whether both ends are finite (a continuous joint has limits ±∞).
    pub fn is_bounded(&self) -> bool {
        self.min.is_finite() && self.max.is_finite()
    }
    /// The finite interval to sample or grid the joint over: the limits themselves, or one turn
    /// where they are unbounded (a revolute joint reaches every pose within one turn):
    /// [−π, π] for ±∞, [min, min + 2π] or [max − 2π, max] for one open side.
    pub fn span(&self) -> Limits {
        use std::f64::consts::{PI, TAU};
        match (self.min.is_finite(), self.max.is_finite()) {
            (true, true) => *self,
            (true, false) => Limits {
                min: self.min,
                max: self.min + TAU,
            },
            (false, true) => Limits {
                min: self.max - TAU,
                max: self.max,
            },
            (false, false) => Limits { min: -PI, max: PI },
        }
    }
    /// How far `q` [rad] lies outside the interval (0 inside) [rad].
    pub fn excess(&self, q: f64) -> f64 {
        (self.min - q).max(q - self.max).max(0.0)
    }
    /// The angle `q + 2πk` (k integer) inside the interval that is nearest to `q`, if any: a
    /// revolute joint reaches the same pose at every such angle.
    pub fn wrap_into(&self, q: f64) -> Option<f64> {
        use std::f64::consts::TAU;
        if self.contains(q) {
            return Some(q);
        }
        let up = q + TAU * ((self.min - q) / TAU).ceil();
        let down = q - TAU * ((q - self.max) / TAU).ceil();
        let candidates = [up, down];
        candidates
            .into_iter()
            .filter(|c| self.contains(*c))
            .min_by(|a, b| (a - q).abs().total_cmp(&(b - q).abs()))
    }
}

/// One revolute joint.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Name (from the robot file).
    pub name: String,
    /// Constant placement of the joint frame (before rotation) in the parent frame.
    pub placement: Isometry3<f64>,
    /// Rotation axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// Joint limits [rad].
    pub limits: Limits,
}

/// A serial chain of revolute joints and a tool frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    joints: Vec<Joint>,
    tool: Isometry3<f64>,
}

impl Chain {
    /// Builds a chain from its joints (base to tip) and the tool placement in the last frame.
    pub fn new(joints: Vec<Joint>, tool: Isometry3<f64>) -> Self {
        Self { joints, tool }
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The joints, base to tip.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// Tool placement in the last joint's frame.
    pub fn tool(&self) -> &Isometry3<f64> {
        &self.tool
    }

    /// An upper bound on the tool's distance from the base origin over every `q`: the sum of
    /// the placements' and the tool's translation lengths (rotations keep lengths, so the
    /// triangle inequality bounds |p_E|). With the part that contributes most, as
    /// `(bound [m], joint index or None for the tool, its length [m])`.
    pub fn reach_bound(&self) -> (f64, Option<usize>, f64) {
        // |v| scaled by its largest component, so that 1e200 m is 1e200 m, not ∞ (v·v overflows).
        let length = |v: &Vector3<f64>| {
            let m = v.amax();
            if m > 0.0 && m.is_finite() {
                m * (v / m).norm()
            } else {
                m
            }
        };
        let mut sum = length(&self.tool.translation.vector);
        let mut largest = (None, sum);
        for (i, j) in self.joints.iter().enumerate() {
            let l = length(&j.placement.translation.vector);
            sum += l;
            if l > largest.1 || l.is_nan() {
                largest = (Some(i), l);
            }
        }
        (sum, largest.0, largest.1)
    }

    /// Checks that `q` has one finite value per joint.
    pub fn check_q(&self, q: &[f64]) -> Result<()> {
        if q.len() != self.dof() {
            return Err(KinematicsError::DofMismatch {
                expected: self.dof(),
                got: q.len(),
            });
        }
        match q.iter().position(|v| !v.is_finite()) {
            Some(i) => Err(KinematicsError::NonFinite {
                joint: i + 1,
                value: q[i],
            }),
            None => Ok(()),
        }
    }

    /// Checks `q` against the joint limits; the error names the first joint outside.
    pub fn check_limits(&self, q: &[f64]) -> Result<()> {
        self.check_q(q)?;
        for (i, (j, &v)) in self.joints.iter().zip(q).enumerate() {
            if !j.limits.contains(v) {
                return Err(KinematicsError::OutOfLimits {
                    joint: i + 1,
                    value_rad: v,
                    min_rad: j.limits.min,
                    max_rad: j.limits.max,
                });
            }
        }
        Ok(())
    }

    /// The joints (0-based indices) whose value in `q` lies outside their limits, base to tip.
    pub fn limit_violations(&self, q: &[f64]) -> Result<Vec<usize>> {
        self.check_q(q)?;
        Ok(self
            .joints
            .iter()
            .zip(q)
            .enumerate()
            .filter(|(_, (j, v))| !j.limits.contains(**v))
            .map(|(i, _)| i)
            .collect())
    }

    /// Whether every value of `q` lies inside its joint's limits. Panics on a wrong length.
    #[track_caller]
    pub fn within_limits(&self, q: &[f64]) -> bool {
        assert_eq!(q.len(), self.dof(), "q has the wrong length");
        self.joints
            .iter()
            .zip(q)
            .all(|(j, v)| j.limits.contains(*v))
    }

    /// Projects `q` onto the joint-limit box (each value clamped). Panics on a wrong length.
    #[track_caller]
    pub fn clamp_to_limits(&self, q: &mut [f64]) {
        assert_eq!(q.len(), self.dof(), "q has the wrong length");
        for (v, j) in q.iter_mut().zip(&self.joints) {
            *v = j.limits.clamp(*v);
        }
    }

    /// Poses of every joint frame in the base, `X_0j` for j = 1…n, written into `out`
    /// (no allocation). Panics if the lengths differ from the number of joints.
    #[track_caller]
    pub fn frames_into(&self, q: &[f64], out: &mut [Isometry3<f64>]) {
        assert_eq!(q.len(), self.dof(), "q has the wrong length");
        assert_eq!(out.len(), self.dof(), "out has the wrong length");
        let mut x = Isometry3::identity();
        for ((j, &qi), o) in self.joints.iter().zip(q).zip(out.iter_mut()) {
            x = x * j.placement * UnitQuaternion::from_axis_angle(&j.axis, qi);
            *o = x;
        }
    }

    /// Poses of every joint frame in the base, `X_0j` for j = 1…n.
    pub fn frames(&self, q: &[f64]) -> Result<Vec<Isometry3<f64>>> {
        self.check_q(q)?;
        let mut out = vec![Isometry3::identity(); self.dof()];
        self.frames_into(q, &mut out);
        self.check_finite(
            out.iter()
                .flat_map(|x| x.translation.vector.iter().chain(x.rotation.coords.iter())),
            "the joint frames",
        )?;
        Ok(out)
    }

    /// Tool pose in the base, `X_0E` (the product of all joint transforms, then the tool).
    pub fn forward(&self, q: &[f64]) -> Result<Isometry3<f64>> {
        self.check_q(q)?;
        let x = self.forward_unchecked(q);
        self.check_finite(
            x.translation.vector.iter().chain(x.rotation.coords.iter()),
            "the tool pose",
        )?;
        Ok(x)
    }

    /// An error naming the chain's largest part when a result computed from finite angles is
    /// not finite (placements too large for f64 arithmetic).
    fn check_finite<'a>(
        &self,
        values: impl IntoIterator<Item = &'a f64>,
        what: &str,
    ) -> Result<()> {
        if values.into_iter().all(|v| v.is_finite()) {
            return Ok(());
        }
        let (bound, part, length) = self.reach_bound();
        let part = match part {
            Some(i) => format!("joint {} ('{}')'s placement", i + 1, self.joints[i].name),
            None => "the tool placement".to_owned(),
        };
        Err(KinematicsError::NotComputable {
            what: what.to_owned(),
            reason: format!(
                "it overflows: the chain's reach bound is {bound:e} m, the largest part {part}, \
                 {length:e} m long"
            ),
        })
    }

    /// [`Chain::forward`] without the checks (for inner loops of solvers). Panics on a wrong length.
    #[track_caller]
    pub fn forward_unchecked(&self, q: &[f64]) -> Isometry3<f64> {
        assert_eq!(q.len(), self.dof(), "q has the wrong length");
        let mut x = Isometry3::identity();
        for (j, &qi) in self.joints.iter().zip(q) {
            x = x * j.placement * UnitQuaternion::from_axis_angle(&j.axis, qi);
        }
        x * self.tool
    }

    /// Geometric Jacobian of the tool, 6×n, expressed in the base frame, rows `[v; ω]`:
    /// the tool origin's linear velocity then the angular velocity (Siciliano et al. 2009, §3.1.3):
    /// column j = `[z_j × (p_E − p_j); z_j]` with z_j the joint axis in the base.
    pub fn jacobian(&self, q: &[f64]) -> Result<Matrix6xX<f64>> {
        self.check_q(q)?;
        let mut frames = vec![Isometry3::identity(); self.dof()];
        let mut jac = Matrix6xX::zeros(self.dof());
        self.jacobian_into(q, &mut frames, &mut jac);
        self.check_finite(jac.iter(), "the Jacobian")?;
        Ok(jac)
    }

    /// [`Chain::jacobian`] without allocation: `frames` (n poses) receives `X_0j`, `jac` (6×n)
    /// the Jacobian; returns the tool pose `X_0E`. Panics if a length differs from n.
    #[track_caller]
    pub fn jacobian_into(
        &self,
        q: &[f64],
        frames: &mut [Isometry3<f64>],
        jac: &mut Matrix6xX<f64>,
    ) -> Isometry3<f64> {
        assert_eq!(
            jac.ncols(),
            self.dof(),
            "jac has the wrong number of columns"
        );
        self.frames_into(q, frames);
        let x_0e = frames[self.dof() - 1] * self.tool;
        let p_e: Point3<f64> = x_0e * Point3::origin();
        for (c, (x, j)) in frames.iter().zip(&self.joints).enumerate() {
            let z = x.rotation * j.axis.into_inner();
            let p = x * Point3::origin();
            let v = z.cross(&(p_e - p));
            jac.fixed_view_mut::<3, 1>(0, c).copy_from(&v);
            jac.fixed_view_mut::<3, 1>(3, c).copy_from(&z);
        }
        x_0e
    }
}
