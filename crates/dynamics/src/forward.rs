//! Rigid-body forward dynamics θ̈ = H(θ)⁻¹(τ − C(θ, θ̇)·θ̇ − g(θ)) by CRBA + RNEA and a Cholesky
//! solve (Featherstone 2008, §6.1, "method 1"). The actuated arm's forward dynamics (eq. 2 of
//! the paper) is in [`crate::actuated`] and, with friction and faults, [`crate::state_derivative`].

use crate::crba::{HOut, terms_into};
use crate::error::{Result, check_vec};
use crate::kernel::{ldlt_in_place, ldlt_solve};
use crate::model::{Data, Model, dispatch};
use nalgebra::{DVector, Dim};

/// Joint accelerations θ̈ [rad/s²] of the rigid arm (no motors, no friction) under joint
/// torques `tau` [N·m], at `q` [rad], `qd` [rad/s]; written into `data.qdd` (also fills
/// `data.H` and `data.nle`).
///
/// Errors on wrong lengths or non-finite inputs, and [`crate::DynamicsError::NotPositiveDefinite`]
/// if H is not positive definite (degenerate inertial data).
pub fn forward_dynamics<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<&'a DVector<f64>> {
    let n = model.dof();
    check_vec("q", q, n)?;
    check_vec("qd", qd, n)?;
    check_vec("tau", tau, n)?;
    dispatch!(model, forward_into(model, data, q, qd, tau))?;
    Ok(&data.qdd)
}

/// CRBA + one RNEA sharing the rotations, then the LDLᵀ solve, at size `d`.
#[inline(always)]
fn forward_into<D: Dim>(
    d: D,
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<()> {
    let n = d.value();
    terms_into(d, model, data, q, qd, HOut::H);
    let (qdd, nle, tau) = (
        &mut data.qdd.as_mut_slice()[..n],
        &data.nle.as_slice()[..n],
        &tau[..n],
    );
    for i in 0..n {
        qdd[i] = tau[i] - nle[i];
    }
    data.chol.as_mut_slice()[..n * n].copy_from_slice(&data.H.as_slice()[..n * n]);
    solve_in_place(d, data)
}

/// Factorises `data.chol` (n×n, filled by the caller) by LDLᵀ and solves for `data.qdd` in
/// place, at size `d`.
#[inline(always)]
pub(crate) fn solve_in_place<D: Dim>(d: D, data: &mut Data) -> Result<()> {
    let n = d.value();
    let chol = &mut data.chol.as_mut_slice()[..n * n];
    ldlt_in_place(chol, n, n)?;
    ldlt_solve(chol, n, n, &mut data.qdd.as_mut_slice()[..n]);
    Ok(())
}
