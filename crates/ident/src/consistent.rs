//! Physically consistent estimates: the LMI formulation of Wensing, Kim & Slotine (2017).
//!
//! A link's ten inertial parameters (m, h = m·c, I at the frame origin) belong to some rigid
//! body with a non-negative mass density if and only if its **pseudo-inertia**
//!
//! ```text
//!     J(π) = [ ½·tr(I)·1 − I   h ]
//!            [      hᵀ         m ]   ⪰ 0
//! ```
//!
//! (Wensing, Kim & Slotine, "Linear matrix inequalities for physically consistent inertial
//! parameter identification: a statistical perspective on the mass distribution", IEEE RA-L
//! 3(1), 2017, Thm. 1). J ≻ 0 gives a positive mass, a positive-definite rotational inertia and
//! its strict triangle inequality at once, and it is linear in π. Friction and armature
//! coefficients are kept positive.
//!
//! The constrained fit minimises the weighted squared torque residual of the base model over
//! the **standard** parameters π (the base ones being π_b = P·π), subject to J_i(π) ≻ ε·1 for
//! every link, plus a small ridge λ‖Π_N(π − π₀)‖² towards the robot file's figures that fixes
//! the directions the data cannot see (Lee, Wensing & Park 2019 use the same kind of prior).
//! Π_N = 1 − Pᵀ(PPᵀ)⁻¹P projects on the null space of P, so the ridge moves no base parameter:
//! the data alone decide those. It is
//! solved by a log-det **barrier method** (Boyd & Vandenberghe 2004, §11.3: Newton steps on
//! t·f(π) − Σ log det J_i − Σ log π_k, t raised tenfold until the duality-gap bound m/t is
//! below the tolerance). Written here rather than with `clarabel`: its SDP cones need a
//! system BLAS/LAPACK (its `sdp-*` features), which CI does not have; the problem is small
//! (4×4 cones, ≤ 10 links), and a dense Newton solve with nalgebra is exact enough.
//!
//! **Least squares returned when it is consistent.** The barrier's central path reaches the
//! optimum only as t → ∞: at a finite t it sits O(1/t) inside the constraints, which moves the
//! base parameters by O(1/t) even where no constraint binds. So, once the barrier has
//! converged, its point is moved the least distance onto P·π = β̂ (the unconstrained optimum,
//! β̂ = G⁻¹b): if that point is consistent (every J_i ≻ 0, the positive columns > 0), the
//! true optimum is β̂ itself, and it is returned as it is, with
//! [`ConsistentFit::least_squares`] set. On noise-free data from a physically consistent arm
//! this gives the least-squares solution exactly rather than one O(1/t) away.
//!
//! Whether plain least squares was consistent is answered by the same solver: the nearest
//! consistent base parameters to β̂ in the metric of its standard deviations
//! ([`nearest_consistent`]); the distance is exactly 0 when β̂ itself has a consistent π (found
//! as above).

use crate::base::BaseParameters;
use crate::error::{IdentError, Result};
use crate::regressor::{LINK_PARAMETERS, Regressor};
use nalgebra::{DMatrix, DVector, Matrix4};

/// Settings of the constrained fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConsistencyOptions {
    /// Margin: J_i ⪰ `margin`·1 [kg·m² and kg alike].
    pub margin: f64,
    /// Ridge weight towards the prior on the null space of P (it moves no base parameter),
    /// relative to the mean diagonal of the data's Gram matrix in [`fit`], to the least weight
    /// in [`nearest_consistent`].
    pub ridge: f64,
    /// Stop when the duality-gap bound m/t falls below `gap` times the prior's objective.
    pub gap: f64,
    /// Newton steps allowed in all.
    pub max_newton: usize,
    /// Newton steps allowed per centring (the barrier method needs only approximate centres).
    pub max_centring: usize,
}

impl Default for ConsistencyOptions {
    /// Margin 1e-8, ridge 1e-8, gap 1e-12, 2000 Newton steps, 60 per centring.
    fn default() -> Self {
        Self {
            margin: 1e-8,
            ridge: 1e-8,
            gap: 1e-12,
            max_newton: 2000,
            max_centring: 60,
        }
    }
}

