//! The paper's cases, given explicitly (the library has no paper defaults): the reference
//! campaign from its committed file, and the §4.3.1 detection case.
#![allow(dead_code)]

use ftarm_control::Target;
use ftarm_dynamics::{Fault, FaultKind};
use ftarm_fdi::{CampaignSpec, DetectionOptions};

/// The reference campaign of the paper's arm (fixtures/campaigns/reference.json: the five
/// joints at θe = (60°, −4°, 45°, −31°, 0°), the arm's documented poles), with `runs` runs and
/// `seed`.
pub fn reference_campaign(runs: usize, seed: u64) -> CampaignSpec {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/campaigns/reference.json"
    ))
    .unwrap();
    let mut spec = CampaignSpec::from_json_str(&text).unwrap();
    spec.runs = runs;
    spec.seed = seed;
    spec
}

/// The amplifier of joint 3 stuck at +5 V from t = 3 s (§3.3, §4.3.1).
pub fn joint3_stuck_at_3s() -> Fault {
    Fault::new(
        FaultKind::AmplifierStuck {
            joint: 2,
            voltage: 5.0,
        },
        3.0,
    )
}

/// The paper's detection case (§4.3.1, Fig. 7; fixtures/scenarios/detection.json): from θ0 = 0
/// to the closed-form IK of its target, joint 3's amplifier stuck at +5 V from 3 s, for
/// `duration` [s].
pub fn paper_detection(duration: f64) -> DetectionOptions {
    let (p, pitch, yaw) = ftarm_paper::target();
    DetectionOptions::new(
        vec![0.0; 5],
        Target::Cartesian { p, pitch, yaw },
        joint3_stuck_at_3s(),
        duration,
    )
}

/// The limits of the paper's arm (fixtures/sirts.json): five joints, amplifiers ±10 V.
pub fn paper_arm_limits() -> ftarm_fdi::ArmLimits {
    ftarm_fdi::ArmLimits {
        dof: 5,
        v_max: 10.0,
    }
}
