//! The one implementation of the rigid-body recursions (Newton–Euler and the composite rigid
//! body), generic over the size and over the joint placement, that every entry point of the crate
//! runs: [`crate::rnea`], [`crate::gravity`], [`crate::nonlinear_effects`], [`crate::crba`],
//! [`crate::forward_dynamics`], [`crate::state_derivative`] and the compatibility wrapper
//! [`crate::FixedModel`].
//!
//! # Size: `D: nalgebra::Dim`
//! Every kernel takes a size `d: D` with `D` = `Const<N>` or `Dyn`, and works on slices it cuts
//! to `d.value()` elements at the top. For `Const<N>` the length is a compile-time constant once
//! the kernel is inlined into its caller (the kernels are `#[inline(always)]`), so the joint
//! loops are unrolled and every bounds check is proven away; for `Dyn` the one cut per slice is
//! the only check LLVM keeps. [`crate::Model::new`] picks `Const<5>`, `Const<6>` or `Const<7>`
//! for arms of those sizes (the sizes real arms have; the scaling bench shows the unrolled
//! instance is worth its code size there) and `Dyn` otherwise; the numbers are the same either
//! way — one source, instantiated several times.
//!
//! # Joint axis: every joint turns about z after a change of link frame
//! A revolute joint about a unit axis a in its frame is, after rotating the link frame by a
//! rotation Q with Q·e_z = a (the child quantities expressed in the new frame, the next placement
//! premultiplied by Qᵀ), a joint about z: Rot(a, θ) = Q·Rz(θ)·Qᵀ. `canonical_links` does this
//! once at model build. When a is a signed unit vector (±x, ±y, ±z: every DH and MDH arm, and
//! the UR5 and Panda once their fixed joints are folded) Q is a signed permutation, so the change
//! of frame is exact (no rounding) and the placement P' = Q_{j−1}ᵀ·P·Q_j stays a signed
//! permutation whenever P is one; a general axis costs one rounding of the frame change. Joint
//! torques, H and every joint-space quantity are invariant under the change of link frame.
//!
//! With every joint about z, R_{j−1,j} = P·Rz(θ): products by R are a plane rotation followed by
//! P, which is a fixed shuffle of components when P is a signed permutation (`Place`), and a
//! dense 3×3 product otherwise; the joint terms θ̇·z, θ̈·z touch one component and aᵀ·n = n_z.

use crate::error::{DynamicsError, Result};
use nalgebra::{Dim, Matrix3, Vector3};

pub(crate) mod lanes;

/// A placement rotation that is a signed permutation (every DH/MDH twist that is a multiple of
/// 90°): (P·v)_a = sign_a·v[col_a].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SignedPerm {
    col: [usize; 3],
    sign: [f64; 3],
    /// Pᵀ: (Pᵀ·v)_b = sign_t_b·v[row_b].
    row: [usize; 3],
    sign_t: [f64; 3],
}

impl SignedPerm {
    /// Recognises a signed permutation (entries within 1e-12 of 0 or ±1).
    pub(crate) fn from_matrix(m: &Matrix3<f64>) -> Option<Self> {
        let mut col = [0; 3];
        let mut sign = [0.0; 3];
        let mut row = [usize::MAX; 3];
        let mut sign_t = [0.0; 3];
        for a in 0..3 {
            let mut found = None;
            for b in 0..3 {
                let x = m[(a, b)];
                if (x.abs() - 1.0).abs() < 1e-12 {
                    if found.is_some() {
                        return None;
                    }
                    found = Some((b, x.signum()));
                } else if x.abs() > 1e-12 {
                    return None;
                }
            }
            let (b, sg) = found?;
            if row[b] != usize::MAX {
                return None;
            }
            col[a] = b;
            sign[a] = sg;
            row[b] = a;
            sign_t[b] = sg;
        }
        Some(Self {
            col,
            sign,
            row,
            sign_t,
        })
    }

    /// The exact matrix (entries 0 and ±1).
    fn matrix(&self) -> Matrix3<f64> {
        Matrix3::from_fn(|a, b| if self.col[a] == b { self.sign[a] } else { 0.0 })
    }
}

/// The placement rotation P of a joint. The DH and MDH twists 0, ±90° and 180° about x get their
/// own variants, so that products by P are fixed shuffles the compiler sees (a branch per
/// product that always goes the same way for a joint, perfectly predicted); any other signed
/// permutation goes through index tables, and any other rotation is a dense matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Place {
    /// P = 1.
    Id,
    /// P = Rx(+90°): P·u = (u_x, −u_z, u_y).
    Xp90,
    /// P = Rx(−90°): P·u = (u_x, u_z, −u_y).
    Xm90,
    /// P = Rx(180°): P·u = (u_x, −u_y, −u_z).
    X180,
    /// Any other signed permutation.
    Perm(SignedPerm),
    /// Any rotation.
    Dense(Matrix3<f64>),
}

impl Place {
    /// The cheapest representation of `m`: a named twist, a signed permutation, or dense.
    pub(crate) fn from_matrix(m: &Matrix3<f64>) -> Self {
        match SignedPerm::from_matrix(m) {
            None => Place::Dense(*m),
            Some(p) => match (p.col, p.sign) {
                ([0, 1, 2], [1.0, 1.0, 1.0]) => Place::Id,
                ([0, 2, 1], [1.0, -1.0, 1.0]) => Place::Xp90,
                ([0, 2, 1], [1.0, 1.0, -1.0]) => Place::Xm90,
                ([0, 1, 2], [1.0, -1.0, -1.0]) => Place::X180,
                _ => Place::Perm(p),
            },
        }
    }

    /// The same rotation as a dense matrix (no shortcut).
    pub(crate) fn to_dense(self) -> Self {
        Place::Dense(self.matrix())
    }

    /// Whether products by P are shuffles (P is a signed permutation).
    pub(crate) fn is_permutation(&self) -> bool {
        !matches!(self, Place::Dense(_))
    }

    /// P as a matrix.
    pub(crate) fn matrix(&self) -> Matrix3<f64> {
        match self {
            Place::Dense(m) => *m,
            Place::Perm(p) => p.matrix(),
            other => Matrix3::from_columns(&[
                other.mul([1.0, 0.0, 0.0]),
                other.mul([0.0, 1.0, 0.0]),
                other.mul([0.0, 0.0, 1.0]),
            ]),
        }
    }

