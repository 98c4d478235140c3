//! ftarm-accommodation: what the arm does after a joint has failed and been locked (§5 of
//! Noureddine, Larroque & Rotella 2009, generalised).
//!
//! * [`locked_ik`]: inverse kinematics of the reduced arm (any joint locked at any angle) with
//!   task priorities — exact pose, position first, orientation first — always inside the joint
//!   limits, reporting the errors it cannot close and the limits that stop it;
//! * [`locked_5r`]: the closed-form solution for the paper's 5R arm, derived from eq. 8
//!   (§5.1; paper-notes #6, #7);
//! * [`reduced_workspace`]: the fraction of the workspace (Fig. 8) kept per joint and lock
//!   angle; [`fault_tolerance`]: the smallest singular value of the Jacobian with the locked
//!   joint's column removed (Maciejewski 1990);
//! * [`trajectory`]: synchronised quintic / trapezoidal joint trajectories within velocity and
//!   acceleration limits; [`reconfigure`]: the reduced (n − 1)-joint arm and its redesigned
//!   controller;
//! * [`supervisor`]: the fault-tolerant loop as a library type — a [`Supervisor`] stepped once
//!   per control period with the user's own arm and controller: monitor → isolate → cut power
//!   and brake → lock → reconfigure → re-plan → resume, each transition an [`Event`] with its
//!   time. (The paper's own end-to-end scenario, θe and joint 3's fault, is the xtask's,
//!   built on it.)
//!
//! Everything works for any serial revolute arm, any n and any joint axes. On a redundant arm
//! (n ≥ 7) one locked joint leaves enough freedom for the whole tool pose:
//! [`Priority::Pose`] keeps it where it is reachable, [`LockedIk::solve_or_fall_back`] says
//! when it is not and which priority took over, and the reduced workspace and the
//! fault-tolerance measure report it per joint ([`KeptFraction::keeps_pose`],
//! [`FaultTolerance::keeps_task`]).
//!
//! ```
//! use ftarm_accommodation::{Lock, LockedIk, LockedIkOptions, LockedIkRequest, Priority, Target};
//! use ftarm_kinematics::Robot;
//! use nalgebra::Vector3;
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/sirts.json");
//! let robot = Robot::from_file(path).unwrap();
//! let ik = LockedIk::new(robot.chain(), LockedIkOptions::default()).unwrap();
//! // §5.1: joint 3 locked at 0°, target = the operating point, pitch 10°, yaw 0°.
//! let target = Target::pitch_yaw(Vector3::new(0.30030, 0.52014, 0.79965), 10f64.to_radians(), 0.0);
//! let lock = Lock { joint: 2, angle: 0.0 };
//! let sol = ik.solve(&LockedIkRequest::new(target, lock, Priority::OrientationFirst)).unwrap();
//! let deg: Vec<f64> = sol.q.iter().map(|q| q.to_degrees()).collect();
//! // The paper's (60°, 18°, 0°, −8°, 0°), to its rounding, with ≈ 5.1 cm of position error.
//! assert!((deg[1] - 18.32).abs() < 0.01 && (deg[3] + 8.32).abs() < 0.01);
//! assert!(sol.orientation_met && (sol.position_error - 0.0506).abs() < 1e-3);
//! ```

#![allow(non_snake_case)]

mod angle;
pub mod error;
pub mod fault_tolerance;
pub mod locked_5r;
pub mod locked_ik;
mod priority_step;
pub mod reconfigure;
pub mod reduced_workspace;
pub mod supervisor;
pub mod task;
pub mod trajectory;

pub use error::{AccommodationError, Result};
pub use fault_tolerance::{FaultTolerance, TaskSpace, fault_tolerance, sigma_min_locked};
pub use locked_5r::{Arm5R, ClosedForm};
pub use locked_ik::{
    Accommodated, ActiveLimit, LimitSide, LockedIk, LockedIkOptions, LockedIkRequest,
    LockedIkSolution, Met, StartKind,
};
pub use reconfigure::{ReducedArm, reduced_robot};
pub use reduced_workspace::{
    KeptFraction, LockedVolume, ReducedWorkspace, ReducedWorkspaceOptions, lock_grid, locked_ranks,
    locked_volume, reduced_workspace,
};
pub use supervisor::{
    Event, FaultDetector, LockMode, Mode, NominalLoop, Plant, Supervisor, SupervisorOptions,
};
pub use task::{
    Lock, OrientationComponents, Priority, Target, arm_plane_azimuth, eq8_rotation, pitch_yaw_of,
    pitch_yaw_of_pose,
};
pub use trajectory::{JointTrajectory, Profile, TrajectoryLimits, TrajectoryPoint};
