//! The terms of the generalized-momentum dynamics, in one O(n) pass and without the mass
//! matrix: p = H(θ)·θ̇ (+ armature), Cᵀ(θ, θ̇)·θ̇ and g(θ).
//!
//! The generalized momentum p = M(θ)·θ̇ obeys ṗ = τ + Cᵀ(θ, θ̇)·θ̇ − g(θ) (De Luca & Mattone
//! 2003, from Ṁ = C + Cᵀ, the skew symmetry of Ṁ − 2C): no acceleration appears, which is
//! what the momentum observer of ftarm-fdi builds on. Cᵀ·θ̇ is ∂T/∂θ at fixed θ̇ (T the kinetic
//! energy; Lagrange: d/dt ∂T/∂θ̇ − ∂T/∂θ + g = τ and ∂T/∂θ̇ = p), and both p and ∂T/∂θ have a
//! recursive form in spatial vectors (Featherstone 2008, ch. 2; base-frame Plücker coordinates
//! at the base origin, as in [`crate::coriolis`]):
//!
//! - joint motion S_i = (z_i, p_i × z_i), body velocity V_i = V_{i−1} + S_i·θ̇_i;
//! - body momentum h_b = I_b·V_b, subtree momentum Σ_i = Σ_{b ≥ i} h_b;
//! - p_i = ∂T/∂θ̇_i = S_i · Σ_i (each later body's velocity holds S_i·θ̇_i);
//! - (Cᵀθ̇)_i = ∂T/∂θ_i = (V_{i−1} × S_i) · Σ_i. Derivation: a change of θ_i moves the bodies
//!   b ≥ i rigidly, ∂I_b/∂θ_i = S_i×*·I_b − I_b·S_i× and ∂V_b/∂θ_i = S_i × (V_b − V_i); in
//!   ½·Σ_b V_bᵀ·I_b·V_b the terms in V_b cancel (Vᵀ·S×*·I·V = −(S×V)ᵀ·I·V), leaving
//!   −(S_i × V_i)·Σ_i, and S_i × V_i = S_i × V_{i−1};
//! - g_i = −S_i · Σ_{b ≥ i} (c_b × m_b·g⃗, m_b·g⃗), the torque that holds the subtree.
//!
//! A constant joint armature (reflected rotor inertia) adds a_i·θ̇_i to p_i and nothing to
//! Cᵀθ̇. Checked against CRBA·θ̇, [`crate::coriolis_matrix`]ᵀ·θ̇, finite differences of the
//! kinetic energy and [`crate::gravity`] in tests/it/momentum.rs.

use crate::kernel::{Link, joint_matrix};
use crate::model::{Model, dispatch};
use nalgebra::{DVector, Dim, Matrix3, Vector3};

/// A spatial motion (angular, linear at the base origin) or force (moment about the base
/// origin, force) vector.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Spatial {
    a: Vector3<f64>,
    l: Vector3<f64>,
}

impl Spatial {
    const ZERO: Spatial = Spatial {
        a: Vector3::new(0.0, 0.0, 0.0),
        l: Vector3::new(0.0, 0.0, 0.0),
    };
    /// Motion cross product self × o.
    fn cross(&self, o: &Spatial) -> Spatial {
        Spatial {
            a: self.a.cross(&o.a),
            l: self.a.cross(&o.l) + self.l.cross(&o.a),
        }
    }
    /// Pairing of a motion (self) with a force.
    fn dot(&self, f: &Spatial) -> f64 {
        self.a.dot(&f.a) + self.l.dot(&f.l)
    }
}

/// p, Cᵀθ̇ and g of one state, and the scratch that computes them (sized once by
/// [`MomentumTerms::new`]; [`momentum_terms`] allocates nothing).
#[derive(Debug, Clone)]
pub struct MomentumTerms {
    /// Generalized momentum p = (H(θ) + diag(armature))·θ̇ [N·m·s].
    pub p: DVector<f64>,
    /// Cᵀ(θ, θ̇)·θ̇ = ∂T/∂θ [N·m].
    pub coriolis_transpose_qd: DVector<f64>,
    /// Gravity torques g(θ) [N·m].
    pub g: DVector<f64>,
    s: Vec<Spatial>,
    ds: Vec<Spatial>,
    sum: Vec<Spatial>,
    grav: Vec<Spatial>,
}

impl MomentumTerms {
    /// Zeroed terms and scratch for `model`.
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        Self {
            p: DVector::zeros(n),
            coriolis_transpose_qd: DVector::zeros(n),
            g: DVector::zeros(n),
            s: vec![Spatial::ZERO; n],
            ds: vec![Spatial::ZERO; n],
            sum: vec![Spatial::ZERO; n],
            grav: vec![Spatial::ZERO; n],
        }
    }
}