    /// P·u.
    #[inline(always)]
    fn mul(&self, u: [f64; 3]) -> Vector3<f64> {
        match self {
            Place::Id => Vector3::new(u[0], u[1], u[2]),
            Place::Xp90 => Vector3::new(u[0], -u[2], u[1]),
            Place::Xm90 => Vector3::new(u[0], u[2], -u[1]),
            Place::X180 => Vector3::new(u[0], -u[1], -u[2]),
            Place::Perm(p) => Vector3::new(
                p.sign[0] * u[p.col[0]],
                p.sign[1] * u[p.col[1]],
                p.sign[2] * u[p.col[2]],
            ),
            Place::Dense(m) => m * Vector3::new(u[0], u[1], u[2]),
        }
    }

    /// Pᵀ·v.
    #[inline(always)]
    fn tr_mul(&self, v: &Vector3<f64>) -> [f64; 3] {
        match self {
            Place::Id => [v.x, v.y, v.z],
            Place::Xp90 => [v.x, v.z, -v.y],
            Place::Xm90 => [v.x, -v.z, v.y],
            Place::X180 => [v.x, -v.y, -v.z],
            Place::Perm(p) => [
                p.sign_t[0] * v[p.row[0]],
                p.sign_t[1] * v[p.row[1]],
                p.sign_t[2] * v[p.row[2]],
            ],
            Place::Dense(m) => {
                let u = m.tr_mul(v);
                [u.x, u.y, u.z]
            }
        }
    }

    /// P·K·Pᵀ for a symmetric K given by its upper triangle (k00, k01, k02, k11, k12, k22).
    #[inline(always)]
    fn conj(&self, k: [f64; 6]) -> Matrix3<f64> {
        let [k00, k01, k02, k11, k12, k22] = k;
        let sym = |a, b, c, d, e, f| Matrix3::new(a, b, c, b, d, e, c, e, f);
        match self {
            Place::Id => sym(k00, k01, k02, k11, k12, k22),
            Place::Xp90 => sym(k00, -k02, k01, k22, -k12, k11),
            Place::Xm90 => sym(k00, k02, -k01, k22, -k12, k11),
            Place::X180 => sym(k00, -k01, -k02, k11, k12, k22),
            Place::Perm(p) => {
                let full = [
                    [k00, k01, k02, 0.0],
                    [k01, k11, k12, 0.0],
                    [k02, k12, k22, 0.0],
                ];
                Matrix3::from_fn(|r, q| p.sign[r] * p.sign[q] * full[p.col[r] % 3][p.col[q] % 3])
            }
            Place::Dense(m) => m * sym(k00, k01, k02, k11, k12, k22) * m.transpose(),
        }
    }
}

/// R = P·Rz(θ): products by R cost a plane rotation and a product by P.
#[derive(Debug, Clone, Copy)]
pub(crate) struct JointRot<'a> {
    pub p: &'a Place,
    pub c: f64,
    pub s: f64,
}

impl<'a> JointRot<'a> {
    /// The rotation of joint `l` with cos θ = `c`, sin θ = `s`.
    #[inline(always)]
    pub(crate) fn at(l: &'a Link, c: f64, s: f64) -> Self {
        Self { p: &l.place, c, s }
    }
    /// R·v.
    #[inline(always)]
    pub(crate) fn mul(&self, v: &Vector3<f64>) -> Vector3<f64> {
        self.p.mul([
            self.c * v.x - self.s * v.y,
            self.s * v.x + self.c * v.y,
            v.z,
        ])
    }
    /// Rᵀ·v.
    #[inline(always)]
    pub(crate) fn tr_mul(&self, v: &Vector3<f64>) -> Vector3<f64> {
        let u = self.p.tr_mul(v);
        Vector3::new(
            self.c * u[0] + self.s * u[1],
            self.c * u[1] - self.s * u[0],
            u[2],
        )
    }
    /// R·J·Rᵀ for a symmetric J.
    #[inline(always)]
    pub(crate) fn conj(&self, j: &Matrix3<f64>) -> Matrix3<f64> {
        // K = Rz·J·Rzᵀ for symmetric J: a plane rotation of the xy block and of the z column.
        let (c, s) = (self.c, self.s);
        let (a, b, e) = (j[(0, 0)], j[(0, 1)], j[(1, 1)]);
        let (d, f, g) = (j[(0, 2)], j[(1, 2)], j[(2, 2)]);
        let (cc, ss, cs) = (c * c, s * s, c * s);
        let k00 = cc * a - 2.0 * cs * b + ss * e;
        let k11 = ss * a + 2.0 * cs * b + cc * e;
        let k01 = cs * (a - e) + (cc - ss) * b;
        let k02 = c * d - s * f;
        let k12 = s * d + c * f;
        self.p.conj([k00, k01, k02, k11, k12, g])
    }
    /// R as a matrix.
    #[inline(always)]
    pub(crate) fn matrix(&self) -> Matrix3<f64> {
        Matrix3::from_columns(&[
            self.mul(&Vector3::x()),
            self.mul(&Vector3::y()),
            self.mul(&Vector3::z()),
        ])
    }
}

/// One joint and its link in the canonical frame (joint about z), everything the recursions
/// read.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Link {
    /// Placement rotation P' = Q_{j−1}ᵀ·P·Q_j of the canonical frame j in canonical frame j−1.
    pub place: Place,
    /// Origin of frame j in canonical frame j−1 [m].
    pub trans: Vector3<f64>,
    /// Link mass [kg].
    pub mass: f64,
    /// Centre of mass, canonical frame [m].
    pub com: Vector3<f64>,
    /// Inertia about the centre of mass, canonical frame [kg·m²].
    pub inertia_com: Matrix3<f64>,
    /// First moment h = m·c [kg·m].
    pub h: Vector3<f64>,
    /// Inertia about the frame origin J_O [kg·m²].
    pub j_o: Matrix3<f64>,
    /// m_c,j·(|p_j|²·1 − p_j·p_jᵀ), m_c,j the mass of links j…n: the part of carrying the
    /// composite body into the parent frame that does not change with θ.
    pub mpp: Matrix3<f64>,
}

