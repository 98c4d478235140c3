//! State-feedback pole placement: find K such that the eigenvalues of A − B·K are the requested
//! poles (the control law u = −K·x; for the arm v = v_e − K·x̃, §4.2).
//!
//! Two methods, and a result that says which one was used ([`Method`]):
//! - [`Method::Canonical`] — the paper's route, through the controllability canonical form
//!   ([`canonical`]). For a second-order system `A = [[0, I], [A21, A22]]`, `B = [[0], [B2]]` with
//!   B2 invertible (the arm's linear model), this is the block (Brunovsky) form: each joint gets
//!   its own pole pair and the closed loop decouples. For a single-input system it is Ackermann's
//!   formula (the companion form). Other structures are refused with a typed error.
//! - [`Method::Robust`] — Kautsky, Nichols & Van Dooren (1985), method 0, with Tits & Yang's
//!   (1996) update for complex pairs ([`robust`]): it picks, among all gains placing the poles, one
//!   whose closed-loop eigenvector matrix is well conditioned, so the poles are insensitive to
//!   perturbations. It serves any controllable (A, B), and gives a different (coupled) K from the
//!   canonical method for the same poles on the arm.
//!
//! Every result carries the achieved poles `eig(A − B·K)` matched against the requested ones.

pub mod canonical;
pub mod robust;

use crate::error::{ControlError, Result};
use crate::poles::{PoleMatch, PoleSet, eigenvalues, match_poles};
use crate::structure::{StructureOptions, check_shape, require_controllable};
use nalgebra::{Complex, DMatrix};
use serde::{Deserialize, Serialize};

/// Which placement method to use (and which one a result used).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Controllability canonical form (paper §4.2): block form for second-order systems with an
    /// invertible input block, Ackermann's formula for single-input systems.
    #[default]
    Canonical,
    /// Kautsky–Nichols–Van Dooren / Tits–Yang robust eigenstructure assignment.
    Robust,
    /// Linear–quadratic regulator (a controller from weights, not poles; [`crate::lqr`]).
    Lqr,
    /// Steady-state Kalman observer (an observer from noise covariances; [`crate::lqr`]).
    Kalman,
}

impl Method {
    /// The method's name as on the command line.
    pub fn name(&self) -> &'static str {
        match self {
            Method::Canonical => "canonical",
            Method::Robust => "robust",
            Method::Lqr => "lqr",
            Method::Kalman => "kalman",
        }
    }
}

impl std::str::FromStr for Method {
    type Err = ControlError;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "canonical" => Ok(Method::Canonical),
            "robust" => Ok(Method::Robust),
            "lqr" => Ok(Method::Lqr),
            "kalman" => Ok(Method::Kalman),
            _ => Err(ControlError::InvalidOption {
                name: "method".to_owned(),
                reason: format!("'{s}' is not one of 'canonical', 'robust', 'lqr', 'kalman'"),
            }),
        }
    }
}

/// Tunables of the placement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaceOptions {
    /// Controllability test (run before every placement).
    pub structure: StructureOptions,
    /// Robust method: stop when |det X| changes by less than this fraction over one sweep.
    /// Default 1e-3 (as scipy's `place_poles`).
    pub rtol: f64,
    /// Robust method: maximum number of sweeps. Default 30 (as scipy's `place_poles`).
    pub max_sweeps: usize,
}

impl Default for PlaceOptions {
    fn default() -> Self {
        Self {
            structure: StructureOptions::default(),
            rtol: 1e-3,
            max_sweeps: 30,
        }
    }
}

/// A state-feedback gain and how well it places the poles.
#[derive(Debug, Clone, PartialEq)]
pub struct Placement {
    /// The gain K (m×n): u = −K·x places eig(A − B·K).
    pub k: DMatrix<f64>,
    /// The method that produced K.
    pub method: Method,
    /// Which variant of the method: `"second_order_block"`, `"observability_block"`,
    /// `"ackermann"` or `"knv0_yt"`.
    pub variant: &'static str,
    /// The requested poles, in the order given.
    pub requested: Vec<Complex<f64>>,
    /// eig(A − B·K), matched to the requested poles.
    pub achieved: PoleMatch,
    /// Robust method: 2-norm condition number of the closed-loop eigenvector matrix X
    /// (a bound on the poles' sensitivity, Kautsky et al. 1985, Thm 3.1). `None` otherwise.
    pub eigenvector_condition: Option<f64>,
    /// Robust method: number of sweeps made; LQR / Kalman: matrix-sign iterations. 0 otherwise.
    pub sweeps: usize,
}

