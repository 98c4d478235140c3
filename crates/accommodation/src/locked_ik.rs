//! Numeric locked-joint inverse kinematics with task priorities, for any serial revolute arm.
//!
//! One joint is held at its lock angle; the remaining n − 1 joints solve a two-level task:
//! the primary (position or orientation) brought as close as the joint limits allow, the
//! secondary within the freedom left. Each iteration takes the prioritised damped least-squares
//! step of the `priority_step` module (Siciliano & Slotine 1991; Chiaverini 1997) on the free
//! joints, with the limits handled by clamping and an active set: a joint sitting on a limit
//! whose step would push it out is removed from the free set and the step recomputed (it
//! re-enters as soon as the step would move it back inside). A backtracking line search makes
//! every accepted step decrease the primary residual (Armijo), or, once the primary is settled
//! (met, or stationary), decrease the secondary while the primary stays put.
//!
//! The solver runs from several starts — the closed-form solution of [`crate::locked_5r`] when
//! the chain is the paper's 5R arm, a given start (e.g. where the arm stopped), the middle of the
//! limits and seeded random configurations — and keeps the lexicographically best converged
//! result. The result always reports the position error [m], the orientation error [rad], which
//! tasks are met and which limits are active; a demanded bound that cannot be met is an
//! [`AccommodationError::Unreachable`], a solver that never converges an
//! [`AccommodationError::NotConverged`].

use crate::angle::{lex_better, nearest_turn};
use crate::error::{AccommodationError, Result};
use crate::locked_5r::Arm5R;
use crate::priority_step::{Damping, prioritized_step};
use crate::task::{Lock, OrientationComponents, Priority, Target};
use ftarm_kinematics::Chain;
use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, Point3, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Tunables of the numeric solver.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LockedIkOptions {
    /// Iteration budget per start. Default 300.
    pub max_iterations: usize,
    /// Position error at or below which the position task counts as met [m]. Default 1e-6.
    pub position_tolerance: f64,
    /// Orientation error at or below which the orientation task counts as met [rad].
    /// Default 1e-6.
    pub orientation_tolerance: f64,
    /// λ_max, the largest singularity-robust damping of the damped least squares (added when
    /// the smallest singular value falls below `damping_threshold`) [m/rad or 1]. Default 1e-2.
    pub max_damping: f64,
    /// Initial Levenberg–Marquardt damping μ of each start (adapted per iteration within
    /// [1e-12, 1e3]). Default 1e-3.
    pub initial_damping: f64,
    /// ε, the singular value below which damping is switched on. Default 1e-2.
    pub damping_threshold: f64,
    /// Singular values at or below this count as zero in the null-space projector. Default 1e-9.
    pub rank_tolerance: f64,
    /// Largest joint step per iteration, ∞-norm [rad]. Default 0.25.
    pub max_step: f64,
    /// A start has converged when its accepted step is below this, ∞-norm [rad]. Default 1e-11.
    pub step_tolerance: f64,
    /// The primary task counts as settled (stationary) when `‖J1ᵀe1‖∞ ≤ this · ‖e1‖ · max|J1|`
    /// (the residual is orthogonal to what the free joints can do); the secondary then has the
    /// floor. Default 1e-9.
    pub settle_tolerance: f64,
    /// Number of seeded random starts, besides the closed-form, given and mid-range ones.
    /// Default 4.
    pub random_starts: usize,
    /// Seed of the random starts. Default 7.
    pub seed: u64,
    /// Whether to start from the closed form of [`crate::locked_5r`] when the chain is the
    /// paper's 5R arm. Default true (false only to test the numeric solver on its own).
    pub closed_form_start: bool,
    /// Keep the free joints at least this far inside their limits [rad] (a working range for a
    /// controller that overshoots a little; active limits are then reported at the working
    /// bounds). Joints narrower than twice the margin keep their limits. Default 0.
    pub limit_margin: f64,
}

impl Default for LockedIkOptions {
    fn default() -> Self {
        Self {
            max_iterations: 300,
            position_tolerance: 1e-6,
            orientation_tolerance: 1e-6,
            max_damping: 1e-2,
            initial_damping: 1e-3,
            damping_threshold: 1e-2,
            rank_tolerance: 1e-9,
            max_step: 0.25,
            step_tolerance: 1e-11,
            settle_tolerance: 1e-9,
            random_starts: 4,
            seed: 7,
            closed_form_start: true,
            limit_margin: 0.0,
        }
    }
}

impl LockedIkOptions {
    fn validate(&self) -> Result<()> {
        let pos = [
            ("position_tolerance", self.position_tolerance),
            ("orientation_tolerance", self.orientation_tolerance),
            ("max_step", self.max_step),
            ("step_tolerance", self.step_tolerance),
            ("settle_tolerance", self.settle_tolerance),
            ("damping_threshold", self.damping_threshold),
        ];
        for (what, v) in pos {
            if !(v.is_finite() && v > 0.0) {
                return Err(AccommodationError::InvalidInput {
                    what: what.into(),
                    value: v,
                });
            }
        }
        for (what, v) in [
            ("max_damping", self.max_damping),
            ("limit_margin", self.limit_margin),
            ("rank_tolerance", self.rank_tolerance),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(AccommodationError::InvalidInput {
                    what: what.into(),
                    value: v,
                });
            }
        }
        if self.max_iterations == 0 {
            return Err(AccommodationError::InvalidInput {
                what: "max_iterations".into(),
                value: 0.0,
            });
        }
        Ok(())
    }
}