/// Computes p = (H(θ) + diag(`armature`))·θ̇, Cᵀ(θ, θ̇)·θ̇ and g(θ) into `terms` (module docs).
/// `q` [rad], `qd` [rad/s], `armature` [kg·m²] (zeros for the rigid body alone). Panics on a
/// wrong length.
#[track_caller]
pub fn momentum_terms<'a>(
    model: &Model,
    terms: &'a mut MomentumTerms,
    q: &[f64],
    qd: &[f64],
    armature: &[f64],
) -> &'a MomentumTerms {
    let n = model.dof();
    assert!(
        q.len() == n && qd.len() == n && armature.len() == n && terms.s.len() == n,
        "momentum_terms: wrong vector length"
    );
    dispatch!(model, both_passes(model, terms, q, qd, armature));
    terms
}

/// The two passes at the model's size instance (crate::model's `dispatch!`: `Const<5/6/7>`
/// unrolls the joint loops and proves the bounds checks away, `Dyn` otherwise): one source,
/// the same operations in the same order, so the same bits at every instance.
#[inline(always)]
fn both_passes<D: Dim>(
    d: D,
    model: &Model,
    terms: &mut MomentumTerms,
    q: &[f64],
    qd: &[f64],
    armature: &[f64],
) {
    let n = d.value();
    forward_pass(&model.links[..n], model.gravity(), terms, &q[..n], &qd[..n]);
    backward_pass(d, terms, &qd[..n], &armature[..n]);
}

/// Base to tip: joint motions S_i, the derivative terms V_{i−1} × S_i, each body's momentum
/// (into `sum`) and gravity wrench (into `grav`).
#[inline(always)]
fn forward_pass(links: &[Link], gvec: Vector3<f64>, t: &mut MomentumTerms, q: &[f64], qd: &[f64]) {
    let n = links.len();
    let (ds, s_out) = (&mut t.ds[..n], &mut t.s[..n]);
    let (sum, grav) = (&mut t.sum[..n], &mut t.grav[..n]);
    let mut r0 = Matrix3::identity();
    let mut p0 = Vector3::zeros();
    let mut v = Spatial::ZERO;
    for (j, b) in links.iter().enumerate() {
        p0 += r0 * b.trans;
        r0 *= joint_matrix(b, q[j]);
        let z: Vector3<f64> = r0.column(2).into();
        let s = Spatial {
            a: z,
            l: p0.cross(&z),
        };
        ds[j] = v.cross(&s);
        v = Spatial {
            a: v.a + s.a * qd[j],
            l: v.l + s.l * qd[j],
        };
        s_out[j] = s;
        // The body's spatial inertia about the base origin applied to V (as crate::coriolis),
        // I_O·ω = R·I_c·Rᵀ·ω + m·(|c|²·ω − c·(c·ω)) as matrix-vector products: no 3×3 product.
        let c = p0 + r0 * b.com;
        let h = b.mass * c;
        let i_w = r0 * (b.inertia_com * r0.tr_mul(&v.a))
            + b.mass * (v.a * c.norm_squared() - c * c.dot(&v.a));
        sum[j] = Spatial {
            a: i_w + h.cross(&v.l),
            l: b.mass * v.l - h.cross(&v.a),
        };
        let f = b.mass * gvec;
        grav[j] = Spatial {
            a: c.cross(&f),
            l: f,
        };
    }
}

/// Tip to base: subtree sums, then p_i, (Cᵀθ̇)_i and g_i.
#[inline(always)]
fn backward_pass<D: Dim>(d: D, t: &mut MomentumTerms, qd: &[f64], armature: &[f64]) {
    let n = d.value();
    let (s, ds) = (&t.s[..n], &t.ds[..n]);
    let (sum, grav) = (&mut t.sum[..n], &mut t.grav[..n]);
    let (qd, armature) = (&qd[..n], &armature[..n]);
    let p = &mut t.p.as_mut_slice()[..n];
    let ctq = &mut t.coriolis_transpose_qd.as_mut_slice()[..n];
    let g = &mut t.g.as_mut_slice()[..n];
    for i in (0..n).rev() {
        if i + 1 < n {
            let (m, w) = (sum[i + 1], grav[i + 1]);
            sum[i].a += m.a;
            sum[i].l += m.l;
            grav[i].a += w.a;
            grav[i].l += w.l;
        }
        p[i] = s[i].dot(&sum[i]) + armature[i] * qd[i];
        ctq[i] = ds[i].dot(&sum[i]);
        g[i] = -s[i].dot(&grav[i]);
    }
}
