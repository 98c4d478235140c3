//! The fixed-size fast path: the same recursions as [`crate::rnea`] and [`crate::crba`] for a
//! chain of `N` revolute joints all about their frame's z axis (every DH or modified-DH arm,
//! the paper's among them), on stack arrays and nalgebra's `SVector<f64, N>` /
//! `SMatrix<f64, N, N>`. Knowing the axis is z turns R_{j−1,j} = R_placement·Rz(θ) into two
//! scaled column sums, the joint terms into one component, and aᵀ·n into n_z.
//!
//! [`crate::Model::new`] builds a `FixedModel<5>` when it applies and the crate's free functions
//! use it; it can also be used directly for the hot path.

use crate::error::{DynamicsError, Result};
use crate::model::Model;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// A joint rotation R_{j−1,j} = R_placement·Rz(θ) and the three products the recursions need.
trait JointRot: Copy {
    /// R·v.
    fn mul(&self, v: &Vector3<f64>) -> Vector3<f64>;
    /// Rᵀ·v.
    fn tr_mul(&self, v: &Vector3<f64>) -> Vector3<f64>;
    /// R·J·Rᵀ for a symmetric J.
    fn conj(&self, j: &Matrix3<f64>) -> Matrix3<f64>;
}

/// Any placement: R held as a full 3×3 matrix.
#[derive(Debug, Clone, Copy)]
struct Dense(Matrix3<f64>);

impl JointRot for Dense {
    #[inline(always)]
    fn mul(&self, v: &Vector3<f64>) -> Vector3<f64> {
        self.0 * v
    }
    #[inline(always)]
    fn tr_mul(&self, v: &Vector3<f64>) -> Vector3<f64> {
        self.0.tr_mul(v)
    }
    #[inline(always)]
    fn conj(&self, j: &Matrix3<f64>) -> Matrix3<f64> {
        self.0 * j * self.0.transpose()
    }
}

/// A placement rotation that is a signed permutation (every DH/MDH twist that is a multiple of
/// 90°, as all of the paper's are): (P·v)_a = sign_a·v[col_a].
#[derive(Debug, Clone, Copy, PartialEq)]
struct SignedPerm {
    col: [usize; 3],
    sign: [f64; 3],
    /// Pᵀ: (Pᵀ·v)_b = sign_t_b·v[row_b].
    row: [usize; 3],
    sign_t: [f64; 3],
}

impl SignedPerm {
    fn from_matrix(m: &Matrix3<f64>) -> Option<Self> {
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
}

/// The placement rotation P of a joint when it is a signed permutation. The DH and MDH twists
/// 0, ±90° and 180° about x get their own variants, so that products by P are fixed shuffles
/// the compiler sees (a branch per product that always goes the same way, perfectly
/// predicted); any other signed permutation goes through index tables.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Place {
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
}

impl Place {
    fn from_perm(p: SignedPerm) -> Self {
        match (p.col, p.sign) {
            ([0, 1, 2], [1.0, 1.0, 1.0]) => Place::Id,
            ([0, 2, 1], [1.0, -1.0, 1.0]) => Place::Xp90,
            ([0, 2, 1], [1.0, 1.0, -1.0]) => Place::Xm90,
            ([0, 1, 2], [1.0, -1.0, -1.0]) => Place::X180,
            _ => Place::Perm(p),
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
        }
    }
}

/// R = P·Rz(θ) with P a signed permutation: products by R cost a plane rotation and a shuffle.
#[derive(Debug, Clone, Copy)]
struct PermRz {
    p: Place,
    c: f64,
    s: f64,
}

impl JointRot for PermRz {
    #[inline(always)]
    fn mul(&self, v: &Vector3<f64>) -> Vector3<f64> {
        self.p.mul([
            self.c * v.x - self.s * v.y,
            self.s * v.x + self.c * v.y,
            v.z,
        ])
    }
    #[inline(always)]
    fn tr_mul(&self, v: &Vector3<f64>) -> Vector3<f64> {
        let u = self.p.tr_mul(v);
        Vector3::new(
            self.c * u[0] + self.s * u[1],
            self.c * u[1] - self.s * u[0],
            u[2],
        )
    }
    #[inline(always)]
    fn conj(&self, j: &Matrix3<f64>) -> Matrix3<f64> {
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
}

/// A chain of `N` revolute joints about z: placements and link inertial parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct FixedModel<const N: usize> {
    rot_p: [Matrix3<f64>; N],
    perm: Option<[Place; N]>,
    trans: [Vector3<f64>; N],
    mass: [f64; N],
    h: [Vector3<f64>; N],
    j_o: [Matrix3<f64>; N],
    /// m_c,j·(|p_j|²·1 − p_j·p_jᵀ), m_c,j the mass of links j…n (constant part of the carry).
    mpp: [Matrix3<f64>; N],
    gravity: Vector3<f64>,
    /// Ia·N² [kg·m²].
    pub reflected_inertia: SVector<f64, N>,
    /// N·Kc·K [N·m/V].
    pub input_gain: SVector<f64, N>,
    /// N²·Fv [N·m·s/rad].
    pub viscous_joint: SVector<f64, N>,
    /// N·Fs [N·m].
    pub coulomb_joint: SVector<f64, N>,
    /// Amplifier limits [V].
    pub voltage_limit: SVector<f64, N>,
}