/// One locked-joint IK problem.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LockedIkRequest {
    /// The tool target.
    pub target: Target,
    /// The locked joint and its angle.
    pub lock: Lock,
    /// Which task comes first.
    pub priority: Priority,
    /// Demanded bound on the primary residual: [m] for position first, [rad] for orientation
    /// first; for an exact pose the bound on the position error [m] (the orientation bound
    /// stays the met tolerance). `None`: best effort (a pose still demands the met tolerances).
    pub tolerance: Option<f64>,
    /// A start for the solver, all n joints [rad] (e.g. where the arm stopped).
    pub start: Option<Vec<f64>>,
}

impl LockedIkRequest {
    /// A best-effort request without a given start.
    pub fn new(target: Target, lock: Lock, priority: Priority) -> Self {
        Self {
            target,
            lock,
            priority,
            tolerance: None,
            start: None,
        }
    }
}

/// Which side of its range a joint sits on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LimitSide {
    /// On its lower limit.
    Min,
    /// On its upper limit.
    Max,
}

/// A joint resting on one of its limits in a solution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ActiveLimit {
    /// The joint (0-based).
    pub joint: usize,
    /// Which limit.
    pub side: LimitSide,
    /// The limit's value [rad].
    pub value: f64,
}

/// Which tasks a solution meets within the tolerances.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Met {
    /// Position and orientation: the exact pose.
    Pose,
    /// Position only.
    Position,
    /// Orientation only.
    Orientation,
    /// Neither.
    None,
}

/// Where the winning start came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StartKind {
    /// The closed form of [`crate::locked_5r`].
    ClosedForm,
    /// The start given in the request.
    Given,
    /// The middle of every joint's range.
    MidRange,
    /// A seeded random configuration within the limits.
    Random,
}

/// A locked-joint IK solution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LockedIkSolution {
    /// All n joint angles, the locked one included [rad]. Always within the limits.
    pub q: Vec<f64>,
    /// Position error `‖p_d − p‖` [m].
    pub position_error: f64,
    /// Orientation error on the selected components [rad].
    pub orientation_error: f64,
    /// Whether the position error is within the position tolerance.
    pub position_met: bool,
    /// Whether the orientation error is within the orientation tolerance.
    pub orientation_met: bool,
    /// The two flags above together.
    pub met: Met,
    /// Free joints resting on a limit.
    pub active_limits: Vec<ActiveLimit>,
    /// Iterations of the winning start.
    pub iterations: usize,
    /// The winning start.
    pub start: StartKind,
    /// Starts tried.
    pub starts: usize,
    /// The priority solved for.
    pub priority: Priority,
    /// The lock.
    pub lock: Lock,
}

/// What [`LockedIk::solve_or_fall_back`] settled for: the exact pose when the reduced arm
/// reaches it, else the fallback priority's best, with the reason the pose was refused.
#[derive(Debug, Clone, PartialEq)]
pub struct Accommodated {
    /// The configuration kept (the pose's, or the fallback's).
    pub solution: LockedIkSolution,
    /// Whether the whole tool pose (position and the selected orientation components) is met
    /// within the tolerances.
    pub pose_reached: bool,
    /// The priority the solution was solved for in the end.
    pub priority: Priority,
    /// Why the exact pose was refused (an [`AccommodationError::Unreachable`] carrying the
    /// best errors, or [`AccommodationError::NotConverged`]) when the fallback was used.
    pub pose_refused: Option<AccommodationError>,
}

/// The numeric locked-joint IK solver for one chain (the model; each solve allocates its
/// small scratch once).
#[derive(Debug, Clone)]
pub struct LockedIk {
    /// The chain as given (its limits validate the lock).
    original: Chain,
    /// The chain with the working limits (shrunk by `limit_margin`), used by the solver.
    chain: Chain,
    arm: Option<Arm5R>,
    options: LockedIkOptions,
}

#[derive(Debug, Clone)]
struct Run {
    q: Vec<f64>,
    ep: f64,
    eo: f64,
    iterations: usize,
    converged: bool,
    start: StartKind,
}

/// A task's residual and its Jacobian rows over all n joints.
type TaskRows = (DVector<f64>, DMatrix<f64>);

/// Scratch of one descent.
struct Scratch {
    frames: Vec<Isometry3<f64>>,
    jac: DMatrix<f64>,
    trial: Vec<f64>,
    corrected: Vec<f64>,
}

