//! Numeric inverse kinematics for any revolute chain: Levenberg–Marquardt (damped least
//! squares with adaptive damping) projected onto the joint-limit box, with seeded restarts.
//!
//! Each iteration solves `(JᵀJ + λI) δq = Jᵀe` for the task residual `e` and its Jacobian `J`
//! (Wampler 1986; Nakamura & Hanafusa 1986; Madsen, Nielsen & Tingleff 2004 for the damping
//! update). The step is accepted when it lowers the cost `½|e|²`, then λ shrinks; otherwise λ
//! grows and the step is recomputed. Joints are kept inside their limits by clamping the trial
//! configuration, and a joint sitting on a limit while the gradient pushes it outward is frozen
//! for the step (a projected, active-set LM). When an attempt stalls, the solver restarts from
//! a random configuration inside the limits (ChaCha8, seeded by [`IkOptions::seed`]).
//!
//! The task ([`TaskAxes`]) selects the rows: the tool position only, the position plus the
//! direction of one tool axis (what a 5-joint arm can hold: position + approach vector), or the
//! full pose. A target the arm cannot meet within its limits ends in
//! [`KinematicsError::NotConverged`] carrying the best errors and configuration — never in a
//! success.
//!
//! ```
//! use ftarm_kinematics::numeric_ik::{self, IkOptions, TaskAxes};
//! use ftarm_kinematics::{KinematicsError, Robot};
//! use nalgebra::{Isometry3, Vector3};
//! let robot = Robot::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/sirts.json"))?;
//! let chain = robot.chain();
//! // Position + approach vector of the pose at (60°, −4°, 45°, −31°, 0°), from q = 0.
//! let q: Vec<f64> = [60.0_f64, -4.0, 45.0, -31.0, 0.0].iter().map(|d| d.to_radians()).collect();
//! let target = chain.forward(&q)?;
//! let opts = IkOptions { task: TaskAxes::PositionAndAxis(Vector3::z_axis()), ..IkOptions::default() };
//! let rep = numeric_ik::solve(chain, &target, &[0.0; 5], &opts)?;
//! assert!(rep.converged && rep.position_error <= 1e-6);
//! // 2 m away is out of reach: an error carrying the best error, not a success.
//! let far = Isometry3::translation(2.0, 0.0, 0.7);
//! let pos = IkOptions { task: TaskAxes::Position, ..IkOptions::default() };
//! assert!(matches!(
//!     numeric_ik::solve(chain, &far, &[0.0; 5], &pos),
//!     Err(KinematicsError::NotConverged { position_error, .. }) if position_error > 1.0
//! ));
//! # Ok::<(), KinematicsError>(())
//! ```

use crate::chain::Chain;
use crate::closed_ik::rotation_angle;
use crate::error::{KinematicsError, Result};
use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, Matrix6xX, Unit, Vector3, Vector6};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The components of the tool pose the solver must meet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TaskAxes {
    /// The tool position only (3 equations).
    Position,
    /// The tool position and the direction of one tool axis, given in the tool frame (5
    /// independent equations): `PositionAndAxis(Vector3::z_axis())` asks for position + the
    /// approach vector, which the paper's 5R arm can meet.
    PositionAndAxis(Unit<Vector3<f64>>),
    /// Position and full orientation (6 equations).
    Pose,
}

/// Tunables of the numeric IK. Every field has a documented default.
#[derive(Debug, Clone, PartialEq)]
pub struct IkOptions {
    /// Which components of the target to meet. Default [`TaskAxes::Pose`].
    pub task: TaskAxes,
    /// Converged when the position error is at most this [m]. Default 1e-6.
    pub position_tolerance: f64,
    /// … and the orientation error (of the task's axes) at most this [rad]. Default 1e-6.
    pub orientation_tolerance: f64,
    /// Iterations per attempt. Default 100.
    pub max_iterations: usize,
    /// Random restarts after the first attempt (from the seed). Default 32.
    pub restarts: usize,
    /// Seed of the restarts' random configurations (ChaCha8). Default 0.
    pub seed: u64,
    /// Initial damping λ [m²]. Default 1e-3.
    pub initial_damping: f64,
    /// λ is multiplied by this after an accepted step. Default 0.3.
    pub damping_decrease: f64,
    /// λ is multiplied by this after a rejected step. Default 10.
    pub damping_increase: f64,
    /// λ never falls below this [m²]. Default 1e-9.
    pub min_damping: f64,
    /// An attempt has stalled when λ exceeds this [m²]. Default 1e6.
    pub max_damping: f64,
    /// Largest change of any joint in one step [rad]. Default 0.5.
    pub max_step: f64,
    /// An attempt has stalled when an accepted step moves no joint more than this [rad].
    /// Default 1e-12.
    pub step_tolerance: f64,
    /// Length that weighs one radian of orientation error against metres of position error in
    /// the least-squares cost [m/rad]. Default 0.5 (about the reach of the paper's arm).
    pub orientation_weight: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            task: TaskAxes::Pose,
            position_tolerance: 1e-6,
            orientation_tolerance: 1e-6,
            max_iterations: 100,
            restarts: 32,
            seed: 0,
            initial_damping: 1e-3,
            damping_decrease: 0.3,
            damping_increase: 10.0,
            min_damping: 1e-9,
            max_damping: 1e6,
            max_step: 0.5,
            step_tolerance: 1e-12,
            orientation_weight: 0.5,
        }
    }
}

