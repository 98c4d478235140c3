//! Rigid-body forward dynamics by Featherstone's articulated-body algorithm (ABA; Featherstone,
//! *Rigid Body Dynamics Algorithms*, 2008, ch. 7, Table 7.1), O(n) where CRBA + LDLᵀ
//! ([`crate::forward_dynamics`]) is O(n³).
//!
//! The recursion is written once, in [`crate::kernel`] (`aba_velocities`, `aba_solve`), generic
//! over the size and the joint placement like the other recursions, in spatial vectors at each
//! link's canonical frame (joint about z: S = (ẑ, 0)):
//!
//! 1. base to tip: v_j = X_j·v_{j−1} + S·θ̇_j, c_j = v_j × S·θ̇_j, p_j = v_j ×* I_j·v_j;
//! 2. tip to base: U_j = I^A_j·S, D_j = Sᵀ·U_j + Ia_j (the joint armature), u_j = τ_j −
//!    Sᵀ·p^A_j; the parent gains X_jᵀ·(I^A_j − U_j·U_jᵀ/D_j)·X_j and X_jᵀ·(p^A_j + I^a_j·c_j +
//!    U_j·u_j/D_j);
//! 3. base to tip, from a_0 = −g: a'_j = X_j·a_{j−1} + c_j, θ̈_j = (u_j − U_jᵀ·a'_j)/D_j,
//!    a_j = a'_j + S·θ̈_j.
//!
//! With the reflected rotor inertia Ia·N² as the armature Ia_j, ABA solves exactly
//! (Ia·N² + H)·θ̈ = τ − C·θ̇ − g, the actuated arm of eq. 1; [`crate::state_derivative`] runs it
//! for arms of [`crate::ABA_MIN_DOF`] joints or more ([`crate::ForwardAlgorithm`]), including
//! joints that stick or are locked (hybrid dynamics, Featherstone §9.2: a joint of given
//! acceleration passes its whole articulated inertia on, and the recursion returns the torque it
//! must carry). This module's [`aba`] is the rigid arm (no armature), the counterpart of
//! Pinocchio's `aba`.

use crate::error::{Result, check_vec};
use crate::kernel;
use crate::model::{Data, Model, dispatch};
use nalgebra::{DVector, Dim};

/// Joint accelerations θ̈ [rad/s²] of the rigid arm under joint torques `tau` [N·m] at `q`
/// [rad], `qd` [rad/s], by the articulated-body algorithm; written into `data.qdd`. The same
/// numbers as [`crate::forward_dynamics`] to rounding (tests/it/aba.rs), without H.
///
/// Errors on wrong lengths or non-finite inputs, and
/// [`crate::DynamicsError::NotPositiveDefinite`] (at the joint whose articulated inertia is not
/// positive) for degenerate inertial data. Allocates nothing.
pub fn aba<'a>(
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
    dispatch!(model, aba_into(model, data, q, qd, tau, false))?;
    Ok(&data.qdd)
}

/// ABA at size `d` into `data.qdd`, with the reflected rotor inertia as armature when
/// `actuated`.
#[inline(always)]
pub(crate) fn aba_into<D: Dim>(
    d: D,
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    actuated: bool,
) -> Result<()> {
    let n = d.value();
    kernel::sin_cos_all(&q[..n], &mut data.sn[..n], &mut data.cs[..n]);
    kernel::aba_velocities(d, &model.links, &data.sn, &data.cs, qd, &mut data.ab);
    let armature = actuated.then(|| model.reflected_inertia().as_slice());
    kernel::aba_solve(
        d,
        &model.links,
        &data.sn,
        &data.cs,
        armature,
        model.gravity(),
        tau,
        None,
        &mut data.ab,
        data.qdd.as_mut_slice(),
        data.rhs.as_mut_slice(),
    )
}
