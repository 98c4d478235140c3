//! ftarm-ident: the dynamic parameters of an arm identified from its motion and torques.
//!
//! The field's standard method (Khalil & Dombre 2002, ch. 12; Gautier 1991; Swevers et al.
//! 1997): the inverse-dynamics model is linear in the parameters, τ = Y(q, q̇, q̈)·π
//! ([`regressor`]); only some combinations of π act on the torques, the **base parameters**,
//! found by a column-pivoted QR of Y stacked over random states ([`base`]); they are estimated
//! by least squares, ordinary or weighted by each joint's error variance, with their standard
//! deviations ([`estimate`]). Logged positions are filtered without phase and differentiated
//! ([`signal`]).
//!
//! ```
//! use ftarm_ident::{Columns, Regressor, base::{self, BaseOptions}};
//! use ftarm_kinematics::Robot;
//!
//! let robot = Robot::from_json_str(include_str!("../../../fixtures/sirts.json")).unwrap();
//! let reg = Regressor::new(&robot, Columns::RIGID);
//! // τ = Y·π at a state, with π read from the robot file.
//! let pi = reg.parameters_of(&robot).unwrap();
//! let y = reg.compute(&[0.1, 0.2, 0.3, 0.4, 0.5], &[0.0; 5], &[0.0; 5]).unwrap();
//! let gravity_torque = &y * &pi;
//! assert_eq!(gravity_torque.len(), 5);
//! // The base parameters: fewer than the 50 standard ones.
//! let b = base::base_parameters(&reg, &robot, &BaseOptions::default()).unwrap();
//! assert!(b.rank() < 50 && b.rank() > 5);
//! ```

pub mod base;
pub mod consistent;
pub mod error;
pub mod estimate;
pub mod excitation;
pub mod fit;
pub mod identify;
pub mod regressor;
pub mod signal;

pub use base::{BaseOptions, BaseParameters};
pub use error::{IdentError, Result};
pub use estimate::{Estimate, Weighting};
pub use regressor::{Columns, LINK_PARAMETERS, Regressor};