impl LockedIk {
    /// A solver for `chain`; recognises the paper's 5R arm to add its closed-form start.
    pub fn new(chain: &Chain, options: LockedIkOptions) -> Result<Self> {
        options.validate()?;
        let m = options.limit_margin;
        let joints = chain
            .joints()
            .iter()
            .map(|j| {
                let mut j = j.clone();
                if j.limits.width() > 2.0 * m {
                    j.limits.min += m;
                    j.limits.max -= m;
                }
                j
            })
            .collect();
        let working = Chain::new(joints, *chain.tool());
        Ok(Self {
            original: chain.clone(),
            arm: Arm5R::from_chain(&working).ok(),
            chain: working,
            options,
        })
    }

    /// The chain as given (with its own limits, not the working ones).
    pub fn original_chain(&self) -> &Chain {
        &self.original
    }

    /// The options.
    pub fn options(&self) -> &LockedIkOptions {
        &self.options
    }

    /// The 5R geometry of eq. 8, if the chain has it.
    pub fn arm_5r(&self) -> Option<&Arm5R> {
        self.arm.as_ref()
    }

    /// Solves one request (module docs).
    pub fn solve(&self, req: &LockedIkRequest) -> Result<LockedIkSolution> {
        self.check_request(req)?;
        let lock = req.lock;
        let o = &self.options;
        let starts = self.starts(req);
        let levels: &[Priority] = match req.priority {
            Priority::Pose => &[Priority::PositionFirst, Priority::OrientationFirst],
            p => std::slice::from_ref(match p {
                Priority::PositionFirst => &Priority::PositionFirst,
                _ => &Priority::OrientationFirst,
            }),
        };
        let mut chosen: Option<Run> = None;
        let mut best_any: Option<Run> = None;
        for &level in levels {
            let mut best: Option<Run> = None;
            for (kind, q0) in &starts {
                // A start whose primary ends worse than the best so far cannot win: its
                // secondary phase is skipped.
                let incumbent = best.as_ref().map(|b: &Run| match level {
                    Priority::OrientationFirst => b.eo,
                    _ => b.ep,
                });
                let run = self.descend(&req.target, lock, level, q0, *kind, incumbent);
                if best_any
                    .as_ref()
                    .is_none_or(|b| run.ep + run.eo < b.ep + b.eo)
                {
                    best_any = Some(run.clone());
                }
                if !run.converged {
                    continue;
                }
                let better = match &best {
                    None => true,
                    Some(b) => self.better(&run, b, level),
                };
                if better {
                    best = Some(run);
                }
            }
            let Some(best) = best else { continue };
            let pose_met = best.ep <= o.position_tolerance && best.eo <= o.orientation_tolerance;
            let done = req.priority != Priority::Pose || pose_met;
            if chosen.is_none() || done {
                chosen = Some(best);
            }
            if done {
                break;
            }
        }
        let Some(best) = chosen else {
            let b = best_any.expect("at least one start");
            return Err(AccommodationError::NotConverged {
                starts: starts.len() * levels.len(),
                iterations: o.max_iterations,
                position_error: b.ep,
                orientation_error: b.eo,
            });
        };
        check_bound(req, &best, o.position_tolerance, o.orientation_tolerance)?;
        Ok(self.solution(best, req, starts.len()))
    }

    /// The request's target, lock, tolerance and start are valid for this arm.
    fn check_request(&self, req: &LockedIkRequest) -> Result<()> {
        req.target.validate()?;
        req.lock.check_in(&self.original)?;
        if let Some(t) = req.tolerance
            && !(t.is_finite() && t > 0.0)
        {
            return Err(AccommodationError::InvalidInput {
                what: "tolerance".into(),
                value: t,
            });
        }
        if let Some(s) = &req.start {
            self.chain.check_q(s)?;
        }
        Ok(())
    }

    /// Solves `req`; when it asks for [`Priority::Pose`] and the reduced arm cannot reach the
    /// pose (or no start converges on it), solves again under `fallback` and says so. On a
    /// redundant arm (n − 1 ≥ 6 free joints for a full pose) the pose is generally kept; on a
    /// 6R arm with one joint locked it generally is not (5 joints for 6 pose components), and
    /// the fallback's priority decides which task gives way.
    pub fn solve_or_fall_back(
        &self,
        req: &LockedIkRequest,
        fallback: Priority,
    ) -> Result<Accommodated> {
        let done = |solution: LockedIkSolution, refused| Accommodated {
            pose_reached: solution.met == Met::Pose,
            priority: solution.priority,
            solution,
            pose_refused: refused,
        };
        if req.priority != Priority::Pose {
            return Ok(done(self.solve(req)?, None));
        }
        match self.solve(req) {
            Ok(s) => Ok(done(s, None)),
            Err(
                e @ (AccommodationError::Unreachable { .. }
                | AccommodationError::NotConverged { .. }),
            ) if fallback != Priority::Pose => {
                let fb = LockedIkRequest {
                    priority: fallback,
                    tolerance: None,
                    ..req.clone()
                };
                Ok(done(self.solve(&fb)?, Some(e)))
            }
            Err(e) => Err(e),
        }
    }

