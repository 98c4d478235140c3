//! The Newton–Euler passes of [`super::ne_passes`] on `W` states side by side: every scalar is
//! an array of `W` lanes, one per state, so that the compiler's packed instructions (SSE2: two
//! f64 at once; AVX2, in a caller compiled for it: four) do for several states what the scalar
//! passes do for one. A stack of states (a
//! log, a batch from Python) has no dependence between its states, only within each.
//!
//! The operations are those of the scalar passes, in the same order, with no fused
//! multiply-add: each state's τ is the one [`crate::rnea`] gives, bit for bit, on arms whose
//! placements are signed permutations (every DH/MDH arm, the UR5, the Panda), and to rounding
//! with dense placements (tested against `rnea` on both).
//!
//! Written by hand because no well-kept crate gives lane arrays on stable Rust without unsafe
//! code (`std::simd` is nightly; `wide` and `pulp` use `unsafe` and target features): plain
//! arrays whose element-wise loops the compiler vectorises need neither.

use super::{Link, Place};
use nalgebra::{Matrix3, Vector3};
use std::ops::{Add, Mul, Neg, Sub};

/// States per lane group.
pub(crate) const W: usize = 4;

/// One scalar for `W` states.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct L(pub [f64; W]);

impl L {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        L([x; W])
    }
    /// Lane by lane, k·self (k first, as the scalar code writes it).
    #[inline(always)]
    fn scale(self, k: f64) -> Self {
        L(std::array::from_fn(|i| k * self.0[i]))
    }
}

macro_rules! lane_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for L {
            type Output = L;
            #[inline(always)]
            fn $f(self, o: L) -> L {
                L(std::array::from_fn(|i| self.0[i] $op o.0[i]))
            }
        }
    };
}
lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);

impl Neg for L {
    type Output = L;
    #[inline(always)]
    fn neg(self) -> L {
        L(std::array::from_fn(|i| -self.0[i]))
    }
}

/// A 3-vector for `W` states.
type V = [L; 3];

