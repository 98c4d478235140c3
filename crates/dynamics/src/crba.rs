//! The joint-space inertia matrix H(θ) by the composite rigid body algorithm (Featherstone 2008,
//! §6.2; Walker & Orin 1982), written in each link's own frame with the standard inertial
//! parameters (Khalil & Dombre 2002, §9.6).
//!
//! Backward pass: the composite body j…n (mass m_c, first moment h_c, inertia J_c about the
//! origin of frame j) is carried into frame j−1 with R = R_{j−1,j}, p = origin of j in j−1:
//! m' = m_c, h' = R·h_c + m_c·p, J' = R·J_c·Rᵀ − m_c[p×][p×] − [p×][R h_c ×] − [R h_c ×][p×].
//! Column j of H: a unit acceleration of joint j (at rest, no gravity) needs the force
//! f = a_j × h_c and moment n = J_c·a_j at the origin of frame j; carrying (f, n) down the
//! chain, H_ij = a_iᵀ·n in frame i.

use crate::kernel;
use crate::model::{Data, Model, dispatch, work};
use nalgebra::{DMatrix, Dim};

/// The joint-space inertia matrix H(θ) [kg·m²] for joint angles `q` [rad], written into
/// `data.H` (symmetric, both triangles filled). Panics if `q.len()` ≠ n.
#[track_caller]
pub fn crba<'a>(model: &Model, data: &'a mut Data, q: &[f64]) -> &'a DMatrix<f64> {
    assert_eq!(q.len(), model.dof(), "crba: wrong vector length");
    dispatch!(model, crba_into(model, data, q));
    &data.H
}

/// CRBA of size `d` into `data.H`.
#[inline(always)]
fn crba_into<D: Dim>(d: D, model: &Model, data: &mut Data, q: &[f64]) {
    let mut w = work!(data);
    kernel::rotations(d, q, &mut w);
    kernel::crba_pass(d, &model.links, &mut w, data.H.as_mut_slice());
}

/// Which matrix [`terms_into`] writes H into.
#[derive(Clone, Copy)]
pub(crate) enum HOut {
    /// `data.H`.
    H,
    /// `data.M` (the caller adds Ia·N²).
    M,
}

/// H(θ) (into `data.H` or `data.M`) and C(θ, θ̇)·θ̇ + g(θ) (into `data.nle`) of size `d`,
/// sharing the sines and cosines of the joint angles.
#[inline(always)]
pub(crate) fn terms_into<D: Dim>(
    d: D,
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    h: HOut,
) {
    let mut w = work!(data);
    kernel::rotations(d, q, &mut w);
    kernel::ne_passes(
        d,
        &model.links,
        &mut w,
        model.gravity(),
        Some(qd),
        None,
        data.nle.as_mut_slice(),
    );
    let out = match h {
        HOut::H => &mut data.H,
        HOut::M => &mut data.M,
    };
    kernel::crba_pass(d, &model.links, &mut w, out.as_mut_slice());
}