    fn solution(&self, mut run: Run, req: &LockedIkRequest, starts: usize) -> LockedIkSolution {
        let o = &self.options;
        // Full-turn joints: the turn nearest to the given start (or to 0); the pose is the same.
        for (j, joint) in self.chain.joints().iter().enumerate() {
            if j == req.lock.joint {
                continue;
            }
            let reference = req.start.as_ref().map_or(0.0, |s| s[j]);
            run.q[j] = nearest_turn(run.q[j], joint.limits.min, joint.limits.max, reference);
        }
        let x = self.chain.forward_unchecked(&run.q);
        run.ep = req.target.position_error(&x);
        run.eo = req.target.orientation_error(&x);
        let mut active = Vec::new();
        for (j, (joint, &v)) in self.chain.joints().iter().zip(&run.q).enumerate() {
            if j == req.lock.joint {
                continue;
            }
            let tol = 1e-9 * (1.0 + v.abs());
            if v <= joint.limits.min + tol {
                active.push(ActiveLimit {
                    joint: j,
                    side: LimitSide::Min,
                    value: joint.limits.min,
                });
            } else if v >= joint.limits.max - tol {
                active.push(ActiveLimit {
                    joint: j,
                    side: LimitSide::Max,
                    value: joint.limits.max,
                });
            }
        }
        let pm = run.ep <= o.position_tolerance;
        let om = run.eo <= o.orientation_tolerance;
        LockedIkSolution {
            q: run.q,
            position_error: run.ep,
            orientation_error: run.eo,
            position_met: pm,
            orientation_met: om,
            met: match (pm, om) {
                (true, true) => Met::Pose,
                (true, false) => Met::Position,
                (false, true) => Met::Orientation,
                (false, false) => Met::None,
            },
            active_limits: active,
            iterations: run.iterations,
            start: run.start,
            starts,
            priority: req.priority,
            lock: req.lock,
        }
    }

    fn better(&self, a: &Run, b: &Run, level: Priority) -> bool {
        let o = &self.options;
        match level {
            Priority::OrientationFirst => lex_better(
                a.eo,
                a.ep,
                b.eo,
                b.ep,
                o.orientation_tolerance,
                0.01 * o.position_tolerance,
            ),
            _ => lex_better(
                a.ep,
                a.eo,
                b.ep,
                b.eo,
                o.position_tolerance,
                0.01 * o.orientation_tolerance,
            ),
        }
    }

    /// The starts: closed form (5R arm), given, mid-range, seeded random; all within limits,
    /// the locked joint at its angle.
    fn starts(&self, req: &LockedIkRequest) -> Vec<(StartKind, Vec<f64>)> {
        let joints = self.chain.joints();
        let fix = |mut q: Vec<f64>| {
            for (v, j) in q.iter_mut().zip(joints) {
                *v = j.limits.clamp(*v);
            }
            q[req.lock.joint] = req.lock.angle;
            q
        };
        let mut out = Vec::new();
        if let Some(arm) = self.arm.as_ref().filter(|_| self.options.closed_form_start) {
            let prios: &[Priority] = match req.priority {
                Priority::OrientationFirst => &[Priority::OrientationFirst],
                Priority::PositionFirst => &[Priority::PositionFirst],
                Priority::Pose => &[Priority::PositionFirst, Priority::OrientationFirst],
            };
            for &p in prios {
                if let Ok(cf) = arm.solve_locked(&req.target, req.lock, p) {
                    out.push((StartKind::ClosedForm, fix(cf.q.to_vec())));
                }
            }
        }
        if let Some(s) = &req.start {
            out.push((StartKind::Given, fix(s.clone())));
        }
        let mid: Vec<f64> = joints
            .iter()
            .map(|j| {
                // A full-turn joint starts at 0 rather than at an arbitrary mid value.
                if j.limits.min <= 0.0
                    && j.limits.max >= 0.0
                    && j.limits.max - j.limits.min >= std::f64::consts::TAU
                {
                    0.0
                } else {
                    j.limits.mid()
                }
            })
            .collect();
        out.push((StartKind::MidRange, fix(mid)));
        let mut rng = ChaCha8Rng::seed_from_u64(self.options.seed);
        for _ in 0..self.options.random_starts {
            let q: Vec<f64> = joints
                .iter()
                .map(|j| {
                    // One turn for a continuous joint (its limits are ±∞).
                    let l = j.limits.span();
                    if l.max > l.min {
                        rng.random_range(l.min..=l.max)
                    } else {
                        l.min
                    }
                })
                .collect();
            out.push((StartKind::Random, fix(q)));
        }
        out
    }