/// A rotation Q with Q·e_z = `a` (unit): a signed permutation when `a` is ±e_k, so that the
/// change of frame is exact.
fn frame_for_axis(a: &Vector3<f64>) -> Matrix3<f64> {
    // u ⟂ a, then Q = [u, a × u, a] is right-handed (u × (a × u) = a).
    let k = a.iamax();
    let exact = (a[k].abs() - 1.0).abs() < 1e-12 && (a.norm_squared() - 1.0).abs() < 1e-12;
    if exact {
        let mut ak = Vector3::zeros();
        ak[k] = a[k].signum();
        let mut u = Vector3::zeros();
        u[(k + 1) % 3] = 1.0;
        return Matrix3::from_columns(&[u, ak.cross(&u), ak]);
    }
    // The base axis least aligned with a, made perpendicular.
    let m = a.iamin();
    let mut e = Vector3::zeros();
    e[m] = 1.0;
    let u = (e - a * a.dot(&e)).normalize();
    Matrix3::from_columns(&[u, a.cross(&u), *a])
}

/// The chain in canonical frames (every joint about z), from the original placements
/// (rotation, translation), unit axes and link parameters (mass, centre of mass, inertia about it).
pub(crate) fn canonical_links(
    joints: &[(Matrix3<f64>, Vector3<f64>, Vector3<f64>)],
    bodies: &[(f64, Vector3<f64>, Matrix3<f64>)],
) -> Vec<Link> {
    let n = joints.len();
    let mut q_prev = Matrix3::identity();
    let mut links = Vec::with_capacity(n);
    for j in 0..n {
        let (rot, trans, axis) = &joints[j];
        let q = frame_for_axis(axis);
        let place = q_prev.transpose() * rot * q;
        let trans = q_prev.transpose() * trans;
        let (mass, com, inertia) = &bodies[j];
        let c = q.transpose() * com;
        let ic = q.transpose() * inertia * q;
        let j_o = ic + *mass * (Matrix3::identity() * c.norm_squared() - c * c.transpose());
        links.push(Link {
            place: Place::from_matrix(&place),
            trans,
            mass: *mass,
            com: c,
            inertia_com: ic,
            h: *mass * c,
            j_o,
            mpp: Matrix3::zeros(),
        });
        q_prev = q;
    }
    for j in 0..n {
        let mc: f64 = links[j..].iter().map(|l| l.mass).sum();
        let p = links[j].trans;
        links[j].mpp = mc * (Matrix3::identity() * p.norm_squared() - p * p.transpose());
    }
    links
}

/// Scratch of the recursions, as slices of at least n entries (from [`crate::Data`] or
/// [`crate::FixedData`]).
pub(crate) struct Work<'a> {
    pub sn: &'a mut [f64],
    pub cs: &'a mut [f64],
    pub f: &'a mut [Vector3<f64>],
    pub nn: &'a mut [Vector3<f64>],
    pub cm: &'a mut [f64],
    pub ch: &'a mut [Vector3<f64>],
    pub cj: &'a mut [Matrix3<f64>],
}

/// sin and cos of the first n joint angles into `w.sn`, `w.cs` ([`sin_cos_all`]).
#[inline(always)]
pub(crate) fn rotations<D: Dim>(d: D, q: &[f64], w: &mut Work<'_>) {
    let n = d.value();
    sin_cos_all(&q[..n], &mut w.sn[..n], &mut w.cs[..n]);
}

/// The Newton–Euler passes into `tau`, with the sines and cosines already in `w`; `None` means
/// zero velocity / acceleration, `gravity` the base acceleration −g (zero for C·θ̇ alone).
#[inline(always)]
pub(crate) fn ne_passes<D: Dim>(
    d: D,
    links: &[Link],
    w: &mut Work<'_>,
    gravity: Vector3<f64>,
    qd: Option<&[f64]>,
    qdd: Option<&[f64]>,
    tau: &mut [f64],
) {
    let n = d.value();
    if n == 0 {
        return;
    }
    let links = &links[..n];
    let (sn, cs) = (&w.sn[..n], &w.cs[..n]);
    let (fs, ns) = (&mut w.f[..n], &mut w.nn[..n]);
    let tau = &mut tau[..n];
    let qd = qd.map(|x| &x[..n]);
    let qdd = qdd.map(|x| &x[..n]);
    let mut w_prev = Vector3::zeros();
    let mut dw_prev = Vector3::zeros();
    let mut dv_prev = -gravity;
    for j in 0..n {
        let l = &links[j];
        let r = JointRot::at(l, cs[j], sn[j]);
        let p = &l.trans;
        let wp = r.tr_mul(&w_prev);
        let vel = qd.map_or(0.0, |x| x[j]);
        let acc = qdd.map_or(0.0, |x| x[j]);
        let mut w = wp;
        w.z += vel;
        let mut dw = r.tr_mul(&dw_prev);
        // + θ̈ z + (Rᵀω_{j−1}) × θ̇ z
        dw.x += wp.y * vel;
        dw.y -= wp.x * vel;
        dw.z += acc;
        let dv = r.tr_mul(&(dv_prev + dw_prev.cross(p) + w_prev.cross(&w_prev.cross(p))));
        let h = &l.h;
        let jo = &l.j_o;
        fs[j] = dv * l.mass + dw.cross(h) + w.cross(&w.cross(h));
        ns[j] = jo * dw + w.cross(&(jo * w)) + h.cross(&dv);
        w_prev = w;
        dw_prev = dw;
        dv_prev = dv;
    }
    let mut f_next = fs[n - 1];
    let mut n_next = ns[n - 1];
    tau[n - 1] = n_next.z;
    for j in (0..n - 1).rev() {
        let l = &links[j + 1];
        let r = JointRot::at(l, cs[j + 1], sn[j + 1]);
        let rf = r.mul(&f_next);
        n_next = ns[j] + r.mul(&n_next) + l.trans.cross(&rf);
        f_next = fs[j] + rf;
        tau[j] = n_next.z;
    }
}