/// The pseudo-inertia J of one link's ten parameters (Pinocchio's order: m, h_x, h_y, h_z,
/// I_xx, I_xy, I_yy, I_xz, I_yz, I_zz at the frame origin).
pub fn pseudo_inertia(p: &[f64]) -> Matrix4<f64> {
    let (m, hx, hy, hz) = (p[0], p[1], p[2], p[3]);
    let (ixx, ixy, iyy, ixz, iyz, izz) = (p[4], p[5], p[6], p[7], p[8], p[9]);
    let half = 0.5 * (ixx + iyy + izz);
    Matrix4::new(
        half - ixx,
        -ixy,
        -ixz,
        hx,
        -ixy,
        half - iyy,
        -iyz,
        hy,
        -ixz,
        -iyz,
        half - izz,
        hz,
        hx,
        hy,
        hz,
        m,
    )
}

/// Per link, the smallest eigenvalue of its pseudo-inertia (> 0: physically consistent).
pub fn link_margins(pi: &DVector<f64>, links: usize) -> Vec<f64> {
    (0..links)
        .map(|l| {
            let p = &pi.as_slice()[l * LINK_PARAMETERS..(l + 1) * LINK_PARAMETERS];
            pseudo_inertia(p).symmetric_eigenvalues().min()
        })
        .collect()
}

/// The columns of `reg` that must stay positive: viscous, Coulomb and armature.
pub fn positive_columns(reg: &Regressor) -> Vec<usize> {
    reg.names()
        .iter()
        .enumerate()
        .filter(|(_, n)| n.ends_with(".fv") || n.ends_with(".fc") || n.ends_with(".Ia"))
        .map(|(i, _)| i)
        .collect()
}

/// P with π_b = P·π (r × p).
pub fn base_map(base: &BaseParameters, parameters: usize) -> DMatrix<f64> {
    let mut p = DMatrix::zeros(base.rank(), parameters);
    for (k, &i) in base.independent.iter().enumerate() {
        p[(k, i)] = 1.0;
    }
    for (l, &d) in base.dependent.iter().enumerate() {
        for k in 0..base.rank() {
            p[(k, d)] = base.beta[(k, l)];
        }
    }
    p
}

/// The constraints: `links` pseudo-inertias and the columns in `positive`.
#[derive(Debug, Clone)]
pub struct Constraints {
    /// Number of links (the first 10·links parameters).
    pub links: usize,
    /// Parameters kept positive.
    pub positive: Vec<usize>,
    /// Margin ε of J_i ⪰ ε·1 and π_k ≥ ε.
    pub margin: f64,
}

impl Constraints {
    /// The constraints of `reg`'s parameter vector.
    pub fn of(reg: &Regressor, margin: f64) -> Self {
        Self {
            links: reg.dof(),
            positive: positive_columns(reg),
            margin,
        }
    }

    /// Number of barrier terms' dimensions (m in the gap bound m/t).
    fn degree(&self) -> f64 {
        (4 * self.links + self.positive.len()) as f64
    }

    /// A point strictly inside: each link of `pi` kept where it is inside, else replaced by a
    /// unit-mass point-like body at the origin; each positive column raised to 2ε at least.
    pub fn interior(&self, pi: &DVector<f64>) -> DVector<f64> {
        let mut x = pi.clone();
        for l in 0..self.links {
            let s = l * LINK_PARAMETERS;
            let inside = link_margins(&x, l + 1)[l] > 2.0 * self.margin
                && x.rows(s, LINK_PARAMETERS).iter().all(|v| v.is_finite());
            if !inside {
                let p = [1.0, 0.0, 0.0, 0.0, 0.01, 0.0, 0.01, 0.0, 0.0, 0.01];
                x.rows_mut(s, LINK_PARAMETERS).copy_from_slice(&p);
            }
        }
        for &k in &self.positive {
            if x[k].is_nan() || x[k] <= 2.0 * self.margin {
                x[k] = 2.0 * self.margin.max(1e-6);
            }
        }
        x
    }

    /// Whether `x` is physically consistent: every link's J ≻ 0 (its Cholesky exists) and
    /// every positive column > 0. The margin ε is not asked: it is the barrier's own cushion.
    pub fn holds(&self, x: &DVector<f64>) -> bool {
        x.iter().all(|v| v.is_finite())
            && (0..self.links).all(|l| {
                let p = &x.as_slice()[l * LINK_PARAMETERS..(l + 1) * LINK_PARAMETERS];
                pseudo_inertia(p).cholesky().is_some()
            })
            && self.positive.iter().all(|&k| x[k] > 0.0)
    }