#[inline(always)]
fn add(a: V, b: V) -> V {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// a × b, in nalgebra's order.
#[inline(always)]
fn cross(a: V, b: V) -> V {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// a × b for a constant b.
#[inline(always)]
fn cross_c(a: V, b: &Vector3<f64>) -> V {
    [
        a[1].scale(b.z) - a[2].scale(b.y),
        a[2].scale(b.x) - a[0].scale(b.z),
        a[0].scale(b.y) - a[1].scale(b.x),
    ]
}

/// a × b for a constant a.
#[inline(always)]
fn c_cross(a: &Vector3<f64>, b: V) -> V {
    [
        b[2].scale(a.y) - b[1].scale(a.z),
        b[0].scale(a.z) - b[2].scale(a.x),
        b[1].scale(a.x) - b[0].scale(a.y),
    ]
}

/// M·v for a constant M, in nalgebra's order (column by column).
#[inline(always)]
fn mat_mul(m: &Matrix3<f64>, v: V) -> V {
    std::array::from_fn(|r| v[0].scale(m[(r, 0)]) + v[1].scale(m[(r, 1)]) + v[2].scale(m[(r, 2)]))
}

/// Mᵀ·v for a constant M, each entry a dot product from the first term.
#[inline(always)]
fn mat_tr_mul(m: &Matrix3<f64>, v: V) -> V {
    std::array::from_fn(|c| v[0].scale(m[(0, c)]) + v[1].scale(m[(1, c)]) + v[2].scale(m[(2, c)]))
}

/// P·u ([`Place`]'s product, lane by lane).
#[inline(always)]
fn place_mul(p: &Place, u: V) -> V {
    match p {
        Place::Id => u,
        Place::Xp90 => [u[0], -u[2], u[1]],
        Place::Xm90 => [u[0], u[2], -u[1]],
        Place::X180 => [u[0], -u[1], -u[2]],
        Place::Perm(s) => std::array::from_fn(|i| u[s.col[i]].scale(s.sign[i])),
        Place::Dense(m) => mat_mul(m, u),
    }
}

/// Pᵀ·v.
#[inline(always)]
fn place_tr_mul(p: &Place, v: V) -> V {
    match p {
        Place::Id => v,
        Place::Xp90 => [v[0], v[2], -v[1]],
        Place::Xm90 => [v[0], -v[2], v[1]],
        Place::X180 => [v[0], -v[1], -v[2]],
        Place::Perm(s) => std::array::from_fn(|i| v[s.row[i]].scale(s.sign_t[i])),
        Place::Dense(m) => mat_tr_mul(m, v),
    }
}

/// R·v with R = P·Rz(θ), (c, s) = (cos θ, sin θ) per lane.
#[inline(always)]
fn rot_mul(p: &Place, c: L, s: L, v: V) -> V {
    place_mul(p, [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]])
}

/// Rᵀ·v.
#[inline(always)]
fn rot_tr_mul(p: &Place, c: L, s: L, v: V) -> V {
    let u = place_tr_mul(p, v);
    [c * u[0] + s * u[1], c * u[1] - s * u[0], u[2]]
}

/// The scratch of one lane group: F and N per joint.
pub(crate) struct LaneWork {
    f: Vec<V>,
    n: Vec<V>,
}

impl LaneWork {
    pub(crate) fn new(n: usize) -> Self {
        let z = [L::splat(0.0); 3];
        Self {
            f: vec![z; n],
            n: vec![z; n],
        }
    }
}

/// τ of `W` states: `sn`, `cs`, `qd`, `qdd` hold joint j's lanes at index j, `tau` gets them.
#[inline(always)]
pub(crate) fn ne_passes(
    links: &[Link],
    w: &mut LaneWork,
    gravity: &Vector3<f64>,
    (sn, cs): (&[L], &[L]),
    (qd, qdd): (&[L], &[L]),
    tau: &mut [L],
) {
    let n = links.len();
    if n == 0 {
        return;
    }
    let (fs, ns) = (&mut w.f[..n], &mut w.n[..n]);
    let (sn, cs, qd, qdd, tau) = (&sn[..n], &cs[..n], &qd[..n], &qdd[..n], &mut tau[..n]);
    let zero = [L::splat(0.0); 3];
    let (mut w_prev, mut dw_prev) = (zero, zero);
    let mut dv_prev = [-gravity.x, -gravity.y, -gravity.z].map(L::splat);
    for j in 0..n {
        let l = &links[j];
        let (c, s, p) = (cs[j], sn[j], &l.trans);
        let wp = rot_tr_mul(&l.place, c, s, w_prev);
        let (vel, acc) = (qd[j], qdd[j]);
        let mut w = wp;
        w[2] = w[2] + vel;
        let mut dw = rot_tr_mul(&l.place, c, s, dw_prev);
        dw[0] = dw[0] + wp[1] * vel;
        dw[1] = dw[1] - wp[0] * vel;
        dw[2] = dw[2] + acc;
        let lin = add(
            add(dv_prev, cross_c(dw_prev, p)),
            cross(w_prev, cross_c(w_prev, p)),
        );
        let dv = rot_tr_mul(&l.place, c, s, lin);
        let h = &l.h;
        let mdv = dv.map(|x| x.scale(l.mass));
        fs[j] = add(add(mdv, cross_c(dw, h)), cross(w, cross_c(w, h)));
        ns[j] = add(
            add(mat_mul(&l.j_o, dw), cross(w, mat_mul(&l.j_o, w))),
            c_cross(h, dv),
        );
        (w_prev, dw_prev, dv_prev) = (w, dw, dv);
    }
    let mut f_next = fs[n - 1];
    let mut n_next = ns[n - 1];
    tau[n - 1] = n_next[2];
    for j in (0..n - 1).rev() {
        let l = &links[j + 1];
        let rf = rot_mul(&l.place, cs[j + 1], sn[j + 1], f_next);
        n_next = add(
            add(ns[j], rot_mul(&l.place, cs[j + 1], sn[j + 1], n_next)),
            c_cross(&l.trans, rf),
        );
        f_next = add(fs[j], rf);
        tau[j] = n_next[2];
    }
}
