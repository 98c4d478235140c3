//! [`FixedModel<N>`]: the fixed-size instance of the crate's one implementation of the
//! recursions ([`crate::kernel`], instantiated at `nalgebra::Const<N>`), with nalgebra's
//! `SVector<f64, N>` / `SMatrix<f64, N, N>` in and out and its scratch on the stack
//! ([`FixedData<N>`]). It runs the same code as [`crate::rnea`], [`crate::crba`] and
//! [`crate::forward_dynamics`] on a [`Model`] (which picks the fixed-size instance itself for 5,
//! 6 and 7 joints); it is kept for callers that hold statically sized state.
//!
//! Its contract is unchanged from when it was a separate fast path: `N` joints, all about their
//! frame's z axis (every DH or modified-DH arm). The generic code handles any axis; use
//! [`Model`] for those.

use crate::error::{DynamicsError, Result};
use crate::kernel::{self, Link, Work};
use crate::model::Model;
use nalgebra::{Const, Matrix3, SMatrix, SVector, Vector3};

/// The fixed-size instance (`Const<N>`) of the generic recursions for a chain of `N` revolute
/// joints about z: placements, link inertial parameters and the joint-side actuator terms.
#[derive(Debug, Clone, PartialEq)]
pub struct FixedModel<const N: usize> {
    links: [Link; N],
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

/// Scratch of the fixed-size instance (stack arrays, no allocation).
#[derive(Debug, Clone)]
pub struct FixedData<const N: usize> {
    sn: [f64; N],
    cs: [f64; N],
    f: [Vector3<f64>; N],
    nn: [Vector3<f64>; N],
    cm: [f64; N],
    ch: [Vector3<f64>; N],
    cj: [Matrix3<f64>; N],
}

impl<const N: usize> Default for FixedData<N> {
    fn default() -> Self {
        Self {
            sn: [0.0; N],
            cs: [0.0; N],
            f: [Vector3::zeros(); N],
            nn: [Vector3::zeros(); N],
            cm: [0.0; N],
            ch: [Vector3::zeros(); N],
            cj: [Matrix3::zeros(); N],
        }
    }
}

impl<const N: usize> FixedData<N> {
    fn work(&mut self) -> Work<'_> {
        Work {
            sn: &mut self.sn,
            cs: &mut self.cs,
            f: &mut self.f,
            nn: &mut self.nn,
            cm: &mut self.cm,
            ch: &mut self.ch,
            cj: &mut self.cj,
        }
    }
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
        let sv = |v: &nalgebra::DVector<f64>| SVector::from_column_slice(v.as_slice());
        Ok(Self {
            links: std::array::from_fn(|j| model.links[j].clone()),
            gravity: model.gravity(),
            reflected_inertia: sv(model.reflected_inertia()),
            input_gain: sv(model.input_gain()),
            viscous_joint: sv(model.viscous_joint()),
            coulomb_joint: sv(model.coulomb_joint()),
            voltage_limit: sv(model.voltage_limit()),
        })
    }

    /// The same model holding every placement rotation as a dense matrix (no signed-permutation
    /// shortcut; same numbers, for comparison).
    pub fn dense(mut self) -> Self {
        for l in &mut self.links {
            l.place = l.place.to_dense();
        }
        self
    }

    /// Whether every placement rotation is a signed permutation (the shortcut is in use).
    pub fn uses_permutations(&self) -> bool {
        self.links.iter().all(|l| l.place.is_permutation())
    }

    /// The Newton–Euler passes at `q`; `None` = zero velocity / acceleration.
    fn ne(
        &self,
        d: &mut FixedData<N>,
        q: &SVector<f64, N>,
        qd: Option<&SVector<f64, N>>,
        qdd: Option<&SVector<f64, N>>,
    ) -> SVector<f64, N> {
        let mut w = d.work();
        kernel::rotations(Const::<N>, q.as_slice(), &mut w);
        let mut tau = SVector::<f64, N>::zeros();
        kernel::ne_passes(
            Const::<N>,
            &self.links,
            &mut w,
            self.gravity,
            qd.map(|x| x.as_slice()),
            qdd.map(|x| x.as_slice()),
            tau.as_mut_slice(),
        );
        tau
    }

    /// Inverse dynamics τ = H·θ̈ + C·θ̇ + g [N·m].
    pub fn rnea(
        &self,
        d: &mut FixedData<N>,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        qdd: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        self.ne(d, q, Some(qd), Some(qdd))
    }

    /// Gravity torques g(θ) [N·m].
    pub fn gravity(&self, d: &mut FixedData<N>, q: &SVector<f64, N>) -> SVector<f64, N> {
        self.ne(d, q, None, None)
    }

    /// Nonlinear effects C(θ, θ̇)·θ̇ + g(θ) [N·m].
    pub fn nonlinear_effects(
        &self,
        d: &mut FixedData<N>,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        self.ne(d, q, Some(qd), None)
    }

    /// Mass matrix H(θ) [kg·m²] (CRBA).
    pub fn crba(&self, d: &mut FixedData<N>, q: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        let mut w = d.work();
        kernel::rotations(Const::<N>, q.as_slice(), &mut w);
        let mut h = SMatrix::<f64, N, N>::zeros();
        kernel::crba_pass(Const::<N>, &self.links, &mut w, h.as_mut_slice());
        h
    }

    /// H(θ) and C(θ, θ̇)·θ̇ + g(θ) together, sharing the joint rotations.
    pub fn terms(
        &self,
        d: &mut FixedData<N>,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
    ) -> (SMatrix<f64, N, N>, SVector<f64, N>) {
        let mut w = d.work();
        kernel::rotations(Const::<N>, q.as_slice(), &mut w);
        let mut b = SVector::<f64, N>::zeros();
        kernel::ne_passes(
            Const::<N>,
            &self.links,
            &mut w,
            self.gravity,
            Some(qd.as_slice()),
            None,
            b.as_mut_slice(),
        );
        let mut h = SMatrix::<f64, N, N>::zeros();
        kernel::crba_pass(Const::<N>, &self.links, &mut w, h.as_mut_slice());
        (h, b)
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

/// Solves A·x = b for a symmetric positive definite A with the crate's LDLᵀ
/// ([`kernel::ldlt_in_place`]).
fn solve_spd<const N: usize>(
    mut a: SMatrix<f64, N, N>,
    mut b: SVector<f64, N>,
) -> Result<SVector<f64, N>> {
    kernel::ldlt_in_place(a.as_mut_slice(), N, N)?;
    kernel::ldlt_solve(a.as_slice(), N, N, b.as_mut_slice());
    Ok(b)
}
