//! The workspace (Fig. 8 of the paper): tool positions reached by sampling the joint space
//! within the limits (eq. 7), their bounding box, and a volume estimate by voxel occupancy;
//! the same with one joint locked, and the fraction of the workspace the locked arm keeps.
//!
//! Method. Joint vectors are drawn uniformly inside the limits (seeded ChaCha8, so a run is
//! reproducible) or laid on a regular grid; each gives the tool position by forward
//! kinematics. Space is cut into cubes of side [`WorkspaceOptions::voxel_size`]; the volume
//! estimate is the number of cubes holding at least one position times the cube volume. It
//! converges from below as samples are added (empty cubes inside the workspace) and is biased
//! upward by cubes cut by the boundary, by at most about the boundary area times the voxel
//! size — so choose the voxel several times larger than the typical distance between
//! neighbouring samples.
//!
//! The kept fraction compares voxel sets: with `F` the full arm's voxels and `L` the locked
//! arm's, kept = |L| / |F ∪ L| (every position of the locked arm is one of the full arm's, so
//! the union only repairs the full set's sampling gaps).
//!
//! ```
//! use ftarm_kinematics::Robot;
//! use ftarm_kinematics::workspace::{self, Lock, Sampling, WorkspaceOptions};
//! let robot = Robot::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/sirts.json"))?;
//! let opts = WorkspaceOptions { sampling: Sampling::Random { samples: 5_000, seed: 1 }, voxel_size: 0.05 };
//! // §5.1: joint 3 (index 2) locked at 0°.
//! let cmp = workspace::compare_locked(robot.chain(), &opts, Lock { joint: 2, angle: 0.0 })?;
//! assert!(cmp.locked.volume() < cmp.full.volume());
//! assert!(cmp.kept_fraction > 0.0 && cmp.kept_fraction < 1.0);
//! # Ok::<(), ftarm_kinematics::KinematicsError>(())
//! ```

use crate::chain::Chain;
use crate::error::{KinematicsError, Result};
use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::HashSet;

/// Most joint samples one workspace estimate takes (random samples, or grid points). Every
/// tool position is kept ([`Workspace::points`], 24 bytes each, and written out whole by the
/// command line), so a larger request is refused before anything is allocated: 2 × 10⁶ points
/// are about 50 MB and a few seconds of forward kinematics.
pub const MAX_SAMPLES: usize = 2_000_000;

/// Most voxels the ball of the chain's reach may hold: a thousand per sample of
/// [`MAX_SAMPLES`]. Past it, even the whole budget leaves all but a thousandth of the voxels
/// empty, and the volume estimate (at most samples × voxel volume) measures the sample count,
/// not the workspace; the voxel is refused before sampling.
pub const MAX_REACH_VOXELS: f64 = 1000.0 * MAX_SAMPLES as f64;

/// How the joint space is sampled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sampling {
    /// `samples` joint vectors drawn uniformly inside the limits (ChaCha8 seeded by `seed`).
    Random {
        /// Number of joint vectors.
        samples: usize,
        /// RNG seed.
        seed: u64,
    },
    /// A regular grid with `per_joint` values per free joint, limits included
    /// (`per_joint`^free-joints vectors; 1 means the middle of the limits).
    Grid {
        /// Values per joint.
        per_joint: usize,
    },
}

/// Tunables of the workspace estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkspaceOptions {
    /// Sampling of the joint space. Default random, 100 000 samples, seed 0.
    pub sampling: Sampling,
    /// Side of the voxels of the volume estimate [m]. Default 0.02.
    pub voxel_size: f64,
}

impl Default for WorkspaceOptions {
    fn default() -> Self {
        Self {
            sampling: Sampling::Random {
                samples: 100_000,
                seed: 0,
            },
            voxel_size: 0.02,
        }
    }
}

/// One joint held at a fixed angle (a locked joint, §5.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lock {
    /// The joint (0-based).
    pub joint: usize,
    /// Its angle [rad]; must lie inside its limits.
    pub angle: f64,
}

/// A sampled workspace.
#[derive(Debug, Clone, PartialEq)]
pub struct Workspace {
    /// Tool positions in the base frame [m], one per joint sample.
    pub points: Vec<Vector3<f64>>,
    /// Lower corner of the bounding box [m].
    pub bbox_min: Vector3<f64>,
    /// Upper corner of the bounding box [m].
    pub bbox_max: Vector3<f64>,
    /// Side of the voxels [m].
    pub voxel_size: f64,
    /// Occupied voxels (integer cube coordinates ⌊p / voxel_size⌋).
    pub voxels: HashSet<[i64; 3]>,
    /// The joint held fixed, if any.
    pub lock: Option<Lock>,
}

impl Workspace {
    /// Volume estimate: occupied voxels × voxel volume [m³].
    pub fn volume(&self) -> f64 {
        self.voxels.len() as f64 * self.voxel_size.powi(3)
    }

