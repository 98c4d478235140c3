//! The actuated arm: DC motors, gears and friction on the rigid body (§3.1 of the paper).
//!
//! Eq. 1 with the Coulomb term the paper's substitution drops (paper-notes #2), every matrix
//! diagonal and every quantity on the **joint side**:
//!
//! N·Kc·K·v = (Ia·N² + H(θ))·θ̈ + (N²·Fv + C(θ, θ̇))·θ̇ + N·Fs·sgn(θ̇) + g(θ)
//!
//! | symbol | meaning | side | here |
//! |---|---|---|---|
//! | Ia, Fv, Fs | rotor inertia, viscous and Coulomb friction | motor | [`ftarm_kinematics::Actuator`] |
//! | Ia·N² | reflected rotor inertia [kg·m²] | joint | [`Model::reflected_inertia`] |
//! | N²·Fv | viscous friction [N·m·s/rad] | joint | [`Model::viscous_joint`] |
//! | N·Fs | Coulomb friction level [N·m] | joint | [`Model::coulomb_joint`] |
//! | N·Kc·K | voltage → joint torque [N·m/V] | joint | [`Model::input_gain`], [`input_matrix`] |
//! | M(θ) = Ia·N² + H(θ) | actuated mass matrix [kg·m²] | joint | [`mass_matrix_actuated`] |
//!
//! Forward dynamics (eq. 2) and the state-space form of eq. 3 with x = (θ, θ̇):
//! ẋ₁ = x₂, ẋ₂ = −A(θ, θ̇)·x₂ + B(θ)·v − G(θ) (paper-notes #3: x₂, as eq. 3 prints it), with
//! A = M⁻¹(N²Fv + C), B = M⁻¹·N·Kc·K, G = M⁻¹·g; eq. 4 adds K_d·f_d to ẋ₂ and the output is
//! y = C_y·x + K_m·f_m with C_y = [I 0] (positions measured).

use crate::crba::{HOut, terms_into};
use crate::error::{Result, check_vec};
use crate::forward::solve_in_place;
use crate::kernel::{ldlt_in_place, ldlt_solve};
use crate::model::{Data, Model, dispatch};
use crate::{coriolis_matrix, crba, gravity, nonlinear_effects};
use nalgebra::{DMatrix, DVector, Dim};
use serde::Serialize;

/// The actuated mass matrix M(θ) = Ia·N² + H(θ) [kg·m²], written into `data.M`.
/// Panics if `q.len()` ≠ n.
#[track_caller]
pub fn mass_matrix_actuated<'a>(model: &Model, data: &'a mut Data, q: &[f64]) -> &'a DMatrix<f64> {
    crba(model, data, q);
    data.M.copy_from(&data.H);
    for j in 0..model.dof() {
        data.M[(j, j)] += model.reflected_inertia()[j];
    }
    &data.M
}

/// M(θ) = Ia·N² + H(θ) into `data.M` and C(θ, θ̇)·θ̇ + g(θ) into `data.nle`, in one pass that
/// shares the joint rotations (CRBA and RNEA, Featherstone 2008 §6.2 and §5.3): the same
/// values as [`mass_matrix_actuated`] then [`crate::nonlinear_effects`], for the cost of
/// about one and a half. For a model-based observer or controller that needs both at every
/// stage. Panics (API misuse) on wrong lengths.
#[track_caller]
pub fn actuated_terms(model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) {
    let n = model.dof();
    assert!(
        q.len() == n && qd.len() == n,
        "actuated_terms: wrong vector length"
    );
    dispatch!(model, actuated_terms_into(model, data, q, qd));
}

#[inline(always)]
fn actuated_terms_into<D: Dim>(d: D, model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) {
    let n = d.value();
    terms_into(d, model, data, q, qd, HOut::M);
    let m = &mut data.M.as_mut_slice()[..n * n];
    let ri = &model.reflected_inertia().as_slice()[..n];
    for j in 0..n {
        m[j + j * n] += ri[j];
    }
}