    fn pose_and_jacobian(&self, q: &[f64], s: &mut Scratch) -> Isometry3<f64> {
        self.chain.frames_into(q, &mut s.frames);
        let n = self.chain.dof();
        let x = s.frames[n - 1] * self.chain.tool();
        let pe: Point3<f64> = x * Point3::origin();
        for (c, (f, j)) in s.frames.iter().zip(self.chain.joints()).enumerate() {
            let z = f.rotation * j.axis.into_inner();
            let p = f * Point3::origin();
            let v = z.cross(&(pe - p));
            for r in 0..3 {
                s.jac[(r, c)] = v[r];
                s.jac[(r + 3, c)] = z[r];
            }
        }
        x
    }

    /// Residuals (primary, secondary) and their Jacobians over all n columns.
    fn tasks(
        &self,
        target: &Target,
        x: &Isometry3<f64>,
        jac: &DMatrix<f64>,
        level: Priority,
    ) -> (TaskRows, TaskRows) {
        let ep = target.position - x.translation.vector;
        let eo = target.orientation_residual(x);
        let jp = jac.rows(0, 3).into_owned();
        let mut jo = jac.rows(3, 3).into_owned();
        if target.components == OrientationComponents::Approach {
            let a = x.rotation * Vector3::z();
            let proj = Matrix3::identity() - a * a.transpose();
            jo = DMatrix::from_iterator(3, 3, proj.iter().copied()) * jo;
        }
        let pos = (DVector::from_column_slice(ep.as_slice()), jp);
        let ori = (DVector::from_column_slice(eo.as_slice()), jo);
        match level {
            Priority::OrientationFirst => (ori, pos),
            _ => (pos, ori),
        }
    }

    fn residual_norms(&self, target: &Target, q: &[f64], level: Priority) -> (f64, f64, f64, f64) {
        let x = self.chain.forward_unchecked(q);
        let ep = target.position_error(&x);
        let eo = target.orientation_error(&x);
        match level {
            Priority::OrientationFirst => (eo, ep, ep, eo),
            _ => (ep, eo, ep, eo),
        }
    }

    /// The active-set step: the prioritised step over the free joints (each part capped to
    /// `max_step`), dropping joints on a limit that it pushes outwards and recomputing, until
    /// none is. `secondary = None`: primary only. `freeze_at_limits`: every joint on a limit is
    /// held from the start (for the corrections, which must not undo what the secondary
    /// step pushed onto a limit).
    fn active_set_step(
        &self,
        q: &[f64],
        free: &[usize],
        primary: &TaskRows,
        secondary: Option<&TaskRows>,
        damping: &Damping,
        mu: f64,
        freeze_at_limits: bool,
    ) -> Step {
        let n = q.len();
        let joints = self.chain.joints();
        let max_step = self.options.max_step;
        let cap = |v: DVector<f64>| {
            let c = (v.amax() / max_step).max(1.0);
            v / c
        };
        let at_limit = |j: usize| {
            let l = joints[j].limits;
            let tol = 1e-12 * (1.0 + q[j].abs());
            q[j] <= l.min + tol || q[j] >= l.max - tol
        };
        let mut blocked: Vec<bool> = (0..n).map(|j| freeze_at_limits && at_limit(j)).collect();
        loop {
            let cols: Vec<usize> = free.iter().copied().filter(|&j| !blocked[j]).collect();
            let j1c = primary.1.select_columns(&cols);
            let j2c = secondary.map(|s| (s.1.select_columns(&cols), &s.0));
            let (d1, d2) = prioritized_step(
                &j1c,
                &primary.0,
                j2c.as_ref().map(|(j, e)| (j, *e)),
                damping,
                mu,
            );
            let (d1, d2) = (cap(d1), cap(d2));
            // Projected descent direction of the primary, g = J1ᵀe1 = −∇(½‖e1‖²): on a limit,
            // only the components pointing inside count (first-order KKT test).
            let g = primary.1.transpose() * &primary.0;
            let mut gradient: f64 = 0.0;
            for &j in free {
                let l = joints[j].limits;
                let tol = 1e-12 * (1.0 + q[j].abs());
                let gj = g[j];
                let outward =
                    (q[j] <= l.min + tol && gj < 0.0) || (q[j] >= l.max - tol && gj > 0.0);
                if !outward {
                    gradient = gradient.max(gj.abs());
                }
            }
            let mut step = Step {
                dq: DVector::zeros(n),
                dq1: DVector::zeros(n),
                gradient,
                jacobian_scale: j1c.amax(),
            };
            for (k, &j) in cols.iter().enumerate() {
                step.dq1[j] = d1[k];
                step.dq[j] = d1[k] + d2[k];
            }
            let mut changed = false;
            for &j in &cols {
                let l = joints[j].limits;
                let tol = 1e-12 * (1.0 + q[j].abs());
                let dj = step.dq[j];
                if (q[j] <= l.min + tol && dj < 0.0) || (q[j] >= l.max - tol && dj > 0.0) {
                    blocked[j] = true;
                    changed = true;
                }
            }
            if !changed || cols.is_empty() {
                return step;
            }
        }
    }

