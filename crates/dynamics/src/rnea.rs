//! Inverse dynamics by the recursive Newton–Euler algorithm: τ = H(θ)·θ̈ + C(θ, θ̇)·θ̇ + g(θ).
//!
//! Rigid-body torques only (no motor, gear or friction terms: those are in
//! [`crate::actuated`]). The recursion is the one of Khalil & Dombre (2002, §9.5; Luh, Walker &
//! Paul 1980) in each link's own frame, with the standard inertial parameters (m, h = m·c, J_O);
//! it is Featherstone's RNEA (2008, §5.3) written with 3-vectors. Gravity enters as an upward
//! acceleration of the base, v̇₀ = −g.
//!
//! Forward pass, frame j relative to j−1 with R = R_{j−1,j}, p = origin of j in j−1, axis a:
//! ω_j = Rᵀω_{j−1} + θ̇_j·a; ω̇_j = Rᵀω̇_{j−1} + θ̈_j·a + (Rᵀω_{j−1}) × θ̇_j·a;
//! v̇_j = Rᵀ(v̇_{j−1} + ω̇_{j−1} × p + ω_{j−1} × (ω_{j−1} × p));
//! F_j = m·v̇_j + ω̇_j × h + ω_j × (ω_j × h); N_j = J_O·ω̇_j + ω_j × J_O·ω_j + h × v̇_j.
//! Backward pass: f_j = F_j + R_{j+1} f_{j+1}; n_j = N_j + R_{j+1} n_{j+1} + p_{j+1} × R_{j+1} f_{j+1};
//! τ_j = aᵀ·n_j.

use crate::kernel;
use crate::model::{Data, Model, dispatch, work};
use nalgebra::{DVector, Dim, Vector3};

/// Which result field the Newton–Euler passes write.
#[derive(Clone, Copy)]
pub(crate) enum NeOut {
    /// `data.tau`.
    Tau,
    /// `data.nle`.
    Nle,
    /// `data.g`.
    G,
}

/// Inverse dynamics τ = H(θ)·θ̈ + C(θ, θ̇)·θ̇ + g(θ) [N·m], written into `data.tau`.
///
/// `q` joint angles [rad], `qd` velocities [rad/s], `qdd` accelerations [rad/s²]. Panics if a
/// length differs from n.
#[track_caller]
pub fn rnea<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> &'a DVector<f64> {
    let n = model.dof();
    assert!(
        q.len() == n && qd.len() == n && qdd.len() == n,
        "rnea: wrong vector length"
    );
    let g = model.gravity();
    dispatch!(
        model,
        ne_into(model, data, q, Some(qd), Some(qdd), g, NeOut::Tau)
    );
    &data.tau
}