    /// The barrier −Σ log det(J_i − ε1) − Σ log(π_k − ε), or `None` outside.
    fn barrier(&self, x: &DVector<f64>) -> Option<f64> {
        let mut phi = 0.0;
        for l in 0..self.links {
            let j = self.shifted(x, l);
            let c = j.cholesky()?;
            phi -= 2.0 * c.l().diagonal().iter().map(|d| d.ln()).sum::<f64>();
        }
        for &k in &self.positive {
            let s = x[k] - self.margin;
            if s <= 0.0 {
                return None;
            }
            phi -= s.ln();
        }
        Some(phi)
    }

    fn shifted(&self, x: &DVector<f64>, l: usize) -> Matrix4<f64> {
        let p = &x.as_slice()[l * LINK_PARAMETERS..(l + 1) * LINK_PARAMETERS];
        pseudo_inertia(p) - Matrix4::identity() * self.margin
    }

    /// Adds the barrier's gradient and Hessian at `x` (inside) to `g` and `h`.
    fn add_derivatives(&self, x: &DVector<f64>, g: &mut DVector<f64>, h: &mut DMatrix<f64>) {
        let basis: Vec<Matrix4<f64>> = (0..LINK_PARAMETERS)
            .map(|a| {
                let mut e = [0.0; LINK_PARAMETERS];
                e[a] = 1.0;
                pseudo_inertia(&e)
            })
            .collect();
        for l in 0..self.links {
            let ji = self
                .shifted(x, l)
                .try_inverse()
                .unwrap_or_else(Matrix4::zeros);
            let m: Vec<Matrix4<f64>> = basis.iter().map(|e| ji * e).collect();
            let s = l * LINK_PARAMETERS;
            for a in 0..LINK_PARAMETERS {
                g[s + a] -= m[a].trace();
                for b in 0..LINK_PARAMETERS {
                    h[(s + a, s + b)] += (m[a] * m[b]).trace();
                }
            }
        }
        for &k in &self.positive {
            let s = x[k] - self.margin;
            g[k] -= 1.0 / s;
            h[(k, k)] += 1.0 / (s * s);
        }
    }
}

/// A convex quadratic f(π) = ½πᵀHπ − gᵀπ + c over the standard parameters.
#[derive(Debug, Clone)]
pub struct Quadratic {
    /// H (p × p, positive definite with the ridge).
    pub h: DMatrix<f64>,
    /// g.
    pub g: DVector<f64>,
}

impl Quadratic {
    /// ½(Pπ)ᵀG(Pπ) − bᵀPπ + ½λ‖Π_N(π − π₀)‖², from the base-parameter quadratic (G, b),
    /// Π_N the projector on the null space of P ([`null_projector`]). H is positive definite
    /// when G is: a direction either changes P·π (seen by G) or lies in the null space (seen
    /// by the ridge).
    pub fn from_base(
        p: &DMatrix<f64>,
        gram: &DMatrix<f64>,
        b: &DVector<f64>,
        prior: &DVector<f64>,
        lambda: f64,
    ) -> Self {
        let null = null_projector(p) * lambda;
        let h = p.transpose() * gram * p + &null;
        let g = p.transpose() * b + null * prior;
        Self { h, g }
    }

    fn value(&self, x: &DVector<f64>) -> f64 {
        0.5 * x.dot(&(&self.h * x)) - self.g.dot(x)
    }
}

/// Π_N = 1 − Pᵀ(PPᵀ)⁻¹P, the orthogonal projector on the null space of P (r × p, full row
/// rank: PPᵀ = 1 + BBᵀ ⪰ 1 for P = [1 B] up to a column order).
pub fn null_projector(p: &DMatrix<f64>) -> DMatrix<f64> {
    let cols = p.ncols();
    let range = match (p * p.transpose()).cholesky() {
        Some(c) => p.transpose() * c.solve(p),
        None => DMatrix::zeros(cols, cols),
    };
    DMatrix::identity(cols, cols) - range
}

/// `pi` moved the least distance (Euclidean) onto P·π = `beta`: π + Pᵀ(PPᵀ)⁻¹(β − P·π).
pub fn onto_base(p: &DMatrix<f64>, pi: &DVector<f64>, beta: &DVector<f64>) -> Option<DVector<f64>> {
    let c = (p * p.transpose()).cholesky()?;
    Some(pi + p.transpose() * c.solve(&(beta - p * pi)))
}

