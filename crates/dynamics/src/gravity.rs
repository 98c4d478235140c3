//! Gravity torques g(θ) = ∂V/∂θ, V the potential energy of the links (Khalil & Dombre 2002,
//! §9.3): the recursive Newton–Euler algorithm with θ̇ = θ̈ = 0 and the base accelerating
//! upwards at −g.

use crate::model::{Data, Model, dispatch};
use crate::rnea::{NeOut, ne_into};
use nalgebra::DVector;

/// Gravity torques g(θ) [N·m] for joint angles `q` [rad], written into `data.g`.
/// Panics if `q.len()` ≠ n.
#[track_caller]
pub fn gravity<'a>(model: &Model, data: &'a mut Data, q: &[f64]) -> &'a DVector<f64> {
    let n = model.dof();
    assert_eq!(q.len(), n, "gravity: wrong vector length");
    let g = model.gravity();
    dispatch!(model, ne_into(model, data, q, None, None, g, NeOut::G));
    &data.g
}