/// Outcome of a numeric IK solve.
#[derive(Debug, Clone, PartialEq)]
pub struct IkReport {
    /// The configuration (always inside the joint limits) [rad].
    pub q: Vec<f64>,
    /// Iterations run, all attempts together.
    pub iterations: usize,
    /// Attempts made (1 + restarts used).
    pub attempts: usize,
    /// Distance between the tool and the target position [m].
    pub position_error: f64,
    /// Orientation error on the task's axes [rad]: the rotation angle to the target
    /// ([`TaskAxes::Pose`]), the angle between the tool axis and its target direction
    /// ([`TaskAxes::PositionAndAxis`]), 0 for [`TaskAxes::Position`].
    pub orientation_error: f64,
    /// Whether both errors are within the tolerances.
    pub converged: bool,
}

/// Scratch memory of the solver for a chain of n joints (the solve loop allocates nothing).
#[derive(Debug, Clone)]
pub struct IkData {
    frames: Vec<Isometry3<f64>>,
    jac: Matrix6xX<f64>,
    task_jac: Matrix6xX<f64>,
    a: DMatrix<f64>,
    l: DMatrix<f64>,
    g: DVector<f64>,
    delta: DVector<f64>,
    frozen: Vec<bool>,
    fixed: Vec<bool>,
    fixed_delta: Vec<f64>,
    q: Vec<f64>,
    trial: Vec<f64>,
    best: Vec<f64>,
}

impl IkData {
    /// Scratch for a chain of `dof` joints.
    pub fn new(dof: usize) -> Self {
        Self {
            frames: vec![Isometry3::identity(); dof],
            jac: Matrix6xX::zeros(dof),
            task_jac: Matrix6xX::zeros(dof),
            a: DMatrix::zeros(dof, dof),
            l: DMatrix::zeros(dof, dof),
            g: DVector::zeros(dof),
            delta: DVector::zeros(dof),
            frozen: vec![false; dof],
            fixed: vec![false; dof],
            fixed_delta: vec![0.0; dof],
            q: vec![0.0; dof],
            trial: vec![0.0; dof],
            best: vec![0.0; dof],
        }
    }
}

/// Solves for a configuration reaching `target` (tool pose `X_0E`) from `seed` [rad] (projected
/// into the limits first). Ok only when converged; otherwise
/// [`KinematicsError::NotConverged`] with the best errors and configuration.
pub fn solve(
    chain: &Chain,
    target: &Isometry3<f64>,
    seed: &[f64],
    opts: &IkOptions,
) -> Result<IkReport> {
    let mut data = IkData::new(chain.dof());
    let r = solve_best_effort(chain, &mut data, target, seed, opts)?;
    if r.converged {
        Ok(r)
    } else {
        Err(KinematicsError::NotConverged {
            iterations: r.iterations,
            position_error: r.position_error,
            orientation_error: r.orientation_error,
            best_q: r.q,
        })
    }
}

/// Like [`solve`] but returns the best configuration found even when it does not converge
/// (`converged == false`), reusing `data`. Errors only on bad input (wrong length, NaN seed or
/// target, zero task axis).
pub fn solve_best_effort(
    chain: &Chain,
    data: &mut IkData,
    target: &Isometry3<f64>,
    seed: &[f64],
    opts: &IkOptions,
) -> Result<IkReport> {
    chain.check_q(seed)?;
    check_target(target, opts)?;
    assert_eq!(data.q.len(), chain.dof(), "IkData made for another chain");
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let mut best_cost = f64::INFINITY;
    let mut best_err = (f64::INFINITY, f64::INFINITY);
    let mut iterations = 0;
    let mut attempts = 0;
    for attempt in 0..=opts.restarts {
        attempts += 1;
        if attempt == 0 {
            data.q.copy_from_slice(seed);
        } else {
            for (v, j) in data.q.iter_mut().zip(chain.joints()) {
                // One turn for a continuous joint (its limits are ±∞).
                let l = j.limits.span();
                *v = if l.width() > 0.0 {
                    rng.random_range(l.min..=l.max)
                } else {
                    l.min
                };
            }
        }
        chain.clamp_to_limits(&mut data.q);
        let (cost, err, iters) = attempt_lm(chain, data, target, opts);
        iterations += iters;
        if cost < best_cost {
            best_cost = cost;
            best_err = err;
            data.best.copy_from_slice(&data.q);
        }
        if converged(best_err, opts) {
            break;
        }
    }
    Ok(IkReport {
        q: data.best.clone(),
        iterations,
        attempts,
        position_error: best_err.0,
        orientation_error: best_err.1,
        converged: converged(best_err, opts),
    })
}

