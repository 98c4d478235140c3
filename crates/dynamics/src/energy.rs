//! Mechanical energy of the actuated arm, for checks of the simulation: kinetic energy
//! T = ½·θ̇ᵀ·(Ia·N² + H(θ))·θ̇ (links and rotors) and potential energy V = −Σ_j m_j·gᵀ·c_j(θ)
//! (c_j the link's centre of mass in the base).

use crate::actuated::mass_matrix_actuated;
use crate::kernel::joint_matrix;
use crate::model::{Data, Model};
use nalgebra::{Matrix3, Vector3};

/// Kinetic energy ½·θ̇ᵀ·M(θ)·θ̇ [J] of links and rotors. Panics on wrong lengths.
#[track_caller]
pub fn kinetic_energy(model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) -> f64 {
    assert_eq!(qd.len(), model.dof(), "kinetic_energy: wrong vector length");
    let m = mass_matrix_actuated(model, data, q);
    let mut t = 0.0;
    for i in 0..qd.len() {
        for j in 0..qd.len() {
            t += qd[i] * m[(i, j)] * qd[j];
        }
    }
    0.5 * t
}

/// Potential energy of the links in gravity, V = −Σ m·gᵀ·c [J], zero at the base origin.
/// Panics on a wrong length.
#[track_caller]
pub fn potential_energy(model: &Model, q: &[f64]) -> f64 {
    assert_eq!(
        q.len(),
        model.dof(),
        "potential_energy: wrong vector length"
    );
    let g = model.gravity();
    let mut r = Matrix3::identity();
    let mut p = Vector3::zeros();
    let mut v = 0.0;
    for (j, b) in model.links.iter().enumerate() {
        p += r * b.trans;
        r *= joint_matrix(b, q[j]);
        v -= b.mass * g.dot(&(p + r * b.com));
    }
    v
}

/// Total mechanical energy T + V [J].
pub fn total_energy(model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) -> f64 {
    kinetic_energy(model, data, q, qd) + potential_energy(model, q)
}
