//! The Coriolis/centrifugal matrix C(θ, θ̇) in Christoffel-symbol form, from the analytic
//! derivatives of the inertia matrix ∂H/∂θ_k.
//!
//! C_ij = Σ_k Γ_ijk·θ̇_k with Γ_ijk = ½(∂H_ij/∂θ_k + ∂H_ik/∂θ_j − ∂H_jk/∂θ_i) (Spong, Hutchinson &
//! Vidyasagar 2006, §7.3), so that Ḣ − 2C is skew-symmetric and C(θ, θ̇)·θ̇ equals the RNEA's
//! Coriolis and centrifugal torques.
//!
//! ∂H/∂θ in closed form, with spatial vectors in the base frame (Featherstone 2008, ch. 2): joint
//! motion S_i = (z_i, p_i × z_i), composite inertia I^c_j of links j…n, motion cross product ×.
//! From H_ij = S_iᵀ I^c_j S_j (i ≤ j), ∂S_m/∂θ_k = S_k × S_m (k ≤ m) and
//! ∂I/∂θ_k = S_k×* I − I S_k× for the links k moves:
//! - k ≤ i: ∂H_ij/∂θ_k = 0 (rigid motion of both joints and the subtree);
//! - i < k ≤ j: ∂H_ij/∂θ_k = (S_i × S_k)ᵀ I^c_j S_j;
//! - j < k: ∂H_ij/∂θ_k = (S_i × S_k)ᵀ I^c_k S_j + (S_j × S_k)ᵀ I^c_k S_i.

use crate::kernel::joint_matrix;
use crate::model::{Data, Model};
use nalgebra::{DMatrix, Matrix3, Vector3};

/// A spatial motion vector (angular, linear at the base origin).
#[derive(Clone, Copy)]
struct Motion {
    w: Vector3<f64>,
    v: Vector3<f64>,
}

impl Motion {
    /// Motion cross product self × other.
    fn cross(&self, o: &Motion) -> Motion {
        Motion {
            w: self.w.cross(&o.w),
            v: self.w.cross(&o.v) + self.v.cross(&o.w),
        }
    }
}

/// Spatial inertia about the base origin: mass, first moment m·c, rotational inertia I_O.
fn apply_inertia(
    m: f64,
    h: &Vector3<f64>,
    i_o: &Matrix3<f64>,
    s: &Motion,
) -> (Vector3<f64>, Vector3<f64>) {
    // I·(w, v) = (I_O w + h × v, m v − h × w)
    (i_o * s.w + h.cross(&s.v), m * s.v - h.cross(&s.w))
}

fn dot(s: &Motion, f: &(Vector3<f64>, Vector3<f64>)) -> f64 {
    s.w.dot(&f.0) + s.v.dot(&f.1)
}

/// ∂H/∂θ_k for every k [kg·m²/rad], written into `data.dH` (block k holds ∂H/∂θ_k in columns
/// k·n … k·n+n−1), and the world-frame H_ij = S_iᵀ I^c_j S_j into `data.H`. Panics if
/// `q.len()` ≠ n.
#[track_caller]
pub fn inertia_derivatives<'a>(model: &Model, data: &'a mut Data, q: &[f64]) -> &'a DMatrix<f64> {
    let n = model.dof();
    assert_eq!(q.len(), n, "inertia_derivatives: wrong vector length");
    // World frames, joint motions S_j and link inertias about the base origin. Scratch reuse:
    // w/dv hold S (angular/linear), cm/ch/cj the composite inertias.
    let mut r0 = Matrix3::identity();
    let mut p0 = Vector3::zeros();
    // The canonical link frames (every joint about its frame's z, crate::kernel): the
    // world-frame quantities do not depend on the choice of link frame.
    for j in 0..n {
        let b = &model.links[j];
        p0 += r0 * b.trans;
        r0 *= joint_matrix(b, q[j]);
        let z: Vector3<f64> = r0.column(2).into();
        data.w[j] = z;
        data.dv[j] = p0.cross(&z);
        let c = p0 + r0 * b.com;
        data.cm[j] = b.mass;
        data.ch[j] = b.mass * c;
        data.cj[j] = r0 * b.inertia_com * r0.transpose()
            + b.mass * (Matrix3::identity() * c.norm_squared() - c * c.transpose());
    }
    for j in (0..n.saturating_sub(1)).rev() {
        data.cm[j] += data.cm[j + 1];
        let h = data.ch[j + 1];
        data.ch[j] += h;
        let i = data.cj[j + 1];
        data.cj[j] += i;
    }
    let s = |data: &Data, j: usize| Motion {
        w: data.w[j],
        v: data.dv[j],
    };
    let ic =
        |data: &Data, k: usize, m: &Motion| apply_inertia(data.cm[k], &data.ch[k], &data.cj[k], m);
    if data.dH.shape() != (n, n * n) {
        // Sized on first use (Data::new leaves it empty): n³ values.
        data.dH = DMatrix::zeros(n, n * n);
    }
    data.dH.fill(0.0);
    for i in 0..n {
        let si = s(data, i);
        for j in i..n {
            let sj = s(data, j);
            let f_jj = ic(data, j, &sj);
            let hij = dot(&si, &f_jj);
            data.H[(i, j)] = hij;
            data.H[(j, i)] = hij;
            for k in i + 1..n {
                let sk = s(data, k);
                let d = if k <= j {
                    dot(&si.cross(&sk), &f_jj)
                } else {
                    dot(&si.cross(&sk), &ic(data, k, &sj)) + dot(&sj.cross(&sk), &ic(data, k, &si))
                };
                data.dH[(i, k * n + j)] = d;
                data.dH[(j, k * n + i)] = d;
            }
        }
    }
    &data.dH
}

/// The Coriolis/centrifugal matrix C(θ, θ̇) [N·m·s/rad] in Christoffel form, written into
/// `data.C` (also fills `data.dH` and `data.H`). `q` [rad], `qd` [rad/s]. Panics on a wrong
/// length.
#[track_caller]
pub fn coriolis_matrix<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
    qd: &[f64],
) -> &'a DMatrix<f64> {
    let n = model.dof();
    assert!(
        q.len() == n && qd.len() == n,
        "coriolis_matrix: wrong vector length"
    );
    inertia_derivatives(model, data, q);
    let dh = |i: usize, j: usize, k: usize| data.dH[(i, k * n + j)];
    for i in 0..n {
        for j in 0..n {
            let mut s = 0.0;
            for k in 0..n {
                s += 0.5 * (dh(i, j, k) + dh(i, k, j) - dh(j, k, i)) * qd[k];
            }
            data.C[(i, j)] = s;
        }
    }
    &data.C
}