fn converged((p, o): (f64, f64), opts: &IkOptions) -> bool {
    p <= opts.position_tolerance && o <= opts.orientation_tolerance
}

fn check_target(target: &Isometry3<f64>, opts: &IkOptions) -> Result<()> {
    let finite = target.translation.vector.iter().all(|v| v.is_finite())
        && target.rotation.coords.iter().all(|v| v.is_finite());
    if !finite {
        return Err(KinematicsError::InvalidTarget {
            reason: "target pose is not finite".to_owned(),
        });
    }
    if let TaskAxes::PositionAndAxis(u) = opts.task
        && !(u.iter().all(|v| v.is_finite()) && (u.norm() - 1.0).abs() < 1e-9)
    {
        return Err(KinematicsError::InvalidTarget {
            reason: "task axis is not a finite unit vector".to_owned(),
        });
    }
    Ok(())
}

/// One LM attempt from `data.q`; leaves its final configuration in `data.q` and returns
/// (cost, (position error, orientation error), iterations).
fn attempt_lm(
    chain: &Chain,
    data: &mut IkData,
    target: &Isometry3<f64>,
    opts: &IkOptions,
) -> (f64, (f64, f64), usize) {
    let n = chain.dof();
    let mut lambda = opts.initial_damping;
    let x = chain.jacobian_into(&data.q, &mut data.frames, &mut data.jac);
    let (mut e, mut err) = residual(&x, target, opts);
    let mut cost = 0.5 * e.norm_squared();
    let mut iters = 0;
    while iters < opts.max_iterations && !converged(err, opts) {
        iters += 1;
        task_jacobian(&x_of(chain, data), &data.jac, opts, &mut data.task_jac);
        data.task_jac.tr_mul_to(&data.task_jac, &mut data.a);
        data.task_jac.tr_mul_to(&e, &mut data.g);
        for (i, j) in chain.joints().iter().enumerate() {
            let q = data.q[i];
            data.frozen[i] =
                (q <= j.limits.min && data.g[i] < 0.0) || (q >= j.limits.max && data.g[i] > 0.0);
        }
        let mut accepted = false;
        let mut stalled = false;
        while lambda <= opts.max_damping {
            let q = std::mem::take(&mut data.q);
            let ok = damped_step(data, &q, chain, lambda);
            data.q = q;
            if !ok {
                lambda *= opts.damping_increase;
                continue;
            }
            let biggest = data.delta.amax();
            let scale = if biggest > opts.max_step {
                opts.max_step / biggest
            } else {
                1.0
            };
            for i in 0..n {
                data.trial[i] = data.q[i] + scale * data.delta[i];
            }
            chain.clamp_to_limits(&mut data.trial);
            let xt = chain.forward_unchecked(&data.trial);
            let (et, errt) = residual(&xt, target, opts);
            let cost_t = 0.5 * et.norm_squared();
            if cost_t < cost {
                let moved = data
                    .trial
                    .iter()
                    .zip(&data.q)
                    .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
                data.q.copy_from_slice(&data.trial);
                (e, err, cost) = (et, errt, cost_t);
                lambda = (lambda * opts.damping_decrease).max(opts.min_damping);
                accepted = true;
                stalled = moved <= opts.step_tolerance;
                break;
            }
            lambda *= opts.damping_increase;
        }
        if !accepted || stalled {
            break;
        }
        chain.jacobian_into(&data.q, &mut data.frames, &mut data.jac);
    }
    (cost, err, iters)
}

/// The tool pose of the configuration whose frames are in `data.frames`.
fn x_of(chain: &Chain, data: &IkData) -> Isometry3<f64> {
    data.frames[chain.dof() - 1] * chain.tool()
}