/// Places the poles of A − B·K at `poles` with `method`.
///
/// `poles` must have one entry per state and be closed under conjugation. For the canonical
/// method on a second-order system the order matters: joint i (0-based) gets the pair
/// `(poles[2i], poles[2i+1])`, which must be two real poles or a conjugate pair.
///
/// Errors: wrong shapes or NaN; [`ControlError::NotControllable`]; [`ControlError::PoleCount`];
/// [`ControlError::UnpairedPole`]; [`ControlError::PoleMultiplicity`] (robust method: a pole
/// repeated more than rank(B) times); [`ControlError::Structure`] (canonical method on a
/// multi-input system that is not in second-order form).
pub fn place(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    poles: &[Complex<f64>],
    method: Method,
    opts: &PlaceOptions,
) -> Result<Placement> {
    let n = a.nrows();
    check_shape("A", a, n, n)?;
    check_shape("B", b, n, b.ncols())?;
    if poles.len() != n {
        return Err(ControlError::PoleCount {
            expected: n,
            got: poles.len(),
        });
    }
    let set = PoleSet::new(poles)?;
    require_controllable(a, b, &opts.structure)?;
    let (k, variant, cond, sweeps) = match method {
        Method::Canonical => {
            let (k, v) = canonical::place(a, b, poles, &opts.structure)?;
            (k, v, None, 0)
        }
        Method::Robust => {
            let r = robust::place(a, b, &set, opts)?;
            (r.k, "knv0_yt", Some(r.condition), r.sweeps)
        }
        Method::Lqr | Method::Kalman => {
            return Err(ControlError::Structure {
                method: method.name().to_owned(),
                reason: "it designs from weights, not poles: use ftarm_control::lqr (or \
                         DesignOptions::lqr / DesignOptions::kalman)"
                    .to_owned(),
            });
        }
    };
    finish(a, b, k, poles, method, variant, cond, sweeps)
}

fn finish(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    k: DMatrix<f64>,
    poles: &[Complex<f64>],
    method: Method,
    variant: &'static str,
    eigenvector_condition: Option<f64>,
    sweeps: usize,
) -> Result<Placement> {
    if let Some(v) = k.iter().find(|v| !v.is_finite()) {
        return Err(ControlError::PlacementFailed {
            reason: format!("the gain has a non-finite entry {v}"),
        });
    }
    let acl = a - b * &k;
    let achieved = eigenvalues(&acl)?;
    Ok(Placement {
        k,
        method,
        variant,
        requested: poles.to_vec(),
        achieved: match_poles(poles, &achieved),
        eigenvector_condition,
        sweeps,
    })
}

/// An observer gain L such that eig(A − L·C) are `poles` (Luenberger 1964).
///
/// With [`Method::Canonical`] and positions measured (C = [I, 0], A12 invertible: the arm's
/// model and its discretisation), the observability canonical form gives one pole pair per
/// joint ([`canonical::observer_positions_measured`], variant `"observability_block"`).
/// Otherwise by duality: the placement of (Aᵀ, Cᵀ) gives Lᵀ. The returned [`Placement::k`]
/// holds L (n×p) and the achieved poles are those of A − L·C.
///
/// Errors as [`place`], with [`ControlError::NotObservable`] for an unobservable pair.
pub fn place_observer(
    a: &DMatrix<f64>,
    c: &DMatrix<f64>,
    poles: &[Complex<f64>],
    method: Method,
    opts: &PlaceOptions,
) -> Result<Placement> {
    let n = a.nrows();
    check_shape("A", a, n, n)?;
    check_shape("C", c, c.nrows(), n)?;
    if method == Method::Canonical && poles.len() == n {
        PoleSet::new(poles)?;
        if let Some(l) = canonical::observer_positions_measured(a, c, poles, &opts.structure)? {
            crate::structure::require_observable(a, c, &opts.structure)?;
            let acl = a - &l * c;
            let achieved = eigenvalues(&acl)?;
            return Ok(Placement {
                k: l,
                method,
                variant: "observability_block",
                requested: poles.to_vec(),
                achieved: match_poles(poles, &achieved),
                eigenvector_condition: None,
                sweeps: 0,
            });
        }
    }
    let dual = match place(&a.transpose(), &c.transpose(), poles, method, opts) {
        Err(ControlError::NotControllable {
            rank,
            n,
            modes,
            tolerance,
        }) => {
            return Err(ControlError::NotObservable {
                rank,
                n,
                modes,
                tolerance,
            });
        }
        other => other?,
    };
    let l = dual.k.transpose();
    let acl = a - &l * c;
    let achieved = eigenvalues(&acl)?;
    Ok(Placement {
        k: l,
        achieved: match_poles(poles, &achieved),
        ..dual
    })
}