/// Scratch of the fixed-size path (stack arrays, no allocation).
#[derive(Debug, Clone)]
pub struct FixedData<const N: usize> {
    f: [Vector3<f64>; N],
    nn: [Vector3<f64>; N],
    cm: [f64; N],
    ch: [Vector3<f64>; N],
    cj: [Matrix3<f64>; N],
}

impl<const N: usize> Default for FixedData<N> {
    fn default() -> Self {
        Self {
            f: [Vector3::zeros(); N],
            nn: [Vector3::zeros(); N],
            cm: [0.0; N],
            ch: [Vector3::zeros(); N],
            cj: [Matrix3::zeros(); N],
        }
    }
}

/// Runs `$body` with `$r` bound to the joint rotations at `$q`, in the cheapest representation
/// the placements allow (signed permutations · Rz, or dense matrices).
macro_rules! with_rotations {
    ($self:ident, $q:expr, |$r:ident| $body:expr) => {
        match &$self.perm {
            Some(perm) => {
                let (sn, cs) = sin_cos_all($q);
                let $r: [PermRz; N] = std::array::from_fn(|j| PermRz {
                    p: perm[j],
                    c: cs[j],
                    s: sn[j],
                });
                $body
            }
            None => {
                let (sn, cs) = sin_cos_all($q);
                let $r: [Dense; N] = std::array::from_fn(|j| {
                    let (s, c) = (sn[j], cs[j]);
                    let rp = &$self.rot_p[j];
                    let a = rp.column(0);
                    let b = rp.column(1);
                    Dense(Matrix3::from_columns(&[
                        a * c + b * s,
                        b * c - a * s,
                        rp.column(2).into(),
                    ]))
                });
                $body
            }
        }
    };
}

impl<const N: usize> FixedModel<N> {
    /// The fixed-size model of `model`; [`DynamicsError::FixedModelMismatch`] if `model` does
    /// not have exactly `N` joints all about z.
    pub fn from_model(model: &Model) -> Result<Self> {
        if model.dof() != N {
            return Err(DynamicsError::FixedModelMismatch {
                reason: format!("the chain has {} joints, not {N}", model.dof()),
            });
        }
        if let Some(j) = model
            .joints
            .iter()
            .position(|j| (j.axis - Vector3::z()).norm() > 1e-12)
        {
            return Err(DynamicsError::FixedModelMismatch {
                reason: format!(
                    "joint {} turns about {:?}, not z",
                    j + 1,
                    model.joints[j].axis.as_slice()
                ),
            });
        }
        let perms: Vec<SignedPerm> = model
            .joints
            .iter()
            .filter_map(|j| SignedPerm::from_matrix(&j.rot))
            .collect();
        Ok(Self {
            rot_p: std::array::from_fn(|j| model.joints[j].rot),
            perm: (perms.len() == N).then(|| std::array::from_fn(|j| Place::from_perm(perms[j]))),
            trans: std::array::from_fn(|j| model.joints[j].trans),
            mass: std::array::from_fn(|j| model.bodies[j].mass),
            h: std::array::from_fn(|j| model.bodies[j].h),
            j_o: std::array::from_fn(|j| model.bodies[j].j_o),
            mpp: std::array::from_fn(|j| {
                let mc: f64 = model.bodies[j..].iter().map(|b| b.mass).sum();
                let p = model.joints[j].trans;
                mc * (Matrix3::identity() * p.norm_squared() - p * p.transpose())
            }),
            gravity: model.gravity(),
            reflected_inertia: SVector::from_column_slice(model.reflected_inertia().as_slice()),
            input_gain: SVector::from_column_slice(model.input_gain().as_slice()),
            viscous_joint: SVector::from_column_slice(model.viscous_joint().as_slice()),
            coulomb_joint: SVector::from_column_slice(model.coulomb_joint().as_slice()),
            voltage_limit: SVector::from_column_slice(model.voltage_limit().as_slice()),
        })
    }

