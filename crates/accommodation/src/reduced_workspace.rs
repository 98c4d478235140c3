//! The reduced workspace (Fig. 8 of the paper with a locked joint): the fraction of the healthy
//! arm's reachable volume that the arm keeps with joint k locked at angle c, for every joint and
//! a grid of lock angles.
//!
//! The sampling and voxel occupancy are the kinematics crate's
//! ([`ftarm_kinematics::workspace`]): joint vectors drawn uniformly within the limits, tool
//! positions binned into cubes. The healthy workspace F is sampled once and shared by every
//! lock; every position of a locked arm is one of the healthy arm's, so the healthy estimate is
//! the union F ∪ L₁ ∪ … ∪ L_m (repairing F's sampling gaps), and kept = |L| / |F ∪ L₁ ∪ …|.
//!
//! A lock can drop the dimension of the workspace: if the reduced arm's position Jacobian has
//! rank < 3 at every configuration, its workspace is a surface (or a curve) of zero volume —
//! joint 1 of the paper's arm, whose lock keeps the tool in one vertical plane. Voxel counting
//! would report the thickness of one voxel layer instead; such locks are flagged
//! (`position_rank < 3`) and their kept volume fraction is reported as exactly 0, the voxel
//! ratio being kept alongside for what it is (an area-like figure, voxel-size dependent).

use crate::error::{AccommodationError, Result};
use crate::task::Lock;
use ftarm_kinematics::Chain;
use ftarm_kinematics::workspace::{self, Sampling, WorkspaceOptions};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Tunables of the reduced-workspace table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReducedWorkspaceOptions {
    /// Sampling and voxel size, shared by the healthy and every locked arm. Default: the
    /// kinematics crate's (100 000 random samples, 2 cm voxels).
    pub workspace: WorkspaceOptions,
    /// Random configurations used to find the generic rank of the reduced position Jacobian.
    /// Default 32.
    pub rank_samples: usize,
    /// Relative singular-value tolerance of that rank. Default 1e-9.
    pub rank_tolerance: f64,
}

impl Default for ReducedWorkspaceOptions {
    fn default() -> Self {
        Self {
            workspace: WorkspaceOptions::default(),
            rank_samples: 32,
            rank_tolerance: 1e-9,
        }
    }
}

/// One row of the table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct KeptFraction {
    /// The lock.
    pub lock: Lock,
    /// Fraction of the healthy volume kept, in [0, 1] (0 exactly when `position_rank < 3`).
    pub kept_fraction: f64,
    /// The raw voxel ratio |L| / |F ∪ L₁ ∪ …|.
    pub voxel_ratio: f64,
    /// Volume estimate of the locked workspace [m³] (0 when `position_rank < 3`).
    pub locked_volume: f64,
    /// Generic rank of the reduced arm's position Jacobian (max over random configurations).
    pub position_rank: usize,
    /// Generic rank of the reduced arm's whole 6-row (position and orientation) Jacobian: 6
    /// when the locked arm still controls the full tool pose somewhere (a redundant arm, n ≥ 7,
    /// with one joint locked), at most n − 1 otherwise.
    pub pose_rank: usize,
}

impl KeptFraction {
    /// Whether the locked arm keeps every pose direction (rank 6) somewhere in its workspace:
    /// the exact-pose accommodation is possible there.
    pub fn keeps_pose(&self) -> bool {
        self.pose_rank >= 6
    }
}

/// The table: the healthy volume and one row per lock.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReducedWorkspace {
    /// Volume estimate of the healthy workspace (voxels of F ∪ every L) [m³].
    pub full_volume: f64,
    /// Voxel side [m].
    pub voxel_size: f64,
    /// Rows, in the order of the locks given.
    pub rows: Vec<KeptFraction>,
}

/// `per_joint` lock angles per joint, evenly spaced over its limits, bounds included (1: the
/// middle) [rad].
pub fn lock_grid(chain: &Chain, per_joint: usize) -> Vec<Lock> {
    let mut out = Vec::new();
    for (j, joint) in chain.joints().iter().enumerate() {
        // One turn for a continuous joint (its limits are ±∞).
        let l = joint.limits.span();
        for k in 0..per_joint {
            let angle = if per_joint == 1 {
                l.mid()
            } else {
                l.min + l.width() * k as f64 / (per_joint - 1) as f64
            };
            out.push(Lock { joint: j, angle });
        }
    }
    out
}

/// Generic rank of the position Jacobian with `lock.joint`'s column removed.
pub fn locked_position_rank(
    chain: &Chain,
    lock: Lock,
    opts: &ReducedWorkspaceOptions,
) -> Result<usize> {
    Ok(locked_ranks(chain, lock, opts)?.0)
}