    /// One descent from `q0` (module docs), in two phases sharing one damping μ adapted as in
    /// Levenberg–Marquardt (÷4 after a full step, ×4 after a shortened one, ×16 after a rejected
    /// one, within [`MU_MIN`, `MU_MAX`]):
    ///
    /// 1. the primary alone, until it is met or settled — its gradient `J1ᵀe1`, projected on the
    ///    limits, vanishes relative to `‖e1‖·max|J1|` — or its step falls below
    ///    `step_tolerance`, or no step helps at `MU_MAX`, or it stalls (improves by less than a
    ///    thousandth of its tolerance plus a thousandth of itself per iteration, for
    ///    [`STALL_ITERATIONS`] iterations: a degenerate minimum — a target on the boundary of
    ///    the reduced workspace — approached sublinearly);
    /// 2. the secondary part `Δq2` of the prioritised step (in the primary's null space): each
    ///    trial point is pulled back onto the primary's optimum by [`CORRECTIONS`] primary-only
    ///    Gauss–Newton steps, each kept only if it helps (a second-order correction), and is
    ///    accepted when the secondary decreases (Armijo) while the primary residual stays within
    ///    its phase-1 value plus a thousandth of its tolerance; the phase ends when the step
    ///    stops moving or no step helps.
    fn descend(
        &self,
        target: &Target,
        lock: Lock,
        level: Priority,
        q0: &[f64],
        kind: StartKind,
        incumbent: Option<f64>,
    ) -> Run {
        let o = &self.options;
        let n = self.chain.dof();
        let free: Vec<usize> = (0..n).filter(|&j| j != lock.joint).collect();
        let (tol1, tol2) = match level {
            Priority::OrientationFirst => (o.orientation_tolerance, o.position_tolerance),
            _ => (o.position_tolerance, o.orientation_tolerance),
        };
        let mut ctx = Descent {
            ik: self,
            target,
            level,
            free: &free,
            damping: Damping {
                max_damping: o.max_damping,
                threshold: o.damping_threshold,
                rank_tolerance: o.rank_tolerance,
            },
            s: Scratch {
                frames: vec![Isometry3::identity(); n],
                jac: DMatrix::zeros(6, n),
                trial: vec![0.0; n],
                corrected: vec![0.0; n],
            },
        };
        let mut q = q0.to_vec();
        let mut mu = o.initial_damping;
        let mut it = 0;
        let mut settled = self.primary_phase(&mut ctx, &mut q, &mut mu, &mut it, tol1);
        let mut converged = false;
        let n1_phase1 = ctx.tasks_at(&q).0.0.norm();
        if settled && incumbent.is_some_and(|b| n1_phase1 > b + tol1) {
            // Dominated: a worse primary than a finished start's; the secondary is moot.
            converged = true;
            settled = false;
        }
        if settled {
            let bound = n1_phase1 * (1.0 + 1e-9) + 1e-3 * tol1;
            mu = mu.min(o.initial_damping);
            converged = self.secondary_phase(&mut ctx, &mut q, mu, &mut it, bound, tol2);
        }
        if converged {
            self.polish(&mut ctx, &mut q);
        }
        let (_, _, ep, eo) = self.residual_norms(target, &q, level);
        Run {
            q,
            ep,
            eo,
            iterations: it,
            converged,
            start: kind,
        }
    }

    /// Phase 1 of [`Self::descend`]: the primary task alone, by damped active-set steps with a
    /// line search, from `q` (updated), with the damping `mu` and the iteration count `it`
    /// carried on. True when it settled (stationary, or no step helps); false when it ran out of
    /// iterations.
    fn primary_phase(
        &self,
        ctx: &mut Descent<'_>,
        q: &mut [f64],
        mu: &mut f64,
        it: &mut usize,
        tol1: f64,
    ) -> bool {
        let o = &self.options;
        let free = ctx.free;
        let mut stall = Stall::new(1e-3 * tol1);
        while *it < o.max_iterations {
            *it += 1;
            let (t1, t2) = ctx.tasks_at(q);
            let n1 = t1.0.norm();
            if stall.update(n1) {
                // Creeping towards a degenerate minimum: what is left to gain per iteration is
                // far below the tolerance.
                return true;
            }
            let step = self.active_set_step(q, free, &t1, None, &ctx.damping, *mu, false);
            if n1 <= 1e-3 * tol1
                || step.gradient <= o.settle_tolerance * n1 * step.jacobian_scale.max(1e-12)
            {
                return true;
            }
            match ctx.primary_search(q, &step.dq, &t1, &t2) {
                Some(full) => {
                    let size = q
                        .iter()
                        .zip(&ctx.s.trial)
                        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
                    q.copy_from_slice(&ctx.s.trial);
                    *mu = if full {
                        (*mu / 4.0).max(MU_MIN)
                    } else {
                        (*mu * 4.0).min(MU_MAX)
                    };
                    if size < o.step_tolerance {
                        // No meaningful motion left: stationary to working precision.
                        return true;
                    }
                }
                None if *mu >= MU_MAX => {
                    return true;
                }
                None => *mu = (*mu * 16.0).min(MU_MAX),
            }
        }
        false
    }

