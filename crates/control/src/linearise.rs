//! Local linearisation of the actuated arm, eqs. 5–6 of the paper.
//!
//! The state is x = (x1, x2) = (θ, θ̇) and the model (eq. 1 without the Coulomb term, which a
//! linearisation at rest must drop: paper-notes #2)
//!
//! ```text
//! ẋ1 = x2,   M(θ)·ẋ2 = N·Kc·K·v − N²·Fv·θ̇ − C(θ, θ̇)·θ̇ − g(θ),   M = Ia·N² + H(θ).
//! ```
//!
//! Eq. 6's `A_lin = −[∂Φ/∂ẋ]⁻¹·∂Φ/∂x`, `B_lin = −[∂Φ/∂ẋ]⁻¹·∂Φ/∂v` is the Jacobian of ẋ = f(x, v).
//! At an equilibrium (θe, 0, v_e) the velocity-quadratic term C·θ̇ and the ∂M/∂θ·θ̈ term vanish
//! with their first derivatives, leaving
//!
//! ```text
//! A_lin = [[0, I], [−M⁻¹·∂g/∂θ, −M⁻¹·N²·Fv]],   B_lin = [[0], [M⁻¹·N·Kc·K]],   C_lin = [I, 0]
//! ```
//!
//! (C_lin: positions are measured, paper-notes #5). ∂g/∂θ is computed **analytically**
//! ([`gravity_jacobian`]): with z_i, p_i the axis and origin of joint i and c_k the centre of mass
//! of link k in the base, `g_i = −Σ_{k≥i} m_k·g⃗·(z_i × (c_k − p_i))`, and for j ≤ i
//!
//! ```text
//! ∂g_i/∂θ_j = −Σ_{k≥i} m_k·g⃗·(z_j × (z_i × (c_k − p_i)))
//! ```
//!
//! (rotating joint j turns z_i and c_k − p_i together), the rest by symmetry: ∂g/∂θ is the
//! Hessian of the potential energy.
//!
//! Away from equilibrium ([`linearise`]) the Jacobian has the further terms
//! `−M⁻¹·(∂M/∂θ_j·θ̈0 + ∂(C·θ̇)/∂θ_j)` in the θ columns and `−M⁻¹·2C(θ, θ̇)` in the θ̇ columns
//! (C in Christoffel form, so ∂(C·θ̇)/∂θ̇ = 2C). ∂M/∂θ is the dynamics crate's analytic
//! `inertia_derivatives`; ∂(C·θ̇)/∂θ is a central difference of the Coriolis torque (step
//! [`CORIOLIS_FD_STEP`]), the only numerical derivative here, and zero at rest. The affine model
//! is then `ẋ ≈ f(x0, v0) + A·(x − x0) + B·(v − v0)` with the drift f(x0, v0) reported.

use crate::arm::Arm;
use crate::error::{ControlError, Result};
use crate::linalg;
use crate::operating_point::OperatingPoint;
use ftarm_dynamics::{
    Data, Model, coriolis_matrix, coriolis_torque, gravity, inertia_derivatives,
    mass_matrix_actuated,
};
use nalgebra::{DMatrix, DVector, Point3, Vector3};
use serde::Serialize;

/// Step of the central difference of the Coriolis torque in [`linearise`] [rad]. The error is
/// O(h²): about 1e-12 relative.
pub const CORIOLIS_FD_STEP: f64 = 1e-6;

/// A linear (affine) model `ẋ ≈ drift + A·(x − x0) + B·(v − v0)`, `y = C·x` around (x0, v0).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinearModel {
    /// A_lin (2n×2n) [1/s and 1/s²].
    pub A: DMatrix<f64>,
    /// B_lin (2n×n) [rad/(s²·V)] in the lower block.
    pub B: DMatrix<f64>,
    /// C_lin = [I 0] (n×2n).
    pub C: DMatrix<f64>,
    /// The linearisation state x0 = (θ0, θ̇0).
    pub x0: DVector<f64>,
    /// The linearisation input v0 [V].
    pub v0: DVector<f64>,
    /// f(x0, v0) without the Coulomb term (zero at an equilibrium).
    pub drift: DVector<f64>,
    /// M(θ0) = Ia·N² + H(θ0) [kg·m²].
    pub M: DMatrix<f64>,
    /// ∂g/∂θ at θ0 [N·m/rad].
    pub dg_dq: DMatrix<f64>,
}

impl LinearModel {
    /// Number of joints n.
    pub fn dof(&self) -> usize {
        self.C.nrows()
    }
}

/// ∂g/∂θ [N·m/rad] at `q` [rad], analytically (see the module docs). Symmetric.
pub fn gravity_jacobian(arm: &Arm, q: &[f64]) -> Result<DMatrix<f64>> {
    let robot = arm.robot();
    let chain = robot.chain();
    let frames = chain.frames(q)?;
    let n = chain.dof();
    let grav = robot.gravity();
    let z: Vec<Vector3<f64>> = frames
        .iter()
        .zip(chain.joints())
        .map(|(x, j)| x.rotation * j.axis.into_inner())
        .collect();
    let p: Vec<Vector3<f64>> = frames.iter().map(|x| x.translation.vector).collect();
    let mut c = Vec::with_capacity(n);
    let mut m = Vec::with_capacity(n);
    for (k, x) in frames.iter().enumerate() {
        let link = robot.link(k).ok_or(ControlError::MissingParameter {
            joint: k + 1,
            what: "link inertial parameters".to_owned(),
        })?;
        c.push((x * Point3::from(link.com)).coords);
        m.push(link.mass);
    }
    let mut dg = DMatrix::zeros(n, n);
    for i in 0..n {
        for j in 0..=i {
            let mut s = 0.0;
            for k in i..n {
                s -= m[k] * grav.dot(&z[j].cross(&z[i].cross(&(c[k] - p[i]))));
            }
            dg[(i, j)] = s;
            dg[(j, i)] = s;
        }
    }
    Ok(dg)
}