    /// Volume of the bounding box [m³].
    pub fn bbox_volume(&self) -> f64 {
        (self.bbox_max - self.bbox_min).product()
    }
}

/// The full and the locked workspace, sampled alike, and the fraction kept.
#[derive(Debug, Clone, PartialEq)]
pub struct LockedComparison {
    /// The workspace of the healthy arm.
    pub full: Workspace,
    /// The workspace with the joint locked.
    pub locked: Workspace,
    /// Voxels of the full arm united with the locked arm's (the full workspace estimate).
    pub full_voxels: usize,
    /// |locked| / |full ∪ locked| (voxel-set ratio), in [0, 1].
    pub kept_fraction: f64,
}

/// Samples the workspace of `chain`, optionally with one joint locked.
pub fn sample(chain: &Chain, opts: &WorkspaceOptions, lock: Option<Lock>) -> Result<Workspace> {
    if !(opts.voxel_size.is_finite() && opts.voxel_size > 0.0) {
        return Err(KinematicsError::InvalidTarget {
            reason: format!("voxel size {} m is not positive", opts.voxel_size),
        });
    }
    let reach = check_voxel(chain, opts.voxel_size)?;
    if let Some(l) = lock {
        check_lock(chain, l)?;
    }
    let n = chain.dof();
    let free: Vec<usize> = (0..n)
        .filter(|i| lock.is_none_or(|l| l.joint != *i))
        .collect();
    let mut q: Vec<f64> = chain.joints().iter().map(|j| j.limits.mid()).collect();
    if let Some(l) = lock {
        q[l.joint] = l.angle;
    }
    let mut points = Vec::new();
    match opts.sampling {
        Sampling::Random { samples, seed } => {
            check_budget(samples, "random samples")?;
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            points.reserve(samples);
            for _ in 0..samples {
                for &i in &free {
                    // One turn for a continuous joint (its limits are ±∞).
                    let lim = chain.joints()[i].limits.span();
                    q[i] = if lim.width() > 0.0 {
                        rng.random_range(lim.min..=lim.max)
                    } else {
                        lim.min
                    };
                }
                points.push(chain.forward_unchecked(&q).translation.vector);
            }
        }
        Sampling::Grid { per_joint } => {
            if per_joint == 0 {
                return Err(KinematicsError::InvalidTarget {
                    reason: "a grid needs at least one value per joint".to_owned(),
                });
            }
            let total = u32::try_from(free.len())
                .ok()
                .and_then(|k| per_joint.checked_pow(k))
                .ok_or_else(|| KinematicsError::InvalidTarget {
                    reason: format!("{per_joint}^{} grid points overflow", free.len()),
                })?;
            check_budget(total, &format!("grid points ({per_joint}^{})", free.len()))?;
            points.reserve(total);
            let value = |i: usize, k: usize| {
                let lim = chain.joints()[i].limits.span();
                if per_joint == 1 {
                    lim.mid()
                } else {
                    lim.min + lim.width() * k as f64 / (per_joint - 1) as f64
                }
            };
            let mut idx = vec![0usize; free.len()];
            for _ in 0..total {
                for (slot, &i) in free.iter().enumerate() {
                    q[i] = value(i, idx[slot]);
                }
                points.push(chain.forward_unchecked(&q).translation.vector);
                // Odometer increment.
                for d in idx.iter_mut() {
                    *d += 1;
                    if *d < per_joint {
                        break;
                    }
                    *d = 0;
                }
            }
        }
    }
    let w = summarise(points, opts.voxel_size, lock);
    check_finite(&w, &reach)?;
    Ok(w)
}

/// The chain's reach bound and the part that contributes most to it, for the messages.
struct Reach {
    bound: f64,
    largest: String,
}

impl Reach {
    fn of(chain: &Chain) -> Self {
        let (bound, part, length) = chain.reach_bound();
        let largest = match part {
            Some(i) => format!(
                "joint {} ('{}')'s placement, {length:e} m",
                i + 1,
                chain.joints()[i].name
            ),
            None => format!("the tool placement, {length:e} m"),
        };
        Self { bound, largest }
    }
}

