//! ftarm-kinematics: the robot description and the kinematics of revolute serial arms.
//!
//! A robot is described in a JSON file ([`RobotFile`], validated into a [`Robot`]) by DH, modified
//! DH (Khalil–Kleinfinger, the paper's convention) or general placements, or loaded from URDF
//! ([`urdf`]). Internally a chain is a list of constant joint placements, each followed by a
//! rotation about the joint axis ([`Chain`]): forward kinematics, every frame, the geometric
//! Jacobian (6×n, base frame, rows `[v; ω]`) and the joint limits of eq. 7 (closed intervals).
//!
//! For the paper's 5R arm, [`Sirts5r`] holds eq. 8 in closed form and the closed-form inverse of
//! §4.1 ([`closed_ik`]: every solution, each flagged within/outside the limits). For any chain,
//! [`numeric_ik`] solves by projected Levenberg–Marquardt with selectable task axes, and
//! [`workspace`] samples the reachable positions (Fig. 8), with or without a locked joint.
//! docs/kinematics.md has the conventions and the derivations.
//!
//! ```
//! use ftarm_kinematics::{Robot, Sirts5r};
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/sirts.json");
//! let robot = Robot::from_file(path)?;
//! // The paper's operating point θe = (60°, −4°, 45°, −31°, 0°) (§4.1).
//! let q: Vec<f64> = [60.0_f64, -4.0, 45.0, -31.0, 0.0].iter().map(|d| d.to_radians()).collect();
//! let x = robot.chain().forward(&q)?;
//! let p = x.translation.vector;
//! assert!((p.x - 0.30030).abs() < 1e-5 && (p.y - 0.52014).abs() < 1e-5 && (p.z - 0.79965).abs() < 1e-5);
//!
//! // Back again with the closed form of §4.1: pitch θ234 = 10°, yaw θ5 = 0°.
//! let arm = Sirts5r::from_robot(&robot)?;
//! let sols = arm.ik(&p, 10f64.to_radians(), 0.0)?;
//! let paper = sols.paper_choice().expect("base front, θ3 > 0");
//! assert!(paper.within_limits);
//! assert!(paper.q.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-9));
//! # Ok::<(), ftarm_kinematics::KinematicsError>(())
//! ```

pub mod chain;
pub mod closed_ik;
pub mod error;
pub mod numeric_ik;
pub mod robot;
pub mod sirts5r;
pub mod urdf;
pub mod workspace;

pub use chain::{Chain, Joint, Limits};
pub use closed_ik::{Base, ClosedIkOptions, ClosedIkSolution, ClosedIkSolutions, Elbow, wrap_pi};
pub use error::{KinematicsError, Result};
pub use numeric_ik::{IkData, IkOptions, IkReport, TaskAxes};
pub use robot::{Actuator, LinkInertia, Loaded, Robot, RobotFile, UrdfRobotFile, load, load_label};
pub use sirts5r::{Eq8Pose, Sirts5r, SirtsLengths};
pub use urdf::{ChainSelection, ImportSummary};