/// Inverse dynamics of T states at once: τ of each row of the row-major T × n `q` [rad], `qd`
/// [rad/s], `qdd` [rad/s²] into the same row of `tau` [N·m] (a whole log, a batch from Python).
///
/// The numbers of [`rnea`] row by row: bit for bit where every placement is a signed
/// permutation (DH and MDH arms, the UR5, the Panda), to rounding otherwise. Groups of
/// `kernel::lanes::W` rows run the Newton–Euler passes side by side on lane arrays, which the
/// compiler vectorises; the last T mod W rows run [`rnea`]. Panics if the lengths are not
/// T·n for one T.
///
/// Always inlined, so that a caller compiled for wider vectors (a `#[target_feature(enable =
/// "avx2")]` wrapper behind a runtime check, as the Python binding has) gets the kernel
/// compiled for them too. No fused multiply-add is ever formed (Rust does not contract), so
/// every instruction set gives the same numbers.
#[track_caller]
#[inline(always)]
pub fn rnea_rows(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    tau: &mut [f64],
) {
    use kernel::lanes::{L, LaneWork, W, ne_passes};
    let n = model.dof();
    let len = tau.len();
    assert!(
        q.len() == len && qd.len() == len && qdd.len() == len && len.is_multiple_of(n),
        "rnea_rows: lengths are not T·n"
    );
    if n == 0 {
        return;
    }
    let groups = len / n / W;
    let lanes = groups * W * n;
    if groups > 0 {
        let g = model.gravity();
        let mut w = LaneWork::new(n);
        let zero = L([0.0; W]);
        let (mut sn, mut cs, mut vd, mut vdd, mut out) = (
            vec![zero; n],
            vec![zero; n],
            vec![zero; n],
            vec![zero; n],
            vec![zero; n],
        );
        let (mut s1, mut c1) = (vec![0.0; W * n], vec![0.0; W * n]);
        for ((qg, (qdg, qddg)), tg) in q[..lanes]
            .chunks_exact(W * n)
            .zip(qd.chunks_exact(W * n).zip(qdd.chunks_exact(W * n)))
            .zip(tau[..lanes].chunks_exact_mut(W * n))
        {
            // One pass over the group's W·n angles (the same values as W passes of n).
            kernel::sin_cos_all(qg, &mut s1, &mut c1);
            for i in 0..W {
                for j in 0..n {
                    let k = i * n + j;
                    sn[j].0[i] = s1[k];
                    cs[j].0[i] = c1[k];
                    vd[j].0[i] = qdg[k];
                    vdd[j].0[i] = qddg[k];
                }
            }
            ne_passes(&model.links, &mut w, &g, (&sn, &cs), (&vd, &vdd), &mut out);
            for i in 0..W {
                for j in 0..n {
                    tg[i * n + j] = out[j].0[i];
                }
            }
        }
    }
    for (((qr, qdr), qddr), tr) in q[lanes..]
        .chunks_exact(n)
        .zip(qd[lanes..].chunks_exact(n))
        .zip(qdd[lanes..].chunks_exact(n))
        .zip(tau[lanes..].chunks_exact_mut(n))
    {
        tr.copy_from_slice(rnea(model, data, qr, qdr, qddr).as_slice());
    }
}

/// Nonlinear effects C(θ, θ̇)·θ̇ + g(θ) [N·m] (RNEA with θ̈ = 0), written into `data.nle`.
#[track_caller]
pub fn nonlinear_effects<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
    qd: &[f64],
) -> &'a DVector<f64> {
    let n = model.dof();
    assert!(
        q.len() == n && qd.len() == n,
        "nonlinear_effects: wrong vector length"
    );
    let g = model.gravity();
    dispatch!(
        model,
        ne_into(model, data, q, Some(qd), None, g, NeOut::Nle)
    );
    &data.nle
}

/// Coriolis and centrifugal torques C(θ, θ̇)·θ̇ alone [N·m] (RNEA with θ̈ = 0 and no gravity),
/// written into `data.tau`.
#[track_caller]
pub fn coriolis_torque<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
    qd: &[f64],
) -> &'a DVector<f64> {
    let n = model.dof();
    assert!(
        q.len() == n && qd.len() == n,
        "coriolis_torque: wrong vector length"
    );
    let g = Vector3::zeros();
    dispatch!(
        model,
        ne_into(model, data, q, Some(qd), None, g, NeOut::Tau)
    );
    &data.tau
}

/// The Newton–Euler passes of size `d` into the field `out`; `None` means zero velocity /
/// acceleration, `gravity` the gravity vector (zero for C·θ̇ alone).
#[inline(always)]
pub(crate) fn ne_into<D: Dim>(
    d: D,
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: Option<&[f64]>,
    qdd: Option<&[f64]>,
    gravity: Vector3<f64>,
    out: NeOut,
) {
    let mut w = work!(data);
    kernel::rotations(d, q, &mut w);
    let out = match out {
        NeOut::Tau => &mut data.tau,
        NeOut::Nle => &mut data.nle,
        NeOut::G => &mut data.g,
    };
    kernel::ne_passes(
        d,
        &model.links,
        &mut w,
        gravity,
        qd,
        qdd,
        out.as_mut_slice(),
    );
}