    /// The same model holding every placement rotation as a dense matrix (no signed-permutation
    /// shortcut; same numbers, for comparison).
    pub fn dense(mut self) -> Self {
        self.perm = None;
        self
    }

    /// Whether every placement rotation is a signed permutation (the shortcut is in use).
    pub fn uses_permutations(&self) -> bool {
        self.perm.is_some()
    }

    /// The Newton–Euler passes; `None` = zero velocity / acceleration.
    #[inline(always)]
    fn ne_passes<R: JointRot>(
        &self,
        d: &mut FixedData<N>,
        rot: &[R; N],
        qd: Option<&SVector<f64, N>>,
        qdd: Option<&SVector<f64, N>>,
        with_gravity: bool,
    ) -> SVector<f64, N> {
        let mut w_prev = Vector3::zeros();
        let mut dw_prev = Vector3::zeros();
        let mut dv_prev = if with_gravity {
            -self.gravity
        } else {
            Vector3::zeros()
        };
        for j in 0..N {
            let r = &rot[j];
            let p = &self.trans[j];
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
            let h = &self.h[j];
            let jo = &self.j_o[j];
            d.f[j] = dv * self.mass[j] + dw.cross(h) + w.cross(&w.cross(h));
            d.nn[j] = jo * dw + w.cross(&(jo * w)) + h.cross(&dv);
            w_prev = w;
            dw_prev = dw;
            dv_prev = dv;
        }
        let mut tau = SVector::<f64, N>::zeros();
        let mut f_next = d.f[N - 1];
        let mut n_next = d.nn[N - 1];
        tau[N - 1] = n_next.z;
        for j in (0..N - 1).rev() {
            let r = &rot[j + 1];
            let rf = r.mul(&f_next);
            n_next = d.nn[j] + r.mul(&n_next) + self.trans[j + 1].cross(&rf);
            f_next = d.f[j] + rf;
            tau[j] = n_next.z;
        }
        tau
    }

    /// CRBA (see [`crate::crba`]) with the rotations given.
    #[inline(always)]
    fn crba_pass<R: JointRot>(&self, d: &mut FixedData<N>, rot: &[R; N]) -> SMatrix<f64, N, N> {
        // Composite bodies j…n, built from the tip: entry j−1 is written once, as link j−1's
        // own terms plus the carried composite (no bulk copy of the link terms first).
        d.cm[N - 1] = self.mass[N - 1];
        d.ch[N - 1] = self.h[N - 1];
        d.cj[N - 1] = self.j_o[N - 1];
        for j in (1..N).rev() {
            // Carry the composite body j…n into frame j−1 (see crba::carry_inertia); the
            // m_c(|p|²·1 − p·pᵀ) part is constant (composite masses do not change with θ).
            let r = &rot[j];
            let p = &self.trans[j];
            let m = d.cm[j];
            let rh = r.mul(&d.ch[j]);
            let mut jp = r.conj(&d.cj[j]) + self.mpp[j];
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
            d.cm[j - 1] = self.mass[j - 1] + m;
            d.ch[j - 1] = self.h[j - 1] + rh + m * p;
            d.cj[j - 1] = self.j_o[j - 1] + jp;
        }
        let mut hm = SMatrix::<f64, N, N>::zeros();
        for j in 0..N {
            // Unit θ̈_j about z: f = z × h_c, n = J_c z.
            let ch = &d.ch[j];
            let mut f = Vector3::new(-ch.y, ch.x, 0.0);
            let mut nn: Vector3<f64> = d.cj[j].column(2).into();
            hm[(j, j)] = nn.z;
            for i in (0..j).rev() {
                let r = &rot[i + 1];
                let rf = r.mul(&f);
                nn = r.mul(&nn) + self.trans[i + 1].cross(&rf);
                f = rf;
                hm[(i, j)] = nn.z;
                hm[(j, i)] = nn.z;
            }
        }
        hm
    }

    /// Inverse dynamics τ = H·θ̈ + C·θ̇ + g [N·m].
    pub fn rnea(
        &self,
        d: &mut FixedData<N>,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        qdd: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        with_rotations!(self, q, |r| self.ne_passes(
            d,
            &r,
            Some(qd),
            Some(qdd),
            true
        ))
    }