/// Generic ranks (position rows, all six rows) of the Jacobian with `lock.joint`'s column
/// removed: the largest over `rank_samples` seeded configurations within the limits, the
/// locked joint at its angle. The angular rows are in 1/rad, the linear ones in m/rad; the
/// rank of the 6-row matrix is taken after scaling the angular rows by the largest linear
/// singular value seen, so that the relative tolerance compares like with like.
pub fn locked_ranks(
    chain: &Chain,
    lock: Lock,
    opts: &ReducedWorkspaceOptions,
) -> Result<(usize, usize)> {
    let seed = match opts.workspace.sampling {
        Sampling::Random { seed, .. } => seed,
        Sampling::Grid { .. } => 0,
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
    let rank_of = |s: &nalgebra::DVector<f64>| {
        let smax = s.iter().copied().fold(0.0, f64::max);
        s.iter()
            .filter(|&&v| v > opts.rank_tolerance * smax.max(1e-300))
            .count()
    };
    let (mut best, mut best_pose) = (0, 0);
    for _ in 0..opts.rank_samples.max(1) {
        let mut q: Vec<f64> = chain
            .joints()
            .iter()
            .map(|j| {
                let l = j.limits.span();
                if l.width() > 0.0 {
                    rng.random_range(l.min..=l.max)
                } else {
                    l.min
                }
            })
            .collect();
        q[lock.joint] = lock.angle;
        let j = chain.jacobian(&q)?.remove_column(lock.joint);
        let sp = j.rows(0, 3).into_owned().singular_values();
        best = best.max(rank_of(&sp));
        // A length scale for the angular rows: the linear part's largest gain (1 m if none).
        let length = sp.iter().copied().fold(0.0, f64::max);
        let length = if length > 0.0 { length } else { 1.0 };
        let mut full = j;
        full.rows_mut(3, 3).scale_mut(length);
        best_pose = best_pose.max(rank_of(&full.singular_values()));
    }
    Ok((best, best_pose))
}

/// The reduced-workspace table for `locks` (module docs).
pub fn reduced_workspace(
    chain: &Chain,
    opts: &ReducedWorkspaceOptions,
    locks: &[Lock],
) -> Result<ReducedWorkspace> {
    for l in locks {
        l.check_in(chain)?;
    }
    let full = workspace::sample(chain, &opts.workspace, None)?;
    let sampled: Vec<Result<(workspace::Workspace, (usize, usize))>> = locks
        .par_iter()
        .map(|l| {
            let lk = workspace::Lock {
                joint: l.joint,
                angle: l.angle,
            };
            let w = workspace::sample(chain, &opts.workspace, Some(lk))?;
            Ok((w, locked_ranks(chain, *l, opts)?))
        })
        .collect();
    let mut union = full.voxels.clone();
    let mut locked = Vec::with_capacity(locks.len());
    for s in sampled {
        let (w, ranks) = s?;
        union.extend(w.voxels.iter().copied());
        locked.push((w, ranks));
    }
    let h3 = opts.workspace.voxel_size.powi(3);
    let denom = union.len().max(1) as f64;
    let rows = locks
        .iter()
        .zip(locked)
        .map(|(l, (w, (rank, pose_rank)))| {
            let ratio = w.voxels.len() as f64 / denom;
            let solid = rank >= 3;
            KeptFraction {
                lock: *l,
                kept_fraction: if solid { ratio } else { 0.0 },
                voxel_ratio: ratio,
                locked_volume: if solid {
                    w.voxels.len() as f64 * h3
                } else {
                    0.0
                },
                position_rank: rank,
                pose_rank,
            }
        })
        .collect();
    Ok(ReducedWorkspace {
        full_volume: union.len() as f64 * h3,
        voxel_size: opts.workspace.voxel_size,
        rows,
    })
}

/// One lock against the healthy arm, both sampled alike (as the kinematics crate's
/// [`workspace::compare_locked`] does), with the volumes of Fig. 8.
#[derive(Debug, Clone, PartialEq)]
pub struct LockedVolume {
    /// The locked arm's sampling and voxel set.
    pub locked: workspace::Workspace,
    /// Volume of the locked arm's voxels [m³].
    pub locked_volume: f64,
    /// Volume of the healthy arm's voxels united with the locked arm's [m³]: every position of
    /// the locked arm is one of the healthy arm's, and the locked arm's denser samples (one
    /// joint fewer) find voxels the healthy sampling missed, so the union is the better
    /// estimate of the healthy volume.
    pub union_volume: f64,
    /// |L| / |F ∪ L|, the voxel ratio kept, in [0, 1].
    pub kept_fraction: f64,
}

/// The volumes of the healthy and the locked workspace for one lock (see [`LockedVolume`]).
///
/// `healthy` is the healthy arm's workspace sampled once with the same `opts`
/// ([`workspace::sample`] with no lock), shared by every lock: only the locked arm is sampled
/// here. A `healthy` sampled with another voxel size, or with a lock, is refused.
pub fn locked_volume(
    chain: &Chain,
    opts: &WorkspaceOptions,
    healthy: &workspace::Workspace,
    lock: Lock,
) -> Result<LockedVolume> {
    lock.check_in(chain)?;
    if healthy.lock.is_some() {
        return Err(AccommodationError::InvalidInput {
            what: "healthy workspace: sampled with a lock (joint angle)".to_owned(),
            value: healthy.lock.map_or(f64::NAN, |l| l.angle),
        });
    }
    if healthy.voxel_size != opts.voxel_size {
        return Err(AccommodationError::InvalidInput {
            what: format!(
                "healthy workspace: voxel size differs from the options' {} m",
                opts.voxel_size
            ),
            value: healthy.voxel_size,
        });
    }
    let locked = workspace::sample(
        chain,
        opts,
        Some(workspace::Lock {
            joint: lock.joint,
            angle: lock.angle,
        }),
    )?;
    let union = healthy.voxels.union(&locked.voxels).count();
    let kept_fraction = if union == 0 {
        0.0
    } else {
        locked.voxels.len() as f64 / union as f64
    };
    Ok(LockedVolume {
        locked_volume: locked.volume(),
        union_volume: union as f64 * opts.voxel_size.powi(3),
        kept_fraction,
        locked,
    })
}