    /// Phase 2 of [`Self::descend`]: the secondary task within the primary's freedom, each
    /// accepted point keeping the primary residual within `bound`. True when it converged.
    fn secondary_phase(
        &self,
        ctx: &mut Descent<'_>,
        q: &mut [f64],
        mut mu: f64,
        it: &mut usize,
        bound: f64,
        tol2: f64,
    ) -> bool {
        let o = &self.options;
        let free = ctx.free;
        let mut stall = Stall::new(1e-3 * tol2);
        while *it < 2 * o.max_iterations {
            *it += 1;
            let (t1, t2) = ctx.tasks_at(q);
            if stall.update(t2.0.norm()) {
                return true;
            }
            if t2.0.norm() <= 1e-3 * tol2 {
                return true;
            }
            let step = self.active_set_step(q, free, &t1, Some(&t2), &ctx.damping, mu, false);
            let dq2 = &step.dq - &step.dq1;
            if dq2.amax() < o.step_tolerance {
                return true;
            }
            match ctx.secondary_search(q, &dq2, &t1, &t2, bound) {
                Some((size, full)) => {
                    q.copy_from_slice(&ctx.s.corrected);
                    mu = if full {
                        (mu / 4.0).max(MU_MIN)
                    } else {
                        (mu * 4.0).min(MU_MAX)
                    };
                    if size < o.step_tolerance {
                        return true;
                    }
                }
                None if mu >= 1.0 => {
                    return true;
                }
                None => mu = (mu * 16.0).min(MU_MAX),
            }
        }
        false
    }

    /// Polish: primary-only Gauss–Newton steps remove what drift is left.
    fn polish(&self, ctx: &mut Descent<'_>, q: &mut [f64]) {
        let o = &self.options;
        let free = ctx.free;
        for _ in 0..POLISH_ITERATIONS {
            let (t1, t2) = ctx.tasks_at(q);
            let step = self.active_set_step(q, free, &t1, None, &ctx.damping, MU_MIN, false);
            match ctx.primary_search(q, &step.dq, &t1, &t2) {
                Some(_) => {
                    let size = q
                        .iter()
                        .zip(&ctx.s.trial)
                        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
                    q.copy_from_slice(&ctx.s.trial);
                    if size < o.step_tolerance {
                        break;
                    }
                }
                None => break,
            }
        }
    }
}

/// The best run meets the request's bound: the pose within `tolerance` (or the position
/// tolerance) and the orientation tolerance, or the primary task within `tolerance` if given;
/// else [`AccommodationError::Unreachable`] with what was reached.
fn check_bound(
    req: &LockedIkRequest,
    best: &Run,
    position_tolerance: f64,
    orientation_tolerance: f64,
) -> Result<()> {
    let unreachable = |bound: f64| AccommodationError::Unreachable {
        priority: req.priority,
        position_error: best.ep,
        orientation_error: best.eo,
        bound,
        q: best.q.clone(),
    };
    match req.priority {
        Priority::Pose => {
            let bound = req.tolerance.unwrap_or(position_tolerance);
            if best.ep > bound || best.eo > orientation_tolerance {
                return Err(unreachable(bound));
            }
        }
        Priority::PositionFirst => {
            if let Some(b) = req.tolerance
                && best.ep > b
            {
                return Err(unreachable(b));
            }
        }
        Priority::OrientationFirst => {
            if let Some(b) = req.tolerance
                && best.eo > b
            {
                return Err(unreachable(b));
            }
        }
    }
    Ok(())
}

/// One active-set step.
struct Step {
    /// The whole step over all n joints [rad].
    dq: DVector<f64>,
    /// Its primary part [rad].
    dq1: DVector<f64>,
    /// ‖J1ᵀe1‖∞ over the free joints, projected on the limits (components pushing a joint
    /// on a limit outwards dropped).
    gradient: f64,
    /// max |J1| over those joints.
    jacobian_scale: f64,
}

/// Bounds of the Levenberg–Marquardt damping μ.
const MU_MIN: f64 = 1e-12;
const MU_MAX: f64 = 1e3;
/// Consecutive iterations of negligible progress that end a phase.
const STALL_ITERATIONS: usize = 10;
/// Relative improvement per iteration below which progress counts as negligible.
const STALL_RELATIVE: f64 = 1e-3;

/// Stagnation test: a residual norm that improves by less than `tiny` + [`STALL_RELATIVE`] of
/// itself for [`STALL_ITERATIONS`] iterations in a row.
struct Stall {
    tiny: f64,
    last: f64,
    count: usize,
}

impl Stall {
    fn new(tiny: f64) -> Self {
        Self {
            tiny,
            last: f64::INFINITY,
            count: 0,
        }
    }

    /// Feeds the current residual norm; true when the phase has stalled.
    fn update(&mut self, r: f64) -> bool {
        if self.last - r < self.tiny + STALL_RELATIVE * r {
            self.count += 1;
        } else {
            self.count = 0;
        }
        self.last = self.last.min(r);
        self.count >= STALL_ITERATIONS
    }
}