/// CRBA (see [`crate::crba`]) into the column-major n×n buffer `hm` (both triangles), with the
/// sines and cosines already in `w`.
#[inline(always)]
pub(crate) fn crba_pass<D: Dim>(d: D, links: &[Link], w: &mut Work<'_>, hm: &mut [f64]) {
    let n = d.value();
    if n == 0 {
        return;
    }
    let links = &links[..n];
    let (sn, cs) = (&w.sn[..n], &w.cs[..n]);
    let (cm, ch, cj) = (&mut w.cm[..n], &mut w.ch[..n], &mut w.cj[..n]);
    let hm = &mut hm[..n * n];
    // Composite bodies j…n, built from the tip: entry j−1 is written once, as link j−1's own
    // terms plus the carried composite (no bulk copy of the link terms first).
    cm[n - 1] = links[n - 1].mass;
    ch[n - 1] = links[n - 1].h;
    cj[n - 1] = links[n - 1].j_o;
    for j in (1..n).rev() {
        // Carry the composite body j…n into frame j−1: h' = R·h + m·p and
        // J' = R·J·Rᵀ + m(|p|²·1 − p·pᵀ) + 2(p·Rh)·1 − Rh·pᵀ − p·Rhᵀ
        // (= −m[p×]² − [p×][Rh×] − [Rh×][p×]); the m(|p|²·1 − p·pᵀ) part is constant.
        let l = &links[j];
        let r = JointRot::at(l, cs[j], sn[j]);
        let p = &l.trans;
        let m = cm[j];
        let rh = r.mul(&ch[j]);
        let mut jp = r.conj(&cj[j]) + l.mpp;
        // + 2(p·Rh)·1 − Rh·pᵀ − p·Rhᵀ (symmetric)
        let pr = p.dot(&rh);
        let x01 = rh.x * p.y + p.x * rh.y;
        let x02 = rh.x * p.z + p.x * rh.z;
        let x12 = rh.y * p.z + p.y * rh.z;
        jp[(0, 0)] += 2.0 * (pr - rh.x * p.x);
        jp[(1, 1)] += 2.0 * (pr - rh.y * p.y);
        jp[(2, 2)] += 2.0 * (pr - rh.z * p.z);
        jp[(0, 1)] -= x01;
        jp[(1, 0)] -= x01;
        jp[(0, 2)] -= x02;
        jp[(2, 0)] -= x02;
        jp[(1, 2)] -= x12;
        jp[(2, 1)] -= x12;
        let lp = &links[j - 1];
        cm[j - 1] = lp.mass + m;
        ch[j - 1] = lp.h + rh + m * p;
        cj[j - 1] = lp.j_o + jp;
    }
    for j in 0..n {
        // Unit θ̈_j about z: f = z × h_c, n = J_c z; carried down the chain, H_ij = n_z.
        let c = &ch[j];
        let mut f = Vector3::new(-c.y, c.x, 0.0);
        let mut nn: Vector3<f64> = cj[j].column(2).into();
        hm[j + j * n] = nn.z;
        for i in (0..j).rev() {
            let l = &links[i + 1];
            let r = JointRot::at(l, cs[i + 1], sn[i + 1]);
            let rf = r.mul(&f);
            nn = r.mul(&nn) + l.trans.cross(&rf);
            f = rf;
            hm[i + j * n] = nn.z;
            hm[j + i * n] = nn.z;
        }
    }
}

/// Per-link scratch of the articulated-body algorithm ([`aba_velocities`], [`aba_solve`]):
/// spatial quantities in the link's canonical frame at its origin, motion vectors as
/// (angular, linear) and force vectors as (moment, force) (Featherstone 2008, ch. 2).
#[derive(Debug, Clone, Copy)]
pub(crate) struct AbLink {
    /// Spatial velocity v_j = (ω, v_O).
    w: Vector3<f64>,
    v: Vector3<f64>,
    /// Velocity-product acceleration c_j = v_j × S·θ̇_j (motion cross product).
    cw: Vector3<f64>,
    cv: Vector3<f64>,
    /// The link's own bias force v_j ×* I_j·v_j.
    bn: Vector3<f64>,
    bf: Vector3<f64>,
    /// Articulated-body inertia I^A_j = [[a, b], [bᵀ, c]] (a, c symmetric).
    a: Matrix3<f64>,
    b: Matrix3<f64>,
    c: Matrix3<f64>,
    /// Articulated-body bias force p^A_j.
    pn: Vector3<f64>,
    pf: Vector3<f64>,
    /// 1/D_j, D_j = Sᵀ·I^A_j·S + armature_j (0 for a joint of prescribed acceleration).
    dinv: f64,
    /// u_j = τ_j − Sᵀ·p^A_j.
    u: f64,
}

impl AbLink {
    /// All zeros (the scratch before the first call).
    pub(crate) const ZERO: Self = {
        let z = Vector3::new(0.0, 0.0, 0.0);
        let m = Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        Self {
            w: z,
            v: z,
            cw: z,
            cv: z,
            bn: z,
            bf: z,
            a: m,
            b: m,
            c: m,
            pn: z,
            pf: z,
            dinv: 0.0,
            u: 0.0,
        }
    };
}

/// [h×]: the skew matrix with [h×]·x = h × x.
#[inline(always)]
fn skew(h: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -h.z, h.y, h.z, 0.0, -h.x, -h.y, h.x, 0.0)
}

/// First pass of the articulated-body algorithm (Featherstone 2008, Table 7.1, pass 1), with
/// the sines and cosines already in `sn`, `cs`: the link velocities, the velocity-product
/// accelerations and each link's bias force, into `ab`. They depend on (θ, θ̇) only, so that
/// the later passes can run several times on them (the stick–slip solve).
#[inline(always)]
pub(crate) fn aba_velocities<D: Dim>(
    d: D,
    links: &[Link],
    sn: &[f64],
    cs: &[f64],
    qd: &[f64],
    ab: &mut [AbLink],
) {
    let n = d.value();
    let (links, sn, cs, qd, ab) = (&links[..n], &sn[..n], &cs[..n], &qd[..n], &mut ab[..n]);
    let mut w_prev = Vector3::zeros();
    let mut v_prev = Vector3::zeros();
    for j in 0..n {
        let l = &links[j];
        let r = JointRot::at(l, cs[j], sn[j]);
        let mut w = r.tr_mul(&w_prev);
        let v = r.tr_mul(&(v_prev + w_prev.cross(&l.trans)));
        w.z += qd[j];
        let s = &mut ab[j];
        // c = (ω × ẑθ̇, v × ẑθ̇).
        s.cw = Vector3::new(w.y * qd[j], -w.x * qd[j], 0.0);
        s.cv = Vector3::new(v.y * qd[j], -v.x * qd[j], 0.0);
        // I·v = (J_O·ω + h × v, m·v + ω × h); v ×* (n, f) = (ω × n + v × f, ω × f).
        let h = &l.h;
        let inn = l.j_o * w + h.cross(&v);
        let inf = v * l.mass + w.cross(h);
        s.bn = w.cross(&inn) + v.cross(&inf);
        s.bf = w.cross(&inf);
        s.w = w;
        s.v = v;
        w_prev = w;
        v_prev = v;
    }
}