/// Solves M(θ)·x = b in place (`b` becomes x) with the actuated mass matrix `data.M` as
/// [`actuated_terms`] or [`mass_matrix_actuated`] left it, by the LDLᵀ factorisation the
/// dynamics use everywhere (its factor goes into the workspace; `data.M` is kept).
///
/// Errors: [`crate::DynamicsError::NotPositiveDefinite`] for a degenerate mass matrix. Panics
/// (API misuse) if `b.len()` ≠ n.
#[track_caller]
pub fn solve_mass_matrix(model: &Model, data: &mut Data, b: &mut [f64]) -> Result<()> {
    assert!(
        b.len() == model.dof(),
        "solve_mass_matrix: wrong vector length"
    );
    dispatch!(model, solve_mass_into(data, b))
}

#[inline(always)]
fn solve_mass_into<D: Dim>(d: D, data: &mut Data, b: &mut [f64]) -> Result<()> {
    let n = d.value();
    let chol = &mut data.chol.as_mut_slice()[..n * n];
    chol.copy_from_slice(&data.M.as_slice()[..n * n]);
    ldlt_in_place(chol, n, n)?;
    ldlt_solve(chol, n, n, &mut b[..n]);
    Ok(())
}

/// Factorises the actuated mass matrix `data.M` (as [`actuated_terms`] or
/// [`mass_matrix_actuated`] left it) by LDLᵀ into the workspace, for several
/// [`solve_factored_mass_matrix`] with the same M (a model-based observer's prediction that
/// holds M over one sample). The factor lasts until the next call on `data` that solves with
/// the workspace ([`crate::state_derivative`], [`solve_mass_matrix`], forward dynamics).
///
/// Errors: [`crate::DynamicsError::NotPositiveDefinite`] for a degenerate mass matrix.
pub fn factor_mass_matrix(model: &Model, data: &mut Data) -> Result<()> {
    dispatch!(model, factor_mass_into(data))
}

#[inline(always)]
fn factor_mass_into<D: Dim>(d: D, data: &mut Data) -> Result<()> {
    let n = d.value();
    let chol = &mut data.chol.as_mut_slice()[..n * n];
    chol.copy_from_slice(&data.M.as_slice()[..n * n]);
    ldlt_in_place(chol, n, n)
}

/// Solves M·x = b in place (`b` becomes x) with the factor of the last
/// [`factor_mass_matrix`] on `data`. Panics (API misuse) if `b.len()` ≠ n.
#[track_caller]
pub fn solve_factored_mass_matrix(model: &Model, data: &Data, b: &mut [f64]) {
    assert!(
        b.len() == model.dof(),
        "solve_factored_mass_matrix: wrong vector length"
    );
    dispatch!(model, solve_factored_into(data, b));
}

#[inline(always)]
fn solve_factored_into<D: Dim>(d: D, data: &Data, b: &mut [f64]) {
    let n = d.value();
    ldlt_solve(&data.chol.as_slice()[..n * n], n, n, &mut b[..n]);
}

/// The input matrix N·Kc·K (diagonal) [N·m/V].
pub fn input_matrix(model: &Model) -> DMatrix<f64> {
    DMatrix::from_diagonal(model.input_gain())
}

/// The joint-side viscous friction matrix N²·Fv (diagonal) [N·m·s/rad].
pub fn viscous_matrix(model: &Model) -> DMatrix<f64> {
    DMatrix::from_diagonal(model.viscous_joint())
}

/// The joint-side Coulomb friction levels N·Fs (diagonal) [N·m].
pub fn coulomb_matrix(model: &Model) -> DMatrix<f64> {
    DMatrix::from_diagonal(model.coulomb_joint())
}