    /// Gravity torques g(θ) [N·m].
    pub fn gravity(&self, d: &mut FixedData<N>, q: &SVector<f64, N>) -> SVector<f64, N> {
        with_rotations!(self, q, |r| self.ne_passes(d, &r, None, None, true))
    }

    /// Nonlinear effects C(θ, θ̇)·θ̇ + g(θ) [N·m].
    pub fn nonlinear_effects(
        &self,
        d: &mut FixedData<N>,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        with_rotations!(self, q, |r| self.ne_passes(d, &r, Some(qd), None, true))
    }

    /// Mass matrix H(θ) [kg·m²] (CRBA).
    pub fn crba(&self, d: &mut FixedData<N>, q: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        with_rotations!(self, q, |r| self.crba_pass(d, &r))
    }

    /// H(θ) and C(θ, θ̇)·θ̇ + g(θ) together, sharing the joint rotations.
    pub fn terms(
        &self,
        d: &mut FixedData<N>,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
    ) -> (SMatrix<f64, N, N>, SVector<f64, N>) {
        with_rotations!(self, q, |r| {
            let b = self.ne_passes(d, &r, Some(qd), None, true);
            (self.crba_pass(d, &r), b)
        })
    }

    /// Rigid-body forward dynamics θ̈ = H⁻¹(τ − C·θ̇ − g) [rad/s²] (no motors).
    pub fn forward_dynamics(
        &self,
        d: &mut FixedData<N>,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        tau: &SVector<f64, N>,
    ) -> Result<SVector<f64, N>> {
        let (h, b) = self.terms(d, q, qd);
        solve_spd(h, tau - b)
    }

    /// Forward dynamics of the actuated arm with joint-side torque `tau` [N·m] (motor torque
    /// minus friction): θ̈ = (Ia·N² + H)⁻¹(τ − C·θ̇ − g) [rad/s²].
    pub fn actuated_forward_dynamics(
        &self,
        d: &mut FixedData<N>,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        tau: &SVector<f64, N>,
    ) -> Result<SVector<f64, N>> {
        let (mut h, b) = self.terms(d, q, qd);
        for j in 0..N {
            h[(j, j)] += self.reflected_inertia[j];
        }
        solve_spd(h, tau - b)
    }
}

/// Solves A·x = b for a symmetric positive definite A by the square-root-free Cholesky
/// factorisation A = L·D·Lᵀ (Golub & Van Loan, *Matrix Computations*, 4th ed., §4.1), in place
/// on the lower triangle of the column-major `a`: right-looking, so that every update runs down
/// a contiguous column, and one division per pivot. A non-positive pivot means A is not
/// positive definite (a typed error, never a NaN).
#[inline]
pub(crate) fn solve_spd<const N: usize>(
    mut a: SMatrix<f64, N, N>,
    mut b: SVector<f64, N>,
) -> Result<SVector<f64, N>> {
    let mut inv = [0.0; N];
    for j in 0..N {
        let d = a[(j, j)];
        if d.is_nan() || d <= 0.0 || !d.is_finite() {
            return Err(DynamicsError::NotPositiveDefinite { pivot: j, value: d });
        }
        inv[j] = 1.0 / d;
        // Trailing update A_ki −= (A_kj·A_ij)/D_j for i ≤ k, column by column; A_·j still
        // holds L_·j·D_j here.
        for i in j + 1..N {
            let t = a[(i, j)] * inv[j];
            for k in i..N {
                a[(k, i)] -= a[(k, j)] * t;
            }
        }
        for i in j + 1..N {
            a[(i, j)] *= inv[j];
        }
    }
    // L·y = b (column-oriented), then D, then Lᵀ·x = y.
    for j in 0..N {
        let y = b[j];
        for i in j + 1..N {
            b[i] -= a[(i, j)] * y;
        }
    }
    for i in 0..N {
        b[i] *= inv[i];
    }
    for i in (0..N).rev() {
        let mut s = b[i];
        for k in i + 1..N {
            s -= a[(k, i)] * b[k];
        }
        b[i] = s;
    }
    Ok(b)
}