/// Second and third passes of the articulated-body algorithm (Featherstone 2008, Table 7.1;
/// hybrid dynamics §9.2 for the joints of prescribed acceleration), after [`aba_velocities`]:
/// θ̈ into `qdd` for joint torques `tau` [N·m], with `armature` [kg·m²] (if any) on each joint's
/// diagonal (the reflected rotor inertia Ia·N²: D_j = Sᵀ·I^A_j·S + Ia_j·N_j², exactly
/// M = Ia·N² + H) and `gravity` entering as the base acceleration −g.
///
/// Joints with `prescribed = Some((held, acc))` and `held[j]` have θ̈_j = `acc[j]` given: they
/// pass their whole articulated inertia to the parent, and `force[j]` receives the torque
/// Sᵀ·(I^A_j·a_j + p^A_j) + Ia_j·θ̈_j that the joint must carry for it, which is (M·θ̈ + C·θ̇ +
/// g)_j; `tau[j]` is not read for them. Error: [`DynamicsError::NotPositiveDefinite`] at the
/// first free joint (from the tip) whose articulated inertia D_j is not positive.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn aba_solve<D: Dim>(
    d: D,
    links: &[Link],
    sn: &[f64],
    cs: &[f64],
    armature: Option<&[f64]>,
    gravity: Vector3<f64>,
    tau: &[f64],
    prescribed: Option<(&[bool], &[f64])>,
    ab: &mut [AbLink],
    qdd: &mut [f64],
    force: &mut [f64],
) -> Result<()> {
    let n = d.value();
    if n == 0 {
        return Ok(());
    }
    let (links, sn, cs, ab) = (&links[..n], &sn[..n], &cs[..n], &mut ab[..n]);
    let (tau, qdd) = (&tau[..n], &mut qdd[..n]);
    let armature = armature.map(|a| &a[..n]);
    let arm = |j: usize| armature.map_or(0.0, |a| a[j]);
    let held = |j: usize| prescribed.is_some_and(|(h, _)| h[..n][j]);
    let given = |j: usize| prescribed.map_or(0.0, |(_, a)| a[..n][j]);
    aba_inertias(d, links, sn, cs, &arm, tau, &held, &given, ab)?;
    // Pass 3, base to tip: a_j = X_j·a_{j−1} + c_j + S·θ̈_j.
    let mut aw = Vector3::zeros();
    let mut av = -gravity;
    for j in 0..n {
        let l = &links[j];
        let r = JointRot::at(l, cs[j], sn[j]);
        let s = &ab[j];
        let av_j = r.tr_mul(&(av + aw.cross(&l.trans))) + s.cv;
        let mut aw_j = r.tr_mul(&aw) + s.cw;
        // U = I^A·S = (a·ẑ, bᵀ·ẑ): column 2 of a, row 2 of b.
        let ua = s.a.column(2).dot(&aw_j) + s.b.row(2).transpose().dot(&av_j);
        let acc = if held(j) {
            given(j)
        } else {
            (s.u - ua) * s.dinv
        };
        qdd[j] = acc;
        aw_j.z += acc;
        if held(j) {
            // Sᵀ(I^A·a + p^A) + armature·θ̈ (the joint's row of M·θ̈ + C·θ̇ + g).
            force[..n][j] = ua + s.a[(2, 2)] * acc + s.pn.z + arm(j) * acc;
        }
        aw = aw_j;
        av = av_j;
    }
    Ok(())
}

/// Pass 2 of [`aba_solve`], tip to base: the articulated-body inertias and bias forces
/// I^A_j, p^A_j; a free joint is articulated (I^a = I^A − U·Uᵀ/D, p^a = p^A + I^a·c + U·u/D),
/// a held one passes I^A and p^A + I^A·(c + S·θ̈_j) on; both are carried into the parent's
/// frame by X_jᵀ (·) X_j and added to its link's own terms.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn aba_inertias<D: Dim>(
    d: D,
    links: &[Link],
    sn: &[f64],
    cs: &[f64],
    armature: &impl Fn(usize) -> f64,
    tau: &[f64],
    held: &impl Fn(usize) -> bool,
    given: &impl Fn(usize) -> f64,
    ab: &mut [AbLink],
) -> Result<()> {
    let n = d.value();
    let (links, sn, cs, tau, ab) = (&links[..n], &sn[..n], &cs[..n], &tau[..n], &mut ab[..n]);
    // The tip body's terms; every other entry is written by its child below.
    {
        let (l, s) = (&links[n - 1], &mut ab[n - 1]);
        s.a = l.j_o;
        s.b = skew(&l.h);
        s.c = Matrix3::from_diagonal_element(l.mass);
        s.pn = s.bn;
        s.pf = s.bf;
    }
    for j in (0..n).rev() {
        let s = &mut ab[j];
        let (ua, ub) = (s.a.column(2).into_owned(), s.b.row(2).transpose());
        s.u = tau[j] - s.pn.z;
        let (mut ia, mut ib, mut ic) = (s.a, s.b, s.c);
        let (pn, pf);
        if held(j) {
            s.dinv = 0.0;
            let mut cw = s.cw;
            cw.z += given(j);
            // p + I^A·(c + S·θ̈)
            pn = s.pn + s.a * cw + s.b * s.cv;
            pf = s.pf + s.b.tr_mul(&cw) + s.c * s.cv;
        } else {
            let dd = s.a[(2, 2)] + armature(j);
            if dd.is_nan() || dd <= 0.0 || !dd.is_finite() {
                return Err(DynamicsError::NotPositiveDefinite {
                    pivot: j,
                    value: dd,
                });
            }
            let dinv = 1.0 / dd;
            s.dinv = dinv;
            let (uad, ubd) = (ua * dinv, ub * dinv);
            ia -= outer(&ua, &uad);
            ib -= outer(&ua, &ubd);
            ic -= outer(&ub, &ubd);
            let k = s.u * dinv;
            pn = s.pn + ia * s.cw + ib * s.cv + ua * k;
            pf = s.pf + ib.tr_mul(&s.cw) + ic * s.cv + ub * k;
        }
        if j == 0 {
            break;
        }
        let l = &links[j];
        let r = JointRot::at(l, cs[j], sn[j]);
        let (a_par, b_par, c_par, n_par, f_par) = to_parent(l, &r, (&ia, &ib, &ic), (&pn, &pf));
        let (lp, sp) = (&links[j - 1], &mut ab[j - 1]);
        sp.a = lp.j_o + a_par;
        sp.b = skew(&lp.h) + b_par;
        sp.c = c_par + Matrix3::from_diagonal_element(lp.mass);
        sp.pn = sp.bn + n_par;
        sp.pf = sp.bf + f_par;
    }
    Ok(())
}

