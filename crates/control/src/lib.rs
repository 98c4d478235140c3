//! ftarm-control: the control stage of §4.1–4.2 of Noureddine, Larroque & Rotella (2009) —
//! operating point, local linearisation (eqs. 5–6), controllability and observability, pole
//! placement, a full-order Luenberger observer, zero-order-hold discretisation, and the closed
//! loop on the nonlinear simulated arm.
//!
//! | step | module | paper |
//! |---|---|---|
//! | θe from joints or a Cartesian target, v_e = (N·Kc·K)⁻¹·g(θe) | [`operating_point`] | §4.1, §4.2 |
//! | A_lin, B_lin, C_lin (analytic, FD-tested) | [`linearise`] | eqs. 5–6 |
//! | controllable / observable (staircase, PBH, Kalman) | [`structure`] | — |
//! | K by the canonical form or robustly (KNV0 / Tits–Yang) | [`place`] | §4.2 |
//! | K by LQR (CARE / DARE), L by a steady-state Kalman observer | [`lqr`], [`riccati`] | — |
//! | L by the observability form or duality; digital observer | [`observer`], [`design`] | §4.2 |
//! | Φ, Γ by ZOH | [`discretise`] | — |
//! | controller + observer on the simulated arm | [`closed_loop`], [`scenario`] | Fig. 5 |
//! | eigenvalues, SVD, QR, LU through faer | [`linalg`] | — |
//!
//! The generic linear-systems part works on any (A, B, C) given as `nalgebra::DMatrix<f64>`:
//!
//! ```
//! use ftarm_control::{place, Method, PlaceOptions};
//! use nalgebra::{Complex, DMatrix};
//! // Double integrator ẍ = u, poles −2 and −3: K = [6, 5].
//! let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
//! let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
//! let poles = [Complex::new(-2.0, 0.0), Complex::new(-3.0, 0.0)];
//! let p = place(&a, &b, &poles, Method::Canonical, &PlaceOptions::default()).unwrap();
//! assert!((p.k[(0, 0)] - 6.0).abs() < 1e-12 && (p.k[(0, 1)] - 5.0).abs() < 1e-12);
//! assert!(p.achieved.max_rel_error < 1e-12);
//! ```
//!
//! and the arm flow is: operating point → design → closed loop.
//!
//! ```
//! use ftarm_control::{Arm, ClosedLoop, LoopOptions, design, operating_point};
//! let arm = Arm::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/sirts.json")).unwrap();
//! let op = operating_point::from_joints(&arm, &ftarm_paper::q_e()).unwrap();
//! let d = design(&arm, &op, &Default::default()).unwrap(); // default poles, 1 ms, canonical
//! assert!(d.controller.achieved.max_rel_error < 1e-9 && d.observer.achieved.max_rel_error < 1e-9);
//! let mut cl = ClosedLoop::new(d, arm.model().clone(), &[0.0; 5], &LoopOptions::default()).unwrap();
//! let tick = cl.tick().unwrap(); // t, true θ, measured y, θ̂, θ̂̇, v commanded and applied
//! assert_eq!(tick.t, 0.0);
//! assert!(tick.v_command[0] > 10.0 && tick.v_applied[0] == 10.0); // joint 1 saturates at first
//! ```
#![allow(non_snake_case)]

pub mod arm;
pub mod closed_loop;
pub mod design;
pub mod discretise;
pub mod error;
pub mod linalg;
pub mod linearise;
pub mod lqr;
pub mod observer;
pub mod operating_point;
pub mod place;
pub mod poles;
pub mod riccati;
pub mod scenario;
pub mod step_response;
pub mod structure;

pub use arm::Arm;
pub use closed_loop::{ClosedLoop, Controller, Implementation, LoopOptions, Series, Tick};
pub use design::{
    Design, DesignOptions, IntegralChoice, IntegralOptions, IntegralSource, PoleRule, PoleSource,
    derived_controller_poles, derived_integral_poles, design,
};
pub use discretise::{Discrete, zoh};
pub use error::{ControlError, Result};
pub use linearise::{LinearModel, gravity_jacobian, linearise, linearise_at};
pub use lqr::{KalmanWeights, LqrWeights, dkalman, dlqr, kalman, lqr};
pub use observer::{DiscreteObserver, Observer, ObserverState};
pub use operating_point::OperatingPoint;
pub use place::{Method, PlaceOptions, Placement, place, place_observer};
pub use poles::{PoleMatch, PoleSet, eigenvalues, match_poles};
pub use riccati::{RiccatiOptions, RiccatiSolution, care, dare};
pub use scenario::{
    ScenarioOptions, ScenarioReport, ScenarioRun, Target, operating_point_scenario,
};
pub use step_response::{JointStep, StepOptions, step_figures};
pub use structure::{
    StructureOptions, StructureReport, controllability, observability, require_controllable,
    require_observable,
};