/// Refuses, before sampling, a voxel that cannot give a volume estimate for this chain: larger
/// than the box every tool position lies in (side 2 × the reach bound), or so small that the
/// reach ball holds more voxels than the sample budget could fill. Also refuses a chain whose
/// reach is not finite.
fn check_voxel(chain: &Chain, h: f64) -> Result<Reach> {
    let reach = Reach::of(chain);
    let r = reach.bound;
    if !r.is_finite() {
        return Err(KinematicsError::NotComputable {
            what: "the workspace".to_owned(),
            reason: format!(
                "the chain's reach overflows (largest part: {})",
                reach.largest
            ),
        });
    }
    if h > 2.0 * r {
        return Err(KinematicsError::InvalidTarget {
            reason: format!(
                "voxel size {h:e} m is larger than the workspace's bounding box, which lies \
                 within a cube of side {:.4e} m (twice the chain's reach bound): choose a voxel \
                 several times smaller",
                2.0 * r
            ),
        });
    }
    // Voxels in the reach ball, (4/3)π(r/h)³, against what the budget of samples can fill.
    let ball = 4.0 / 3.0 * std::f64::consts::PI;
    let cells = ball * (r / h).powi(3);
    if cells > MAX_REACH_VOXELS {
        let h_min = r * (ball / MAX_REACH_VOXELS).cbrt();
        return Err(KinematicsError::InvalidTarget {
            reason: format!(
                "voxel size {h:e} m is too small for the sample budget: the reach ball \
                 (radius {r:.4e} m; largest part: {}) holds about {cells:.3e} voxels, over \
                 {MAX_REACH_VOXELS:e} (a thousand per sample of the budget), so the estimate \
                 would count samples, not the workspace; use a voxel of at least {h_min:.3e} m",
                reach.largest
            ),
        });
    }
    Ok(reach)
}

/// Refuses a workspace whose figures overflowed (placements too large for f64 arithmetic).
fn check_finite(w: &Workspace, reach: &Reach) -> Result<()> {
    let finite = w.points.iter().all(|p| p.iter().all(|v| v.is_finite()))
        && w.volume().is_finite()
        && w.bbox_volume().is_finite();
    if finite {
        return Ok(());
    }
    Err(KinematicsError::NotComputable {
        what: "the workspace".to_owned(),
        reason: format!(
            "its positions or volume overflow with a voxel of {:e} m and a reach bound of {:e} \
                 m (largest part: {})",
            w.voxel_size, reach.bound, reach.largest
        ),
    })
}

/// Samples the full and the locked workspace with the same options and compares them.
pub fn compare_locked(
    chain: &Chain,
    opts: &WorkspaceOptions,
    lock: Lock,
) -> Result<LockedComparison> {
    let full = sample(chain, opts, None)?;
    let locked = sample(chain, opts, Some(lock))?;
    let full_voxels = full.voxels.union(&locked.voxels).count();
    let kept_fraction = if full_voxels == 0 {
        0.0
    } else {
        locked.voxels.len() as f64 / full_voxels as f64
    };
    Ok(LockedComparison {
        full,
        locked,
        full_voxels,
        kept_fraction,
    })
}

/// Refuses more than [`MAX_SAMPLES`] samples, naming the number and the limit.
fn check_budget(samples: usize, what: &str) -> Result<()> {
    if samples > MAX_SAMPLES {
        return Err(KinematicsError::InvalidTarget {
            reason: format!(
                "{samples} {what} exceed the budget of {MAX_SAMPLES} per workspace (every tool position is kept)"
            ),
        });
    }
    Ok(())
}

fn check_lock(chain: &Chain, l: Lock) -> Result<()> {
    if l.joint >= chain.dof() {
        return Err(KinematicsError::InvalidTarget {
            reason: format!(
                "cannot lock joint {}: the chain has {} joints",
                l.joint + 1,
                chain.dof()
            ),
        });
    }
    if !l.angle.is_finite() {
        return Err(KinematicsError::NonFinite {
            joint: l.joint + 1,
            value: l.angle,
        });
    }
    let lim = chain.joints()[l.joint].limits;
    if !lim.contains(l.angle) {
        return Err(KinematicsError::OutOfLimits {
            joint: l.joint + 1,
            value_rad: l.angle,
            min_rad: lim.min,
            max_rad: lim.max,
        });
    }
    Ok(())
}

fn summarise(points: Vec<Vector3<f64>>, voxel_size: f64, lock: Option<Lock>) -> Workspace {
    let mut bbox_min = Vector3::repeat(f64::INFINITY);
    let mut bbox_max = Vector3::repeat(f64::NEG_INFINITY);
    let mut voxels = HashSet::with_capacity(points.len() / 4);
    for p in &points {
        bbox_min = bbox_min.inf(p);
        bbox_max = bbox_max.sup(p);
        voxels.insert(voxel_of(p, voxel_size));
    }
    if points.is_empty() {
        bbox_min = Vector3::zeros();
        bbox_max = Vector3::zeros();
    }
    Workspace {
        points,
        bbox_min,
        bbox_max,
        voxel_size,
        voxels,
        lock,
    }
}

/// The voxel holding `p`: ⌊p / h⌋ per axis.
pub fn voxel_of(p: &Vector3<f64>, h: f64) -> [i64; 3] {
    [p.x, p.y, p.z].map(|v| (v / h).floor() as i64)
}