/// An articulated inertia (a, b, c blocks) and bias force (n, f) of link `l`'s body, carried
/// into its parent's frame: rotate by R, then move the origin by p (P = [p×]):
/// a' = RaRᵀ + P·b'ᵀ − b'·P − P·c'·P, b' ← RbRᵀ + P·c', c' = RcRᵀ, n' = Rn + p × Rf, f' = Rf.
#[inline(always)]
#[allow(clippy::type_complexity)]
fn to_parent(
    l: &Link,
    r: &JointRot<'_>,
    (ia, ib, ic): (&Matrix3<f64>, &Matrix3<f64>, &Matrix3<f64>),
    (pn, pf): (&Vector3<f64>, &Vector3<f64>),
) -> (
    Matrix3<f64>,
    Matrix3<f64>,
    Matrix3<f64>,
    Vector3<f64>,
    Vector3<f64>,
) {
    let p = &l.trans;
    let (ra, rb, rc) = match l.place {
        // A dense placement: R = P·Rz(θ) once, then plain 3×3 products.
        Place::Dense(_) => {
            let rm = r.matrix();
            (
                congruence(&rm, ia),
                congruence(&rm, ib),
                congruence(&rm, ic),
            )
        }
        _ => (r.conj(ia), rot_general(r, ib), r.conj(ic)),
    };
    let pc = skew_mul(p, &rc);
    let bp = mul_skew(&rb, p);
    let a_par = ra - bp - bp.transpose() - mul_skew(&pc, p);
    let b_par = rb + pc;
    let rf = r.mul(pf);
    let n_par = r.mul(pn) + p.cross(&rf);
    (a_par, b_par, rc, n_par, rf)
}

/// u·wᵀ.
#[inline(always)]
fn outer(u: &Vector3<f64>, w: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(
        u.x * w.x,
        u.x * w.y,
        u.x * w.z,
        u.y * w.x,
        u.y * w.y,
        u.y * w.z,
        u.z * w.x,
        u.z * w.y,
        u.z * w.z,
    )
}

/// [p×]·M, column by column: p × m_j (three cross products where a dense product takes 27
/// multiplications).
#[inline(always)]
fn skew_mul(p: &Vector3<f64>, m: &Matrix3<f64>) -> Matrix3<f64> {
    let c = |j: usize| p.cross(&Vector3::new(m[(0, j)], m[(1, j)], m[(2, j)]));
    Matrix3::from_columns(&[c(0), c(1), c(2)])
}

/// M·[p×], row by row: row_i × p.
#[inline(always)]
fn mul_skew(m: &Matrix3<f64>, p: &Vector3<f64>) -> Matrix3<f64> {
    let r = |i: usize| Vector3::new(m[(i, 0)], m[(i, 1)], m[(i, 2)]).cross(p);
    let (r0, r1, r2) = (r(0), r(1), r(2));
    Matrix3::new(r0.x, r0.y, r0.z, r1.x, r1.y, r1.z, r2.x, r2.y, r2.z)
}

/// A·B for 3×3 matrices, written out (inlined, where nalgebra's product is a call).
#[inline(always)]
fn mul3(a: &Matrix3<f64>, b: &Matrix3<f64>) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| a[(i, 0)] * b[(0, j)] + a[(i, 1)] * b[(1, j)] + a[(i, 2)] * b[(2, j)])
}

/// R·B·Rᵀ.
#[inline(always)]
fn congruence(r: &Matrix3<f64>, b: &Matrix3<f64>) -> Matrix3<f64> {
    let rb = mul3(r, b);
    Matrix3::from_fn(|i, j| {
        rb[(i, 0)] * r[(j, 0)] + rb[(i, 1)] * r[(j, 1)] + rb[(i, 2)] * r[(j, 2)]
    })
}

/// R·B·Rᵀ for a general (not symmetric) B, as six products by R.
#[inline(always)]
fn rot_general(r: &JointRot<'_>, b: &Matrix3<f64>) -> Matrix3<f64> {
    // R·B column by column, then (R·(R·B)ᵀ)ᵀ.
    let rb = Matrix3::from_columns(&[
        r.mul(&b.column(0).into_owned()),
        r.mul(&b.column(1).into_owned()),
        r.mul(&b.column(2).into_owned()),
    ]);
    let t = rb.transpose();
    Matrix3::from_columns(&[
        r.mul(&t.column(0).into_owned()),
        r.mul(&t.column(1).into_owned()),
        r.mul(&t.column(2).into_owned()),
    ])
    .transpose()
}

/// The rotation R_{j−1,j}(θ) of canonical frame j in canonical frame j−1, as a matrix (for the
/// world-frame quantities of [`crate::coriolis`], [`crate::energy`] and [`crate::momentum`]).
/// Always inlined, so that it unrolls with the momentum pass's fixed-size instances.
#[inline(always)]
pub(crate) fn joint_matrix(l: &Link, q: f64) -> Matrix3<f64> {
    let (s, c) = q.sin_cos();
    JointRot { p: &l.place, c, s }.matrix()
}