/// Primary-only Gauss–Newton steps after a descent.
const POLISH_ITERATIONS: usize = 20;
/// Primary-only Gauss–Newton corrections of each phase-2 trial point.
const CORRECTIONS: usize = 2;
/// Armijo's sufficient-decrease constant.
const ARMIJO: f64 = 1e-4;
/// Smallest step fraction of the backtracking.
const MIN_ALPHA: f64 = 1e-6;

/// The first-order decrease `eᵀ J (q' − q)` of `½‖e‖²` along the displacement actually taken.
fn actual_decrease(e: &DVector<f64>, j: &DMatrix<f64>, q: &[f64], trial: &[f64]) -> f64 {
    let d = DVector::from_iterator(q.len(), q.iter().zip(trial).map(|(a, b)| b - a));
    e.dot(&(j * d))
}

/// The context of one descent.
struct Descent<'a> {
    ik: &'a LockedIk,
    target: &'a Target,
    level: Priority,
    free: &'a [usize],
    damping: Damping,
    s: Scratch,
}

impl Descent<'_> {
    fn tasks_at(&mut self, q: &[f64]) -> (TaskRows, TaskRows) {
        let x = self.ik.pose_and_jacobian(q, &mut self.s);
        self.ik.tasks(self.target, &x, &self.s.jac, self.level)
    }

    fn clamp_into(&self, q: &[f64], dq: &DVector<f64>, alpha: f64, out: &mut [f64]) {
        out.copy_from_slice(q);
        let joints = self.ik.chain.joints();
        for &j in self.free {
            out[j] = joints[j].limits.clamp(q[j] + alpha * dq[j]);
        }
    }

    /// Backtracking with Armijo on the primary; leaves the point in `s.trial`; returns
    /// whether the full step was taken.
    fn primary_search(
        &mut self,
        q: &[f64],
        dq: &DVector<f64>,
        t1: &TaskRows,
        _t2: &TaskRows,
    ) -> Option<bool> {
        let pred = t1.0.dot(&(&t1.1 * dq));
        if pred <= 0.0 {
            return None;
        }
        let f1 = 0.5 * t1.0.norm_squared();
        let mut alpha = 1.0;
        let mut trial = std::mem::take(&mut self.s.trial);
        let mut result = None;
        while alpha >= MIN_ALPHA {
            self.clamp_into(q, dq, alpha, &mut trial);
            // Armijo on the displacement actually taken (projected onto the limits).
            let taken = actual_decrease(&t1.0, &t1.1, q, &trial);
            let (m1, _, _, _) = self.ik.residual_norms(self.target, &trial, self.level);
            if taken > 0.0 && 0.5 * m1 * m1 <= f1 - ARMIJO * taken {
                result = Some(alpha == 1.0);
                break;
            }
            alpha *= 0.5;
        }
        self.s.trial = trial;
        result
    }

    /// Backtracking on the secondary, each trial corrected back onto the primary; leaves the
    /// point in `s.corrected`; returns the step's ∞-norm and whether the full step was taken.
    fn secondary_search(
        &mut self,
        q: &[f64],
        dq: &DVector<f64>,
        _t1: &TaskRows,
        t2: &TaskRows,
        bound: f64,
    ) -> Option<(f64, bool)> {
        let pred = t2.0.dot(&(&t2.1 * dq));
        if pred <= 0.0 {
            return None;
        }
        let f2 = 0.5 * t2.0.norm_squared();
        let mut alpha = 1.0;
        let mut trial = std::mem::take(&mut self.s.trial);
        let mut result = None;
        while alpha >= MIN_ALPHA {
            self.clamp_into(q, dq, alpha, &mut trial);
            for _ in 0..CORRECTIONS {
                let (m_now, ..) = self.ik.residual_norms(self.target, &trial, self.level);
                if m_now <= bound {
                    break;
                }
                let (c1, _) = self.tasks_at(&trial);
                let step = self.ik.active_set_step(
                    &trial,
                    self.free,
                    &c1,
                    None,
                    &self.damping,
                    MU_MIN,
                    true,
                );
                let mut next = trial.clone();
                self.clamp_into(&trial, &step.dq, 1.0, &mut next);
                let (m_next, ..) = self.ik.residual_norms(self.target, &next, self.level);
                if m_next < m_now {
                    trial = next;
                }
            }
            let (m1, m2, _, _) = self.ik.residual_norms(self.target, &trial, self.level);
            let taken = actual_decrease(&t2.0, &t2.1, q, &trial);
            if m1 <= bound && taken > 0.0 && 0.5 * m2 * m2 <= f2 - ARMIJO * taken {
                let size = q
                    .iter()
                    .zip(&trial)
                    .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
                self.s.corrected.copy_from_slice(&trial);
                result = Some((size, alpha == 1.0));
                break;
            }
            alpha *= 0.5;
        }
        self.s.trial = trial;
        result
    }
}