/// The barrier's point moved onto P·π = `beta` (the unconstrained optimum), if that point is
/// consistent: then `beta` is the constrained optimum too (module docs).
fn exact_at(
    p: &DMatrix<f64>,
    cons: &Constraints,
    pi: &DVector<f64>,
    beta: &DVector<f64>,
) -> Option<DVector<f64>> {
    onto_base(p, pi, beta).filter(|x| cons.holds(x))
}

fn positive_or_one(x: f64) -> f64 {
    if x > 0.0 && x.is_finite() { x } else { 1.0 }
}

/// The barrier method's result.
#[derive(Debug, Clone)]
pub struct Solution {
    /// The consistent standard parameters.
    pub pi: DVector<f64>,
    /// Newton steps taken.
    pub newton_steps: usize,
    /// The final duality-gap bound m/t.
    pub gap: f64,
}

/// Minimises `f` subject to `cons`, from `start` (made interior first).
pub fn solve(
    f: &Quadratic,
    cons: &Constraints,
    start: &DVector<f64>,
    opts: &ConsistencyOptions,
) -> Result<Solution> {
    let mut x = cons.interior(start);
    let scale = f.value(&x).abs().max(f.g.norm() * x.norm()).max(1e-12);
    let mut t = cons.degree() / scale;
    let mut steps = 0;
    loop {
        let budget = opts.max_centring.min(opts.max_newton.saturating_sub(steps));
        steps += centre(f, cons, &mut x, t, budget)?;
        let gap = cons.degree() / t;
        if gap < opts.gap * scale {
            return Ok(Solution {
                pi: x,
                newton_steps: steps,
                gap,
            });
        }
        if steps >= opts.max_newton {
            return Err(IdentError::Signal {
                reason: format!(
                    "the consistent fit did not converge in {steps} Newton steps (gap {gap:.3e})"
                ),
            });
        }
        t *= 10.0;
    }
}

/// Newton's method on t·f + φ from `x`; returns the steps taken.
fn centre(
    f: &Quadratic,
    cons: &Constraints,
    x: &mut DVector<f64>,
    t: f64,
    budget: usize,
) -> Result<usize> {
    let value = |y: &DVector<f64>| cons.barrier(y).map(|phi| t * f.value(y) + phi);
    for step in 0..budget.max(1) {
        let mut g = (&f.h * &*x - &f.g) * t;
        let mut h = &f.h * t;
        cons.add_derivatives(x, &mut g, &mut h);
        let dx = -newton_solve(h, &g)?;
        let decrement = -g.dot(&dx);
        let v0 = value(x).unwrap_or(f64::INFINITY);
        // Centred, or the decrease left is below the rounding of the objective.
        if decrement / 2.0 <= 1e-10 || decrement <= 1e-15 * v0.abs() {
            return Ok(step + 1);
        }
        let mut s = 1.0;
        loop {
            let y = &*x + &dx * s;
            if let Some(v) = value(&y)
                && v <= v0 - 0.25 * s * decrement
            {
                *x = y;
                break;
            }
            s *= 0.5;
            if s < 1e-14 {
                return Ok(step + 1);
            }
        }
    }
    Ok(budget.max(1))
}

/// Solves h·x = g, h symmetric positive definite in exact arithmetic; where rounding makes
/// its Cholesky fail (weights spread over many decades), a diagonal shift of 1e-14, 1e-12, …
/// of its largest diagonal entry is added (a Levenberg step: still a descent direction).
fn newton_solve(h: DMatrix<f64>, g: &DVector<f64>) -> Result<DVector<f64>> {
    let top = h.diagonal().amax();
    let mut shift = 0.0;
    for _ in 0..8 {
        let mut k = h.clone();
        for i in 0..k.nrows() {
            k[(i, i)] += shift;
        }
        if let Some(c) = k.cholesky() {
            return Ok(c.solve(g));
        }
        shift = if shift == 0.0 {
            1e-14 * top
        } else {
            shift * 100.0
        };
    }
    Err(IdentError::Signal {
        reason: "the consistent fit's Newton system is not positive definite".to_owned(),
    })
}

