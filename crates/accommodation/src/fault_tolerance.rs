//! A fault-tolerance measure of a configuration: how well the arm can still move its tool when
//! one joint locks there (Maciejewski 1990, "Fault tolerant properties of kinematically redundant
//! manipulators"; English & Maciejewski 2000).
//!
//! With `J` the m×n task Jacobian at θ and `ᵏJ` the same with column k removed (joint k locked),
//! the measure of joint k is `σ_m(ᵏJ)`, the m-th (smallest task-space) singular value: the
//! smallest tool speed per unit joint speed the reduced arm can produce in its worst direction,
//! zero when the reduced arm loses a task direction. The configuration's measure is the worst
//! over the joints, `K(θ) = min_k σ_m(ᵏJ)`; by interlacing `σ_m(ᵏJ) ≤ σ_m(J)`.
//!
//! For the paper's 5R arm the natural task is the position (m = 3): joints 2–4 move in one
//! plane, which gives one degree of redundancy for positioning (§5), so a lock on joint 2, 3 or
//! 4 keeps σ₃ > 0 away from singularities, a lock on joint 5 changes nothing (its column of the
//! position Jacobian is zero), and a lock on joint 1 leaves the plane: σ₃ = 0.
//!
//! For the whole pose (m = 6, [`TaskSpace::Pose`]) the measure tells where redundancy is used:
//! on a 7-joint arm each `ᵏJ` is 6×6 and `σ₆(ᵏJ) > 0` says that with joint k locked the six
//! others still move the tool in every pose direction there (the exact-pose accommodation
//! is locally possible); on a 6-joint arm `ᵏJ` is 6×5 and every `σ₆(ᵏJ)` is 0: no single lock
//! keeps the pose. [`FaultTolerance::keeps_task`] reads that per joint.

use crate::error::{AccommodationError, Result};
use ftarm_kinematics::Chain;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// The task whose Jacobian rows count.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum TaskSpace {
    /// Tool position (3 rows, [m/rad]).
    Position,
    /// Tool position and orientation (6 rows): the angular rows scaled by a characteristic
    /// length [m] so that both are in m/rad.
    Pose {
        /// Characteristic length [m].
        length: f64,
    },
}

/// The measure of one configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FaultTolerance {
    /// Task dimension m.
    pub task_dim: usize,
    /// `σ_m(J)` of the healthy arm [m/rad].
    pub sigma_min_healthy: f64,
    /// `σ_m(ᵏJ)` for each joint k locked (0-based index) [m/rad].
    pub per_joint: Vec<f64>,
    /// The joint whose lock hurts most (0-based).
    pub worst_joint: usize,
    /// `K(θ) = min_k σ_m(ᵏJ)` [m/rad].
    pub measure: f64,
}

impl FaultTolerance {
    /// For each joint k (0-based), whether the arm with k locked still spans every task
    /// direction at this configuration: `σ_m(ᵏJ) > tolerance` [m/rad]. With the pose task, a
    /// `true` is where redundancy lets the accommodation keep the whole tool pose.
    pub fn keeps_task(&self, tolerance: f64) -> Vec<bool> {
        self.per_joint.iter().map(|&s| s > tolerance).collect()
    }
}

/// The task Jacobian (m×n) at `q`.
pub fn task_jacobian(chain: &Chain, q: &[f64], task: TaskSpace) -> Result<DMatrix<f64>> {
    let j = chain.jacobian(q)?;
    Ok(match task {
        TaskSpace::Position => j.rows(0, 3).into_owned(),
        TaskSpace::Pose { length } => {
            if !(length.is_finite() && length > 0.0) {
                return Err(AccommodationError::InvalidInput {
                    what: "task length".into(),
                    value: length,
                });
            }
            let mut m = DMatrix::from_iterator(6, j.ncols(), j.iter().copied());
            m.rows_mut(3, 3).scale_mut(length);
            m
        }
    })
}

/// The m-th singular value of an m×k matrix (0 when k < m).
pub fn sigma_m(j: &DMatrix<f64>) -> f64 {
    let m = j.nrows();
    if j.ncols() < m || m == 0 {
        return 0.0;
    }
    let s = j.clone().singular_values();
    let mut v: Vec<f64> = s.iter().copied().collect();
    v.sort_by(|a, b| b.total_cmp(a));
    v[m - 1]
}

/// `σ_m` of the task Jacobian at `q` with joint `joint` (0-based) locked.
pub fn sigma_min_locked(chain: &Chain, q: &[f64], joint: usize, task: TaskSpace) -> Result<f64> {
    if joint >= chain.dof() {
        return Err(AccommodationError::NoSuchJoint {
            joint,
            dof: chain.dof(),
        });
    }
    let j = task_jacobian(chain, q, task)?;
    Ok(sigma_m(&j.remove_column(joint)))
}

/// The measure at `q` (module docs).
pub fn fault_tolerance(chain: &Chain, q: &[f64], task: TaskSpace) -> Result<FaultTolerance> {
    let j = task_jacobian(chain, q, task)?;
    let per_joint: Vec<f64> = (0..chain.dof())
        .map(|k| sigma_m(&j.clone().remove_column(k)))
        .collect();
    let (worst_joint, measure) = per_joint
        .iter()
        .copied()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((0, 0.0));
    Ok(FaultTolerance {
        task_dim: j.nrows(),
        sigma_min_healthy: sigma_m(&j),
        per_joint,
        worst_joint,
        measure,
    })
}
