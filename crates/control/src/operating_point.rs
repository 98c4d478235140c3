//! The operating point of §4.1–4.2: joint angles θe (given; from the paper's Cartesian target
//! through the closed-form inverse kinematics; or, for any arm, from a tool pose through the
//! numeric IK, [`from_pose`]) and the voltage that holds the arm there,
//! `v_e = (N·Kc·K)⁻¹·g(θe)` (eq. 1 at rest, without friction).
//!
//! The paper's target: P = (0.30, Py, 0.80) m, pitch θ234 = 10°, yaw θ5 = 0°, with Py chosen so
//! that θ1 = 60° (its printed Py = 0 contradicts θ1 = 60°: paper-notes #1), which gives
//! θe = (60°, −4°, 45°, −31°, 0°) to the paper's rounding.

use crate::arm::Arm;
use crate::error::{ControlError, Result};
use ftarm_dynamics::{Data, equilibrium_voltage};
use ftarm_kinematics::{IkOptions, KinematicsError, Sirts5r, numeric_ik};
use nalgebra::{DVector, Isometry3, Vector3};
use serde::Serialize;

/// Where an operating point came from.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Source {
    /// Joint angles given directly.
    Joints,
    /// The closed-form IK of a Cartesian target.
    Cartesian {
        /// Tool position [m].
        p: [f64; 3],
        /// Pitch θ234 [rad].
        pitch: f64,
        /// Yaw θ5 [rad].
        yaw: f64,
        /// The IK branch used: `"front"`/`"back"` base, `"up"`/`"down"`/`"straight"` elbow.
        branch: String,
        /// Whether it is the paper's choice (base front, θ3 ≥ 0).
        paper_choice: bool,
        /// Distance between FK(θe) and the target [m] (rounding only).
        position_error: f64,
    },
    /// The numeric IK of a full tool pose (any arm).
    Pose {
        /// Tool position [m].
        p: [f64; 3],
        /// Tool orientation as a unit quaternion (w, x, y, z).
        quaternion: [f64; 4],
        /// Distance between FK(θe) and the target [m].
        position_error: f64,
        /// Rotation angle between FK(θe)'s orientation and the target's [rad].
        orientation_error: f64,
        /// Damped least-squares iterations over all attempts.
        iterations: usize,
    },
}

/// An equilibrium (θe, θ̇ = 0, v_e) of the actuated arm.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OperatingPoint {
    /// Joint angles θe [rad].
    pub q_e: DVector<f64>,
    /// Holding voltages v_e = (N·Kc·K)⁻¹·g(θe) [V].
    pub v_e: DVector<f64>,
    /// Gravity torques g(θe) [N·m].
    pub g_e: DVector<f64>,
    /// Amplifier limits [V] (v_e is checked against them).
    pub v_limit: DVector<f64>,
    /// Where θe came from.
    pub source: Source,
}

impl OperatingPoint {
    /// The equilibrium state x_e = (θe, 0) (length 2n).
    pub fn x_e(&self) -> DVector<f64> {
        let n = self.q_e.len();
        let mut x = DVector::zeros(2 * n);
        x.rows_mut(0, n).copy_from(&self.q_e);
        x
    }
}

/// The operating point at joint angles `q_e` [rad]. Errors: wrong length or NaN, a joint
/// outside its limits ([`KinematicsError::OutOfLimits`]), or a holding voltage beyond the
/// amplifier range ([`ControlError::EquilibriumSaturates`]).
pub fn from_joints(arm: &Arm, q_e: &[f64]) -> Result<OperatingPoint> {
    at_joints(arm, q_e, Source::Joints)
}

fn at_joints(arm: &Arm, q_e: &[f64], source: Source) -> Result<OperatingPoint> {
    arm.robot().chain().check_limits(q_e)?;
    let model = arm.model();
    let mut data = Data::new(model);
    let v_e = equilibrium_voltage(model, &mut data, q_e)?;
    let g_e = v_e.component_mul(model.input_gain());
    let v_limit = model.voltage_limit().clone();
    for j in 0..model.dof() {
        if v_e[j].abs() > v_limit[j] {
            return Err(ControlError::EquilibriumSaturates {
                joint: j + 1,
                voltage: v_e[j],
                limit: v_limit[j],
            });
        }
    }
    Ok(OperatingPoint {
        q_e: DVector::from_column_slice(q_e),
        v_e,
        g_e,
        v_limit,
        source,
    })
}

/// The operating point reaching tool position `p` [m] with pitch θ234 and yaw θ5 [rad], by the
/// closed-form IK of §4.1 (for the paper's 5R structure). The paper's branch (base facing the
/// target, θ3 ≥ 0) is used when it lies within the joint limits; otherwise the first branch that
/// does. Errors: the robot is not of the paper's structure, the target is unreachable, or no
/// branch is within the limits (the paper's branch's violation is reported).
pub fn from_cartesian(arm: &Arm, p: [f64; 3], pitch: f64, yaw: f64) -> Result<OperatingPoint> {
    let ik = Sirts5r::from_robot(arm.robot())?;
    let sols = ik.ik(&Vector3::from(p), pitch, yaw)?;
    let chosen = sols
        .paper_choice()
        .filter(|s| s.within_limits)
        .or_else(|| sols.within_limits().next());
    let Some(s) = chosen else {
        // No branch within the limits: report the paper's branch's first violated limit.
        let s = sols
            .paper_choice()
            .or(sols.solutions.first())
            .ok_or_else(|| ControlError::Structure {
                method: "inverse kinematics".to_owned(),
                reason: "no solution for the target".to_owned(),
            })?;
        let j = s.violations.first().copied().unwrap_or(0);
        let lim = arm.robot().chain().joints()[j].limits;
        return Err(KinematicsError::OutOfLimits {
            joint: j + 1,
            value_rad: s.q[j],
            min_rad: lim.min,
            max_rad: lim.max,
        }
        .into());
    };
    let branch = format!("{:?}/{:?}", s.base, s.elbow).to_lowercase();
    at_joints(
        arm,
        &s.q,
        Source::Cartesian {
            p,
            pitch,
            yaw,
            branch,
            paper_choice: s.paper_choice,
            position_error: s.position_error,
        },
    )
}

/// The operating point reaching the tool pose `target` (X_0E), for any arm, through the damped
/// least-squares IK ([`numeric_ik::solve`]) from `seed` [rad] with its seeded restarts; the
/// configuration found is within the joint limits. The paper's position + pitch + yaw stays
/// [`from_cartesian`] for the 5R arm.
///
/// Errors: no configuration within the limits reaches the pose to the IK's tolerances
/// ([`KinematicsError::NotConverged`] with the best errors found, so an unreachable pose is
/// reported as such), or the holding voltage saturates ([`ControlError::EquilibriumSaturates`]).
pub fn from_pose(
    arm: &Arm,
    target: &Isometry3<f64>,
    seed: &[f64],
    ik: &IkOptions,
) -> Result<OperatingPoint> {
    let r = numeric_ik::solve(arm.robot().chain(), target, seed, ik)?;
    let q = target.rotation.quaternion();
    at_joints(
        arm,
        &r.q,
        Source::Pose {
            p: target.translation.vector.into(),
            quaternion: [q.w, q.i, q.j, q.k],
            position_error: r.position_error,
            orientation_error: r.orientation_error,
            iterations: r.iterations,
        },
    )
}