/// Joint torque N·Kc·K·v [N·m] delivered by amplifier voltages `v` [V] (no saturation, no
/// faults: see [`crate::state_derivative`] for those). Panics on a wrong length.
#[track_caller]
pub fn voltage_to_torque(model: &Model, v: &[f64]) -> DVector<f64> {
    assert_eq!(
        v.len(),
        model.dof(),
        "voltage_to_torque: wrong vector length"
    );
    model
        .input_gain()
        .component_mul(&DVector::from_column_slice(v))
}

/// Voltages that hold the arm at rest at `q` [rad]: v_e = (N·Kc·K)⁻¹·g(θ) [V] (§4.2 of the
/// paper; Coulomb friction could hold it with less, this is the friction-free value).
pub fn equilibrium_voltage(model: &Model, data: &mut Data, q: &[f64]) -> Result<DVector<f64>> {
    model.check_actuated()?;
    check_vec("q", q, model.dof())?;
    let g = gravity(model, data, q);
    Ok(g.component_div(model.input_gain()))
}

/// The Coulomb term of eq. 1, N·Fs·sgn(θ̇) with sgn(0) = 0 [N·m].
pub fn coulomb_sign_torque(model: &Model, qd: &[f64]) -> DVector<f64> {
    DVector::from_iterator(
        model.dof(),
        qd.iter()
            .zip(model.coulomb_joint().iter())
            .map(|(&w, &f)| f * sign0(w)),
    )
}

/// sgn with sgn(0) = 0.
pub(crate) fn sign0(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Forward dynamics of the actuated arm, eq. 2 of the paper with the Coulomb term
/// (paper-notes #2) as the discontinuous sgn(θ̇), sgn(0) = 0, when `with_coulomb`:
/// θ̈ = M⁻¹(N·Kc·K·v − (N²·Fv + C)·θ̇ − N·Fs·sgn(θ̇) − g) [rad/s²], into `data.qdd`.
///
/// No saturation and no faults (the voltage is what the motor gets); the simulator's
/// [`crate::state_derivative`] adds those and a numerical treatment of the Coulomb term.
pub fn actuated_forward_dynamics<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
    qd: &[f64],
    v: &[f64],
    with_coulomb: bool,
) -> Result<&'a DVector<f64>> {
    model.check_actuated()?;
    let n = model.dof();
    check_vec("q", q, n)?;
    check_vec("qd", qd, n)?;
    check_vec("voltage", v, n)?;
    mass_matrix_actuated(model, data, q);
    nonlinear_effects(model, data, q, qd);
    data.chol.copy_from(&data.M);
    for i in 0..n {
        let coulomb = if with_coulomb {
            model.coulomb_joint()[i] * sign0(qd[i])
        } else {
            0.0
        };
        data.qdd[i] =
            model.input_gain()[i] * v[i] - model.viscous_joint()[i] * qd[i] - coulomb - data.nle[i];
    }
    solve_in_place(nalgebra::Dyn(n), data)?;
    Ok(&data.qdd)
}

/// The matrices of eq. 3 at a state (θ, θ̇), and their 2n-state block forms.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[allow(non_snake_case)]
pub struct StateSpace {
    /// A(θ, θ̇) = M⁻¹(N²·Fv + C(θ, θ̇)), n×n [1/s].
    pub A: DMatrix<f64>,
    /// B(θ) = M⁻¹·N·Kc·K, n×n [rad/(s²·V)].
    pub B: DMatrix<f64>,
    /// G(θ) = M⁻¹·g(θ), n [rad/s²].
    pub G: DVector<f64>,
    /// M(θ)⁻¹ = (Ia·N² + H)⁻¹ [1/(kg·m²)]: the distribution of a joint-torque fault into ẋ₂.
    pub M_inv: DMatrix<f64>,
}