/// sin and cos of every entry, as one branch-free loop the compiler can vectorise; std's
/// `sin_cos` is one libm call per angle, a fifth of the dynamics step on five joints.
///
/// Cody–Waite reduction by π/2 with the three-part constant of fdlibm's `__ieee754_rem_pio2`
/// (exact products for |k| < 2²⁰), then fdlibm's minimax kernels `__kernel_sin` /
/// `__kernel_cos` on [−π/4, π/4] (Sun Microsystems, 1993; errors below 1 ulp on the kernel
/// interval). Angles beyond ±10⁵ rad — no joint gets there, but the input is data — fall back
/// to std.
// fdlibm's constants are kept digit for digit, so that they can be checked against its source.
#[allow(clippy::excessive_precision)]
#[inline(always)]
pub(crate) fn sin_cos_all<const N: usize>(q: &SVector<f64, N>) -> ([f64; N], [f64; N]) {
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
    let mut sn = [0.0; N];
    let mut cs = [0.0; N];
    for j in 0..N {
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
        for j in 0..N {
            if outside(q[j]) {
                (sn[j], cs[j]) = q[j].sin_cos();
            }
        }
    }
    (sn, cs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ldlt_solves_and_rejects() {
        // A x = b for a known SPD A; an indefinite A is a typed error at its pivot.
        let a = SMatrix::<f64, 3, 3>::new(4.0, 2.0, 0.4, 2.0, 3.0, 0.5, 0.4, 0.5, 2.0);
        let x = SVector::<f64, 3>::new(1.0, -2.0, 0.5);
        let got = solve_spd(a, a * x).unwrap();
        assert!((got - x).norm() < 1e-14);
        let bad = SMatrix::<f64, 2, 2>::new(1.0, 2.0, 2.0, 1.0);
        assert!(matches!(
            solve_spd(bad, SVector::<f64, 2>::zeros()),
            Err(DynamicsError::NotPositiveDefinite { pivot: 1, .. })
        ));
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
        for chunk in xs.chunks(7) {
            let mut a = [0.0; 7];
            a[..chunk.len()].copy_from_slice(chunk);
            let (s, c) = sin_cos_all(&SVector::<f64, 7>::from(a));
            for (j, x) in a.iter().enumerate() {
                let (es, ec) = x.sin_cos();
                assert!((s[j] - es).abs() <= 4.5e-16, "sin {x}: {} vs {es}", s[j]);
                assert!((c[j] - ec).abs() <= 4.5e-16, "cos {x}: {} vs {ec}", c[j]);
            }
        }
        let (s, c) = sin_cos_all(&SVector::<f64, 2>::new(f64::NAN, f64::INFINITY));
        assert!(s.iter().chain(&c).all(|v| v.is_nan()));
    }

    #[test]
    fn signed_permutations_are_recognised() {
        // Rx(90°) = [[1, 0, 0], [0, 0, −1], [0, 1, 0]]: P·v = (v0, −v2, v1).
        let rx =
            nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
        let p = SignedPerm::from_matrix(rx.matrix()).unwrap();
        let v = Vector3::new(1.0, 2.0, 3.0);
        assert_eq!(Place::from_perm(p), Place::Xp90);
        let r = PermRz {
            p: Place::from_perm(p),
            c: 1.0,
            s: 0.0,
        };
        assert!((r.mul(&v) - rx * v).norm() < 1e-15);
        assert!((r.tr_mul(&v) - rx.transpose() * v).norm() < 1e-15);
        let r30 = nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), 0.5);
        assert!(SignedPerm::from_matrix(r30.matrix()).is_none());
    }

    #[test]
    fn perm_rz_products_equal_dense_ones() {
        // R = P·Rz(θ): R v, Rᵀ v and R J Rᵀ agree with the dense matrix, for each shortcut
        // variant and for general signed permutations (index tables).
        use nalgebra::Rotation3;
        use std::f64::consts::{FRAC_PI_2, PI};
        let rx = |a: f64| Rotation3::from_axis_angle(&Vector3::x_axis(), a);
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
        ];
        let v = Vector3::new(0.3, -1.2, 2.0);
        let j = Matrix3::new(2.0, 0.1, -0.3, 0.1, 1.5, 0.2, -0.3, 0.2, 1.0);
        for (rot, variant) in cases {
            let m = rot.matrix();
            let place = Place::from_perm(SignedPerm::from_matrix(m).unwrap());
            match variant {
                Some(v) => assert_eq!(place, v),
                None => assert!(matches!(place, Place::Perm(_)), "{place:?}"),
            }
            for theta in [0.7, -2.9] {
                let (s, c) = f64::sin_cos(theta);
                let pr = PermRz { p: place, c, s };
                let dense =
                    Dense(m * Rotation3::from_axis_angle(&Vector3::z_axis(), theta).matrix());
                assert!((pr.mul(&v) - dense.mul(&v)).norm() < 1e-14);
                assert!((pr.tr_mul(&v) - dense.tr_mul(&v)).norm() < 1e-14);
                assert!((pr.conj(&j) - dense.conj(&j)).norm() < 1e-14);
            }
        }
    }
}