/// LDLᵀ factorisation of the leading `k`×`k` block of the column-major buffer `a` (leading
/// dimension `lda`), in place on its lower triangle: A = L·D·Lᵀ, L unit lower triangular
/// (strictly lower part stored), D⁻¹ stored on the diagonal. The square-root-free Cholesky of
/// Golub & Van Loan, *Matrix Computations*, 4th ed., §4.1, right-looking so that every update
/// runs down a contiguous column, with one division per pivot. A non-positive pivot means A is
/// not positive definite: a typed error at that pivot, never a NaN.
///
/// The one factorisation of the crate (mass matrices, stick–slip reduced systems, M⁻¹).
#[inline(always)]
pub(crate) fn ldlt_in_place(a: &mut [f64], k: usize, lda: usize) -> Result<()> {
    if k == 0 {
        return Ok(());
    }
    let a = &mut a[..(k - 1) * lda + k];
    for j in 0..k {
        let d = a[j + j * lda];
        if d.is_nan() || d <= 0.0 || !d.is_finite() {
            return Err(DynamicsError::NotPositiveDefinite { pivot: j, value: d });
        }
        let inv = 1.0 / d;
        // Trailing update A_ki −= (A_kj·A_ij)/D_j for i ≤ k, column by column; A_·j still
        // holds L_·j·D_j here.
        for i in j + 1..k {
            let t = a[i + j * lda] * inv;
            for r in i..k {
                a[r + i * lda] -= a[r + j * lda] * t;
            }
        }
        for i in j + 1..k {
            a[i + j * lda] *= inv;
        }
        a[j + j * lda] = inv;
    }
    Ok(())
}

/// Solves L·D·Lᵀ·x = b in place (`b` becomes x) with the factor of [`ldlt_in_place`].
#[inline(always)]
pub(crate) fn ldlt_solve(l: &[f64], k: usize, lda: usize, b: &mut [f64]) {
    if k == 0 {
        return;
    }
    let l = &l[..(k - 1) * lda + k];
    let b = &mut b[..k];
    // L·y = b (column-oriented), then D, then Lᵀ·x = y.
    for j in 0..k {
        let y = b[j];
        for i in j + 1..k {
            b[i] -= l[i + j * lda] * y;
        }
    }
    for i in 0..k {
        b[i] *= l[i + i * lda];
    }
    for i in (0..k).rev() {
        let mut s = b[i];
        for r in i + 1..k {
            s -= l[r + i * lda] * b[r];
        }
        b[i] = s;
    }
}