impl StateSpace {
    /// The 2n×2n matrix [[0, I], [0, −A]] of eq. 3.
    pub fn a_full(&self) -> DMatrix<f64> {
        let n = self.A.nrows();
        let mut m = DMatrix::zeros(2 * n, 2 * n);
        m.view_mut((0, n), (n, n)).fill_with_identity();
        m.view_mut((n, n), (n, n)).copy_from(&(-&self.A));
        m
    }
    /// The 2n×n matrix [[0], [B]] of eq. 3.
    pub fn b_full(&self) -> DMatrix<f64> {
        let n = self.A.nrows();
        let mut m = DMatrix::zeros(2 * n, n);
        m.view_mut((n, 0), (n, n)).copy_from(&self.B);
        m
    }
    /// The 2n vector [0; −G] of eq. 3.
    pub fn g_full(&self) -> DVector<f64> {
        let n = self.A.nrows();
        let mut g = DVector::zeros(2 * n);
        g.rows_mut(n, n).copy_from(&(-&self.G));
        g
    }
    /// ẋ of eq. 4 at state `x` (2n) and voltage `v` (n): [[0, I], [0, −A]]·x + [0; B]·v +
    /// [0; −G] + [0; K_d·f_d], with `kd_fd` = K_d·f_d [rad/s²] (zero if `None`).
    /// The Coulomb term is not part of eq. 3/4 (paper-notes #2). Panics on wrong lengths.
    #[track_caller]
    pub fn derivative(&self, x: &[f64], v: &[f64], kd_fd: Option<&[f64]>) -> DVector<f64> {
        let n = self.A.nrows();
        assert!(
            x.len() == 2 * n && v.len() == n,
            "StateSpace::derivative: wrong length"
        );
        let x2 = DVector::from_column_slice(&x[n..]);
        let mut xd2 = -&self.A * &x2 + &self.B * DVector::from_column_slice(v) - &self.G;
        if let Some(f) = kd_fd {
            assert_eq!(f.len(), n, "StateSpace::derivative: wrong K_d f_d length");
            xd2 += DVector::from_column_slice(f);
        }
        let mut xd = DVector::zeros(2 * n);
        xd.rows_mut(0, n).copy_from(&x2);
        xd.rows_mut(n, n).copy_from(&xd2);
        xd
    }
}

/// The output matrix C_y = [I 0] of eq. 3 (positions measured), n×2n.
pub fn output_matrix(n: usize) -> DMatrix<f64> {
    let mut c = DMatrix::zeros(n, 2 * n);
    c.view_mut((0, 0), (n, n)).fill_with_identity();
    c
}

/// The output y = C_y·x + K_m·f_m of eq. 4's measurement equation [rad]; `km_fm` = K_m·f_m.
#[track_caller]
pub fn output(x: &[f64], km_fm: Option<&[f64]>) -> DVector<f64> {
    assert!(x.len().is_multiple_of(2), "output: x must hold (q, qd)");
    let n = x.len() / 2;
    let mut y = DVector::from_column_slice(&x[..n]);
    if let Some(f) = km_fm {
        assert_eq!(f.len(), n, "output: wrong K_m f_m length");
        y += DVector::from_column_slice(f);
    }
    y
}

/// The matrices A(θ, θ̇), B(θ), G(θ) of eq. 3 at `q` [rad], `qd` [rad/s].
pub fn state_space(model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) -> Result<StateSpace> {
    model.check_actuated()?;
    let n = model.dof();
    check_vec("q", q, n)?;
    check_vec("qd", qd, n)?;
    mass_matrix_actuated(model, data, q);
    let mut l = data.M.clone();
    ldlt_in_place(l.as_mut_slice(), n, n)?;
    let mut m_inv = DMatrix::identity(n, n);
    for c in 0..n {
        ldlt_solve(l.as_slice(), n, n, m_inv.column_mut(c).as_mut_slice());
    }
    let c = coriolis_matrix(model, data, q, qd).clone();
    let g = gravity(model, data, q).clone();
    let a = &m_inv * (viscous_matrix(model) + c);
    let b = &m_inv * input_matrix(model);
    let gg = &m_inv * g;
    Ok(StateSpace {
        A: a,
        B: b,
        G: gg,
        M_inv: m_inv,
    })
}