/// The damped step with bounds: solves `(A + λI) δ = g` with frozen joints held at δ = 0;
/// a joint whose step would leave its limits is then fixed to move exactly onto the limit and
/// the others are solved again (at most n rounds), so the step stays inside the box.
/// False when the damped matrix is not positive definite.
fn damped_step(data: &mut IkData, q: &[f64], chain: &Chain, lambda: f64) -> bool {
    let n = q.len();
    for i in 0..n {
        data.fixed[i] = data.frozen[i];
        data.fixed_delta[i] = 0.0;
    }
    for _ in 0..=n {
        if !solve_free(data, lambda, n) {
            return false;
        }
        let mut changed = false;
        for i in 0..n {
            if data.fixed[i] {
                continue;
            }
            let to = q[i] + data.delta[i];
            let lim = chain.joints()[i].limits;
            if !lim.contains(to) {
                data.fixed[i] = true;
                data.fixed_delta[i] = lim.clamp(to) - q[i];
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    for i in 0..n {
        if data.fixed[i] {
            data.delta[i] = data.fixed_delta[i];
        }
    }
    true
}

/// Solves the free joints' rows of `(A + λI) δ = g − A_fixed δ_fixed` by a Cholesky
/// factorisation in the scratch matrix `l` (no allocation); fixed joints get rows of the
/// identity and δ = their fixed value is substituted afterwards.
fn solve_free(data: &mut IkData, lambda: f64, n: usize) -> bool {
    let IkData {
        a,
        l,
        g,
        delta,
        fixed,
        fixed_delta,
        ..
    } = data;
    for i in 0..n {
        for j in 0..=i {
            l[(i, j)] = if fixed[i] || fixed[j] {
                if i == j { 1.0 } else { 0.0 }
            } else if i == j {
                a[(i, i)] + lambda
            } else {
                a[(i, j)]
            };
        }
        delta[i] = if fixed[i] {
            0.0
        } else {
            let coupling: f64 = (0..n)
                .filter(|&k| fixed[k])
                .map(|k| a[(i, k)] * fixed_delta[k])
                .sum();
            g[i] - coupling
        };
    }
    // In-place Cholesky L·Lᵀ (lower triangle).
    for j in 0..n {
        let mut s = l[(j, j)];
        for k in 0..j {
            s -= l[(j, k)] * l[(j, k)];
        }
        if !(s > 0.0 && s.is_finite()) {
            return false;
        }
        let d = s.sqrt();
        l[(j, j)] = d;
        for i in j + 1..n {
            let mut s = l[(i, j)];
            for k in 0..j {
                s -= l[(i, k)] * l[(j, k)];
            }
            l[(i, j)] = s / d;
        }
    }
    // L y = g, then Lᵀ δ = y.
    for i in 0..n {
        let mut s = delta[i];
        for k in 0..i {
            s -= l[(i, k)] * delta[k];
        }
        delta[i] = s / l[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = delta[i];
        for k in i + 1..n {
            s -= l[(k, i)] * delta[k];
        }
        delta[i] = s / l[(i, i)];
    }
    true
}

/// The task residual `e` (target − current, orientation rows weighted) and the reported
/// (position error [m], orientation error [rad]).
fn residual(
    x: &Isometry3<f64>,
    target: &Isometry3<f64>,
    opts: &IkOptions,
) -> (Vector6<f64>, (f64, f64)) {
    let dp = target.translation.vector - x.translation.vector;
    let w = opts.orientation_weight;
    let mut e = Vector6::zeros();
    e.fixed_rows_mut::<3>(0).copy_from(&dp);
    let ori = match opts.task {
        TaskAxes::Position => 0.0,
        TaskAxes::PositionAndAxis(u) => {
            let uc = x.rotation * u.into_inner();
            let ut = target.rotation * u.into_inner();
            e.fixed_rows_mut::<3>(3).copy_from(&(w * (ut - uc)));
            uc.cross(&ut).norm().atan2(uc.dot(&ut))
        }
        TaskAxes::Pose => {
            let r = target.rotation * x.rotation.inverse();
            let v = r.scaled_axis();
            e.fixed_rows_mut::<3>(3).copy_from(&(w * v));
            rotation_angle(r.to_rotation_matrix().matrix())
        }
    };
    (e, (dp.norm(), ori))
}

/// The Jacobian of the task quantities (position; weighted orientation rows) with respect to q.
fn task_jacobian(
    x: &Isometry3<f64>,
    jac: &Matrix6xX<f64>,
    opts: &IkOptions,
    out: &mut Matrix6xX<f64>,
) {
    let w = opts.orientation_weight;
    out.fixed_rows_mut::<3>(0)
        .copy_from(&jac.fixed_rows::<3>(0));
    match opts.task {
        TaskAxes::Position => out.fixed_rows_mut::<3>(3).fill(0.0),
        TaskAxes::PositionAndAxis(u) => {
            // d(R u)/dt = ω × (R u) = −[R u]× ω.
            let uc = x.rotation * u.into_inner();
            let m: Matrix3<f64> = -w * uc.cross_matrix();
            for c in 0..jac.ncols() {
                let col = m * jac.fixed_view::<3, 1>(3, c);
                out.fixed_view_mut::<3, 1>(3, c).copy_from(&col);
            }
        }
        TaskAxes::Pose => {
            for c in 0..jac.ncols() {
                let col = w * jac.fixed_view::<3, 1>(3, c);
                out.fixed_view_mut::<3, 1>(3, c).copy_from(&col);
            }
        }
    }
}