/// sin and cos of every entry of `q` into `sn`, `cs` (same length), as one branch-free loop the
/// compiler can vectorise; std's `sin_cos` is one libm call per angle, a fifth of the dynamics
/// step on five joints.
///
/// Cody–Waite reduction by π/2 with the three-part constant of fdlibm's `__ieee754_rem_pio2`
/// (exact products for |k| < 2²⁰), then fdlibm's minimax kernels `__kernel_sin` /
/// `__kernel_cos` on [−π/4, π/4] (Sun Microsystems, 1993; errors below 1 ulp on the kernel
/// interval). Angles beyond ±10⁵ rad — no joint gets there, but the input is data — fall back
/// to std.
// fdlibm's constants are kept digit for digit, so that they can be checked against its source.
#[allow(clippy::excessive_precision)]
#[inline(always)]
pub(crate) fn sin_cos_all(q: &[f64], sn: &mut [f64], cs: &mut [f64]) {
    const PIO2_1: f64 = 1.570_796_326_734_125_614_17; // first 33 bits of π/2
    const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11; // next 33 bits
    const PIO2_3: f64 = 2.022_266_248_711_166_455_80e-21; // next 33 bits
    const INV_PIO2: f64 = std::f64::consts::FRAC_2_PI;
    const SHIFT: f64 = 6_755_399_441_055_744.0; // 1.5·2⁵²
    const S: [f64; 6] = [
        -1.666_666_666_666_663_243_48e-01,
        8.333_333_333_322_489_461_24e-03,
        -1.984_126_982_985_794_931_34e-04,
        2.755_731_370_707_006_767_89e-06,
        -2.505_076_025_340_686_341_95e-08,
        1.589_690_995_211_550_102_21e-10,
    ];
    const C: [f64; 6] = [
        4.166_666_666_666_660_190_37e-02,
        -1.388_888_888_887_410_957_49e-03,
        2.480_158_728_947_672_941_78e-05,
        -2.755_731_435_139_066_330_35e-07,
        2.087_572_321_298_174_827_90e-09,
        -1.135_964_755_778_819_482_65e-11,
    ];
    let n = q.len();
    let (sn, cs) = (&mut sn[..n], &mut cs[..n]);
    for j in 0..n {
        let x = q[j];
        // Round to nearest by the 1.5·2⁵² shift: `f64::round` is a libm call without SSE4.1.
        let k = (x * INV_PIO2 + SHIFT) - SHIFT;
        let r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3;
        let z = r * r;
        let ps = S[0] + z * (S[1] + z * (S[2] + z * (S[3] + z * (S[4] + z * S[5]))));
        let sr = r + r * z * ps;
        let pc = C[0] + z * (C[1] + z * (C[2] + z * (C[3] + z * (C[4] + z * C[5]))));
        // 1 − z/2 split as fdlibm does: w = 1 − hz carries the big part exactly.
        let hz = 0.5 * z;
        let w = 1.0 - hz;
        let cr = w + (((1.0 - w) - hz) + z * z * pc);
        // Quadrant k mod 4: (sin, cos) = (s, c), (c, −s), (−s, −c), (−c, s).
        let quadrant = (k as i64) & 3;
        let (a, b) = if quadrant & 1 == 0 {
            (sr, cr)
        } else {
            (cr, sr)
        };
        sn[j] = if quadrant >= 2 { -a } else { a };
        cs[j] = if quadrant == 1 || quadrant == 2 {
            -b
        } else {
            b
        };
    }
    // Outside the loop, so that the loop stays branch-free.
    // (NaN compares false: it takes the std path too and stays NaN.)
    let outside = |x: f64| x.is_nan() || x.abs() > 1e5;
    if q.iter().any(|&x| outside(x)) {
        for j in 0..n {
            if outside(q[j]) {
                (sn[j], cs[j]) = q[j].sin_cos();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;
    use std::f64::consts::{FRAC_PI_2, PI};

    #[test]
    fn ldlt_solves_and_rejects() {
        // A x = b for a known SPD A; an indefinite A is a typed error at its pivot.
        let a = Matrix3::new(4.0, 2.0, 0.4, 2.0, 3.0, 0.5, 0.4, 0.5, 2.0);
        let x = Vector3::new(1.0, -2.0, 0.5);
        let mut l = a;
        let mut b = a * x;
        ldlt_in_place(l.as_mut_slice(), 3, 3).unwrap();
        ldlt_solve(l.as_slice(), 3, 3, b.as_mut_slice());
        assert!((b - x).norm() < 1e-14);
        let mut bad = [1.0, 2.0, 2.0, 1.0];
        assert!(matches!(
            ldlt_in_place(&mut bad, 2, 2),
            Err(DynamicsError::NotPositiveDefinite { pivot: 1, .. })
        ));
        // A leading block of a larger buffer (the stick–slip reduced systems).
        let mut big = [4.0, 2.0, 9.0, 2.0, 3.0, 9.0, 9.0, 9.0, 9.0];
        let mut rhs = [0.0, -4.0, 7.0];
        ldlt_in_place(&mut big, 2, 3).unwrap();
        ldlt_solve(&big, 2, 3, &mut rhs[..2]);
        assert!((rhs[0] - 1.0).abs() < 1e-14 && (rhs[1] + 2.0).abs() < 1e-14 && rhs[2] == 7.0);
    }

    #[test]
    fn sin_cos_all_matches_std() {
        // Across many quadrants, at the multiples of π/4 where the kernels meet, near the
        // zeros, and past the fallback bound; 2 ulp of 1 is 4.4e-16.
        let mut xs: Vec<f64> = (-4000..=4000)
            .map(|i| i as f64 * 0.001_234_567 * 7.3)
            .collect();
        for k in -40..=40 {
            let b = k as f64 * std::f64::consts::FRAC_PI_4;
            xs.extend([b, b + 1e-9, b - 1e-9, b + 1e-300]);
        }
        xs.extend([0.0, -0.0, 1e-310, 3e4, -7.77e4, 2e5, -1e9]);
        let mut s = vec![0.0; xs.len()];
        let mut c = vec![0.0; xs.len()];
        sin_cos_all(&xs, &mut s, &mut c);
        for (j, x) in xs.iter().enumerate() {
            let (es, ec) = x.sin_cos();
            assert!((s[j] - es).abs() <= 4.5e-16, "sin {x}: {} vs {es}", s[j]);
            assert!((c[j] - ec).abs() <= 4.5e-16, "cos {x}: {} vs {ec}", c[j]);
        }
        let (mut s, mut c) = ([0.0; 2], [0.0; 2]);
        sin_cos_all(&[f64::NAN, f64::INFINITY], &mut s, &mut c);
        assert!(s.iter().chain(&c).all(|v| v.is_nan()));
    }

    #[test]
    fn signed_permutations_are_recognised() {
        // Rx(90°) = [[1, 0, 0], [0, 0, −1], [0, 1, 0]]: P·v = (v0, −v2, v1).
        let rx = Rotation3::from_axis_angle(&Vector3::x_axis(), FRAC_PI_2);
        let place = Place::from_matrix(rx.matrix());
        assert_eq!(place, Place::Xp90);
        let v = Vector3::new(1.0, 2.0, 3.0);
        let r = JointRot {
            p: &place,
            c: 1.0,
            s: 0.0,
        };
        assert!((r.mul(&v) - rx * v).norm() < 1e-15);
        assert!((r.tr_mul(&v) - rx.transpose() * v).norm() < 1e-15);
        let r30 = Rotation3::from_axis_angle(&Vector3::x_axis(), 0.5);
        assert!(matches!(Place::from_matrix(r30.matrix()), Place::Dense(_)));
    }

    #[test]
    fn joint_products_equal_dense_ones() {
        // R = P·Rz(θ): R v, Rᵀ v and R J Rᵀ agree with the dense matrix, for each shortcut
        // variant, for general signed permutations (index tables) and for a dense placement.
        let rx = |a: f64| Rotation3::from_axis_angle(&Vector3::x_axis(), a);
        let general = Rotation3::from_euler_angles(0.3, -0.7, 1.1);
        let cases = [
            (Rotation3::identity(), Some(Place::Id)),
            (rx(FRAC_PI_2), Some(Place::Xp90)),
            (rx(-FRAC_PI_2), Some(Place::Xm90)),
            (rx(PI), Some(Place::X180)),
            (
                Rotation3::from_axis_angle(&Vector3::y_axis(), FRAC_PI_2),
                None,
            ),
            (
                rx(FRAC_PI_2) * Rotation3::from_axis_angle(&Vector3::z_axis(), -FRAC_PI_2),
                None,
            ),
            (general, None),
        ];
        let v = Vector3::new(0.3, -1.2, 2.0);
        let j = Matrix3::new(2.0, 0.1, -0.3, 0.1, 1.5, 0.2, -0.3, 0.2, 1.0);
        for (rot, variant) in cases {
            let m = rot.matrix();
            let place = Place::from_matrix(m);
            match variant {
                Some(v) => assert_eq!(place, v),
                None => assert!(matches!(place, Place::Perm(_) | Place::Dense(_))),
            }
            assert!((place.matrix() - m).norm() < 1e-15);
            for theta in [0.7, -2.9] {
                let (s, c) = f64::sin_cos(theta);
                let pr = JointRot { p: &place, c, s };
                let dense = m * Rotation3::from_axis_angle(&Vector3::z_axis(), theta).matrix();
                assert!((pr.mul(&v) - dense * v).norm() < 1e-14);
                assert!((pr.tr_mul(&v) - dense.transpose() * v).norm() < 1e-14);
                assert!((pr.conj(&j) - dense * j * dense.transpose()).norm() < 1e-14);
                assert!((pr.matrix() - dense).norm() < 1e-15);
            }
        }
    }

    #[test]
    fn axis_frames_are_rotations_taking_z_to_the_axis() {
        // ±x, ±y, ±z give exact signed permutations; a general axis a proper rotation.
        let axes = [
            Vector3::x(),
            -Vector3::x(),
            Vector3::y(),
            -Vector3::y(),
            Vector3::z(),
            -Vector3::z(),
            Vector3::new(0.48, -0.6, 0.64),
            Vector3::new(0.0, 0.6, 0.8),
        ];
        for (i, a) in axes.iter().enumerate() {
            let q = frame_for_axis(a);
            assert!((q * Vector3::z() - a).norm() < 1e-15, "{a:?}");
            assert!((q.transpose() * q - Matrix3::identity()).norm() < 1e-15);
            assert!((q.determinant() - 1.0).abs() < 1e-15);
            if i < 6 {
                assert!(Place::from_matrix(&q).is_permutation());
                assert!(q.iter().all(|x| *x == 0.0 || x.abs() == 1.0));
            }
        }
    }
}
