//! Base parameters: the combinations of the standard parameters that the torques identify
//! (Gautier 1991, "Numerical calculation of the base inertial parameters of robots").
//!
//! W, the regressor stacked over seeded random states within the joint limits, is factored by
//! faer's column-pivoted Householder QR, W·P = Q·R. Its numerical rank r counts the |R_kk|
//! above `tolerance`·|R_11|. The first r pivoted columns are the independent parameters π₁; the
//! others, π₂, act on the torques only through β = R₁₁⁻¹·R₁₂: W·π = W₁·(π₁ + β·π₂). So the base
//! parameters are π_b = π₁ + β·π₂, and W₁ is the base regressor.

use crate::error::{IdentError, Result};
use crate::regressor::Regressor;
use faer::Mat;
use ftarm_kinematics::Robot;
use nalgebra::{DMatrix, DVector};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// How the base parameters are found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaseOptions {
    /// Random states stacked (each gives n rows).
    pub states: usize,
    /// Seed of the states.
    pub seed: u64,
    /// Relative rank tolerance on |R_kk| / |R_11|.
    pub tolerance: f64,
    /// Range of the random velocities, ± [rad/s].
    pub velocity: f64,
    /// Range of the random accelerations, ± [rad/s²].
    pub acceleration: f64,
}

impl Default for BaseOptions {
    /// 400 states, seed 0, tolerance 1e-9, ±2 rad/s and ±5 rad/s².
    fn default() -> Self {
        Self {
            states: 400,
            seed: 0,
            tolerance: 1e-9,
            velocity: 2.0,
            acceleration: 5.0,
        }
    }
}

/// Most rows of a stacked regressor (states × joints): 64 MiB of f64 at 100 parameters.
pub const MAX_ROWS: usize = 100_000;

/// The base parameters of an arm.
#[derive(Debug, Clone)]
pub struct BaseParameters {
    /// Indices into π of the independent parameters, in pivot order.
    pub independent: Vec<usize>,
    /// Indices into π of the others.
    pub dependent: Vec<usize>,
    /// β (r × (p − r)): base parameter k is π[independent[k]] + Σ_l β[k, l]·π[dependent[l]].
    pub beta: DMatrix<f64>,
    /// The relative tolerance the rank was taken at.
    pub tolerance: f64,
    /// |R_rr| / |R_11| of the last kept pivot (how far the rank is from the tolerance).
    pub smallest_kept: f64,
    /// |R_(r+1)(r+1)| / |R_11| of the first dropped pivot (0 when none is dropped).
    pub largest_dropped: f64,
}

impl BaseParameters {
    /// Number of base parameters r.
    pub fn rank(&self) -> usize {
        self.independent.len()
    }

    /// π_b = π₁ + β·π₂.
    pub fn of(&self, pi: &DVector<f64>) -> DVector<f64> {
        let p1 = DVector::from_iterator(self.rank(), self.independent.iter().map(|&i| pi[i]));
        let p2 =
            DVector::from_iterator(self.dependent.len(), self.dependent.iter().map(|&i| pi[i]));
        p1 + &self.beta * p2
    }

    /// The base regressor W₁: the independent columns of `y`.
    pub fn reduce(&self, y: &DMatrix<f64>) -> DMatrix<f64> {
        y.select_columns(&self.independent)
    }

    /// [`BaseParameters::reduce`] into `out` (rows of `y` × rank), allocating nothing.
    pub fn reduce_into(&self, y: &DMatrix<f64>, out: &mut DMatrix<f64>) {
        for (c, &i) in self.independent.iter().enumerate() {
            out.column_mut(c).copy_from(&y.column(i));
        }
    }

    /// Base parameter `k` as a sum of named standard ones, `link2.mcx + 0.425·link3.m + …`
    /// (coefficients below `1e-12` left out).
    pub fn describe(&self, k: usize, names: &[String]) -> String {
        let mut s = names[self.independent[k]].clone();
        for (l, &d) in self.dependent.iter().enumerate() {
            let c = self.beta[(k, l)];
            if c.abs() > 1e-12 {
                let sign = if c < 0.0 { " − " } else { " + " };
                s.push_str(&format!("{sign}{:.6}·{}", c.abs(), names[d]));
            }
        }
        s
    }
}