/// Eq. 5–6 at the equilibrium `op` = (θe, 0, v_e): A_lin, B_lin, C_lin (drift zero).
pub fn linearise_at(arm: &Arm, op: &OperatingPoint) -> Result<LinearModel> {
    let n = arm.dof();
    linearise(arm, op.q_e.as_slice(), &vec![0.0; n], op.v_e.as_slice())
}

/// The Jacobian linearisation of the Coulomb-free actuated model at any (θ0, θ̇0, v0) [rad,
/// rad/s, V], with the drift f(x0, v0) (see the module docs).
pub fn linearise(arm: &Arm, q0: &[f64], qd0: &[f64], v0: &[f64]) -> Result<LinearModel> {
    let model = arm.model();
    let n = model.dof();
    arm.robot().chain().check_q(q0)?;
    check_vectors(n, qd0, v0)?;
    let mut data = Data::new(model);
    let m = mass_matrix_actuated(model, &mut data, q0).clone();
    let chol = m.clone().cholesky().ok_or_else(|| ControlError::Singular {
        what: "actuated mass matrix M(θ)".to_owned(),
        rcond: 0.0,
    })?;
    let g = gravity(model, &mut data, q0).clone();
    let dg = gravity_jacobian(arm, q0)?;
    let cc = coriolis_matrix(model, &mut data, q0, qd0).clone();
    let qd = DVector::from_column_slice(qd0);
    let fv = DMatrix::from_diagonal(model.viscous_joint());
    let gain = DMatrix::from_diagonal(model.input_gain());
    let tau = &gain * DVector::from_column_slice(v0) - &fv * &qd - &cc * &qd - &g;
    let qdd = chol.solve(&tau);

    // θ columns: −M⁻¹ (∂g/∂θ + ∂M/∂θ_j θ̈0 + ∂(Cθ̇)/∂θ_j).
    let mut dtau_dq = -dg.clone();
    let moving = qd.iter().any(|v| *v != 0.0);
    let dh = inertia_derivatives(model, &mut data, q0).clone();
    for j in 0..n {
        let col = dh.columns(j * n, n) * &qdd;
        for i in 0..n {
            dtau_dq[(i, j)] -= col[i];
        }
    }
    if moving {
        dtau_dq -= coriolis_position_jacobian(model, &mut data, q0, qd0);
    }
    let dtau_dqd = -(&fv + &cc * 2.0);

    let mut a = DMatrix::zeros(2 * n, 2 * n);
    a.view_mut((0, n), (n, n)).fill_with_identity();
    a.view_mut((n, 0), (n, n)).copy_from(&chol.solve(&dtau_dq));
    a.view_mut((n, n), (n, n)).copy_from(&chol.solve(&dtau_dqd));
    let mut b = DMatrix::zeros(2 * n, n);
    b.view_mut((n, 0), (n, n)).copy_from(&chol.solve(&gain));
    let mut c = DMatrix::zeros(n, 2 * n);
    c.view_mut((0, 0), (n, n)).fill_with_identity();
    let mut x0 = DVector::zeros(2 * n);
    x0.rows_mut(0, n).copy_from_slice(q0);
    x0.rows_mut(n, n).copy_from_slice(qd0);
    let mut drift = DVector::zeros(2 * n);
    drift.rows_mut(0, n).copy_from_slice(qd0);
    drift.rows_mut(n, n).copy_from(&qdd);
    Ok(LinearModel {
        A: a,
        B: b,
        C: c,
        x0,
        v0: DVector::from_column_slice(v0),
        drift,
        M: m,
        dg_dq: dg,
    })
}

/// q̇0 and v0 have n finite entries.
fn check_vectors(n: usize, qd0: &[f64], v0: &[f64]) -> Result<()> {
    linalg::check_vector("qd0", qd0, n)?;
    linalg::check_vector("v0", v0, n)
}

/// ∂(C(θ, θ̇0)·θ̇0)/∂θ at θ0 by central differences, step [`CORIOLIS_FD_STEP`]·max(|θ_j|, 1).
fn coriolis_position_jacobian(
    model: &Model,
    data: &mut Data,
    q0: &[f64],
    qd0: &[f64],
) -> DMatrix<f64> {
    let n = q0.len();
    let mut out = DMatrix::zeros(n, n);
    let mut qp = q0.to_vec();
    for j in 0..n {
        let h = CORIOLIS_FD_STEP * q0[j].abs().max(1.0);
        qp[j] = q0[j] + h;
        let cp = coriolis_torque(model, data, &qp, qd0).clone();
        qp[j] = q0[j] - h;
        let cm = coriolis_torque(model, data, &qp, qd0).clone();
        qp[j] = q0[j];
        let d = (cp - cm) / (2.0 * h);
        for i in 0..n {
            out[(i, j)] = d[i];
        }
    }
    out
}
