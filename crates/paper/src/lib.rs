//! The paper's own case — *Fault tolerance in robotics* (Noureddine, Larroque, Rotella, 2009) —
//! as numbers, in one place.
//!
//! The library crates of ftarm work on any revolute arm and default to nothing of the paper's:
//! their scenarios take the start, the target and the fault from the caller. What the paper
//! fixes for its 5R arm — the Cartesian target of §4.1 and its θe, the controller poles the
//! project tuned for that arm, the fault of §3.3 and §4.3.1, the FMEA's decomposition of §2 —
//! lives here, for the reproduction
//! (`cargo xtask reproduce`), the tests that check the paper's figures and the examples. The
//! arm itself is `fixtures/sirts.json` (its motors, and the same poles as `servo_poles_rad_s`);
//! the scenario files under `fixtures/scenarios/` state the same case for the command line.
//!
//! ```
//! // θe of §4.1, in degrees as printed, and the target whose closed-form IK gives it.
//! let q_e = ftarm_paper::q_e();
//! assert!((q_e[0].to_degrees() - 60.0).abs() < 1e-12);
//! let (p, pitch, yaw) = ftarm_paper::target();
//! assert!((p[1] / p[0] - 60f64.to_radians().tan()).abs() < 1e-12); // joint 1 at 60°
//! assert!((pitch.to_degrees() - 10.0).abs() < 1e-12 && yaw == 0.0);
//! assert_eq!(ftarm_paper::controller_poles().len(), 10); // two per joint
//! ```

use nalgebra::Complex;

/// θe as printed in §4.1 [deg].
pub const Q_E_DEG: [f64; 5] = [60.0, -4.0, 45.0, -31.0, 0.0];

/// The paper's θe = (60°, −4°, 45°, −31°, 0°) [rad] as printed (§4.1).
pub fn q_e() -> [f64; 5] {
    Q_E_DEG.map(f64::to_radians)
}

/// The paper's Cartesian target (§4.1, paper-notes #1): P = (0.30, 0.30·tan 60°, 0.80) m,
/// pitch 10°, yaw 0° — returned as (P [m], pitch [rad], yaw [rad]).
pub fn target() -> ([f64; 3], f64, f64) {
    let px = 0.30;
    (
        [px, px * 60f64.to_radians().tan(), 0.80],
        10f64.to_radians(),
        0.0,
    )
}

/// The paper arm's controller poles [rad/s], joint by joint: (−7, −9), (−14, −16), (−13, −15),
/// (−30, −40), (−30, −40) — its own setting, also written in fixtures/sirts.json
/// (`servo_poles_rad_s`).
///
/// The issue's reference set ([`reference_controller_poles`]) with joints 2 and 3 made slightly
/// stiffer so that every joint's Coulomb dead band under observer-based feedback is below 0.5°
/// at the paper's θe (0.27, 0.19, 0.48, 0.20, 0.27)° against (0.27, 0.26, 0.55, 0.20, 0.27)°,
/// with still only joint 1 briefly above 10 V on the move from θ0 = 0 (docs/control.md).
pub fn controller_poles() -> Vec<Complex<f64>> {
    [
        -7.0, -9.0, -14.0, -16.0, -13.0, -15.0, -30.0, -40.0, -30.0, -40.0,
    ]
    .map(|r| Complex::new(r, 0.0))
    .to_vec()
}

/// The issue's reference poles [rad/s], joint by joint: (−7, −9), (−12, −14), (−12, −14),
/// (−30, −40), (−30, −40). They settle the paper's move within 1° in 0.77 s but leave joint 3
/// at 0.51° (its dead band is 0.55°); kept for comparison and reproduction.
pub fn reference_controller_poles() -> Vec<Complex<f64>> {
    [
        -7.0, -9.0, -12.0, -14.0, -12.0, -14.0, -30.0, -40.0, -30.0, -40.0,
    ]
    .map(|r| Complex::new(r, 0.0))
    .to_vec()
}

/// The paper's decomposition of a manipulator (§2, Table 1): a controller subsystem and an arm
/// made of mechanical, actuator and sensor subsystems, as the FMEA's subsystem paths.
pub const SUBSYSTEMS: [&str; 4] = [
    "controller",
    "arm/mechanical",
    "arm/actuators",
    "arm/sensors",
];

/// The faulty joint of §3.3 and §4.3.1 (0-based: joint 3).
pub const FAULTY_JOINT: usize = 2;
/// The stuck amplifier's output of §3.3 [V].
pub const STUCK_VOLTAGE: f64 = 5.0;
/// The time of the fault of §4.3.1 [s].
pub const FAULT_TIME: f64 = 3.0;