/// One state: (q, q̇, q̈).
pub type State = (Vec<f64>, Vec<f64>, Vec<f64>);

/// `opts.states` seeded random states: q uniform within the limits (one turn for a continuous
/// joint), q̇, q̈ uniform in ±`velocity`, ±`acceleration`.
pub fn random_states(robot: &Robot, opts: &BaseOptions) -> Vec<State> {
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let limits: Vec<_> = robot
        .chain()
        .joints()
        .iter()
        .map(|j| j.limits.span())
        .collect();
    (0..opts.states)
        .map(|_| {
            let mut s: State = Default::default();
            for l in &limits {
                s.0.push(rng.random_range(l.min..=l.max));
                s.1.push(rng.random_range(-opts.velocity..=opts.velocity));
                s.2.push(rng.random_range(-opts.acceleration..=opts.acceleration));
            }
            s
        })
        .collect()
}

/// The regressor stacked over [`random_states`], n rows per state.
pub fn random_stack(reg: &Regressor, robot: &Robot, opts: &BaseOptions) -> Result<DMatrix<f64>> {
    let n = reg.dof();
    let rows = opts.states.saturating_mul(n);
    if rows > MAX_ROWS {
        return Err(IdentError::Budget {
            what: "stacked regressor rows (states × joints)".to_owned(),
            value: rows,
            limit: MAX_ROWS,
        });
    }
    let mut w = DMatrix::zeros(rows, reg.parameters());
    let mut y = DMatrix::zeros(n, reg.parameters());
    for (s, (q, qd, qdd)) in random_states(robot, opts).iter().enumerate() {
        reg.compute_into(q, qd, qdd, &mut y)?;
        w.view_mut((s * n, 0), (n, reg.parameters())).copy_from(&y);
    }
    Ok(w)
}

/// The base parameters of `reg`'s arm, from a seeded random stack (see the module docs).
pub fn base_parameters(
    reg: &Regressor,
    robot: &Robot,
    opts: &BaseOptions,
) -> Result<BaseParameters> {
    let w = random_stack(reg, robot, opts)?;
    if w.nrows() < w.ncols() {
        return Err(IdentError::TooShort {
            samples: w.nrows(),
            parameters: w.ncols(),
        });
    }
    from_stack(&w, opts.tolerance)
}

/// The base parameters of a stacked regressor `w` (rows ≥ columns) at a relative tolerance.
pub fn from_stack(w: &DMatrix<f64>, tolerance: f64) -> Result<BaseParameters> {
    let p = w.ncols();
    let a = Mat::<f64>::from_fn(w.nrows(), p, |i, j| w[(i, j)]);
    let qr = a.col_piv_qr();
    let r = qr.R();
    let (perm, _) = qr.P().arrays();
    let r11 = r[(0, 0)].abs();
    let ratio = |k: usize| {
        if r11 > 0.0 {
            r[(k, k)].abs() / r11
        } else {
            0.0
        }
    };
    let rank = (0..p.min(w.nrows()))
        .take_while(|&k| ratio(k) > tolerance)
        .count();
    let independent: Vec<usize> = perm[..rank].to_vec();
    let dependent: Vec<usize> = perm[rank..].to_vec();
    // β = R₁₁⁻¹·R₁₂ by back substitution (R₁₁ upper triangular, well conditioned by the pivoting).
    let mut beta = DMatrix::zeros(rank, p - rank);
    for c in 0..p - rank {
        for k in (0..rank).rev() {
            let mut s = r[(k, rank + c)];
            for l in k + 1..rank {
                s -= r[(k, l)] * beta[(l, c)];
            }
            beta[(k, c)] = s / r[(k, k)];
        }
    }
    Ok(BaseParameters {
        smallest_kept: if rank > 0 { ratio(rank - 1) } else { 0.0 },
        largest_dropped: if rank < p.min(w.nrows()) {
            ratio(rank)
        } else {
            0.0
        },
        independent,
        dependent,
        beta,
        tolerance,
    })
}