/// The consistent fit to the stacked (weighted) base regressor `w` and torques `tau`.
#[derive(Debug, Clone)]
pub struct ConsistentFit {
    /// The standard parameters (every link consistent).
    pub pi: DVector<f64>,
    /// Their base parameters P·π.
    pub beta: DVector<f64>,
    /// Per link, the smallest eigenvalue of J.
    pub margins: Vec<f64>,
    /// Newton steps.
    pub newton_steps: usize,
    /// Plain least squares was already consistent: `beta` is the least-squares solution
    /// itself (module docs), `pi` a consistent point with those base parameters.
    pub least_squares: bool,
}

impl ConsistentFit {
    /// The fit of a least-squares estimate `beta` found consistent, with `pi` (P·π = β, every
    /// link consistent) from [`nearest_consistent`].
    pub fn from_least_squares(links: usize, beta: DVector<f64>, pi: DVector<f64>) -> Self {
        Self {
            margins: link_margins(&pi, links),
            beta,
            pi,
            newton_steps: 0,
            least_squares: true,
        }
    }
}

/// Fits π to `w`·P·π ≈ `tau` (rows already weighted as wanted) under the LMIs, with the
/// ridge towards `prior` (the robot file's figures; made interior where it is not).
pub fn fit(
    reg: &Regressor,
    base: &BaseParameters,
    w: &DMatrix<f64>,
    tau: &DVector<f64>,
    prior: &DVector<f64>,
    opts: &ConsistencyOptions,
) -> Result<ConsistentFit> {
    let rows = w.nrows().max(1) as f64;
    let gram = w.transpose() * w / rows;
    let b = w.transpose() * tau / rows;
    let p = base_map(base, reg.parameters());
    let cons = Constraints::of(reg, opts.margin);
    let prior = cons.interior(prior);
    let mean = gram.trace() / gram.nrows().max(1) as f64;
    let f = Quadratic::from_base(&p, &gram, &b, &prior, opts.ridge * positive_or_one(mean));
    let sol = solve(&f, &cons, &prior, opts)?;
    // The unconstrained optimum; returned when it has a consistent π.
    let ls = gram.clone().cholesky().map(|c| c.solve(&b));
    if let Some(beta) = ls
        && let Some(pi) = exact_at(&p, &cons, &sol.pi, &beta)
    {
        let mut fit = ConsistentFit::from_least_squares(reg.dof(), beta, pi);
        fit.newton_steps = sol.newton_steps;
        return Ok(fit);
    }
    Ok(ConsistentFit {
        beta: &p * &sol.pi,
        margins: link_margins(&sol.pi, reg.dof()),
        pi: sol.pi,
        newton_steps: sol.newton_steps,
        least_squares: false,
    })
}

/// How far β̂ is from the consistent set, in its standard deviations: the minimum over
/// consistent π of ‖(P·π − β̂)/σ‖ (a Mahalanobis distance with a diagonal covariance).
/// Exactly zero when least squares was already consistent, π then a consistent point with
/// P·π = β̂ (module docs).
pub fn nearest_consistent(
    reg: &Regressor,
    base: &BaseParameters,
    beta: &DVector<f64>,
    std: &DVector<f64>,
    prior: &DVector<f64>,
    opts: &ConsistencyOptions,
) -> Result<(f64, DVector<f64>)> {
    let r = base.rank();
    let inv = DVector::from_fn(r, |k, _| {
        let s = std[k].max(1e-12 * beta[k].abs()).max(f64::MIN_POSITIVE);
        1.0 / (s * s)
    });
    let gram = DMatrix::from_diagonal(&inv);
    let b = inv.component_mul(beta);
    let p = base_map(base, reg.parameters());
    let cons = Constraints::of(reg, opts.margin);
    let prior = cons.interior(prior);
    // The ridge acts on the null space of P only; scaled by the least weight so that it does
    // not dominate the Newton systems.
    let least = inv.iter().copied().fold(f64::INFINITY, f64::min);
    let f = Quadratic::from_base(&p, &gram, &b, &prior, opts.ridge * positive_or_one(least));
    let sol = solve(&f, &cons, &prior, opts)?;
    if let Some(pi) = exact_at(&p, &cons, &sol.pi, beta) {
        return Ok((0.0, pi));
    }
    let d = (&p * &sol.pi - beta)
        .component_mul(&inv.map(f64::sqrt))
        .norm();
    Ok((d, sol.pi))
}
