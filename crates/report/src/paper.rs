//! The paper's case, in one place: what the commands fall back on for the paper's arm when the
//! command line or a file does not say.
//!
//! The library crates have no paper defaults: their scenarios take the start, the target and
//! the fault from the caller. The paper's numbers live in its files — the arm
//! (`fixtures/sirts.json`), the scenarios (`fixtures/scenarios/*.json`: θ0 = 0, the Cartesian
//! target of §4.1, the amplifier of joint 3 stuck at +5 V from t = 3 s, joint 2's Coulomb
//! friction × 100 for §3.2, the locked joint 3 of §5.1) and the reference campaign
//! (`fixtures/campaigns/reference.json`) — and this module names the few the CLI uses without
//! a file:
//!
//! | command, without … | falls back on |
//! |---|---|
//! | `--robot` (`campaign`, `fmea-check`, `bench`) | [`ROBOT`], the paper's arm |
//! | `campaign` without `--spec` | [`reference_campaign`] (its five joints: the paper's arm only) |
//! | `linearise`/`place` without `--q` or `--position`, on the paper's arm ([`is_paper_arm`]) | [`q_e`] |
//!
//! `fmea-check` without `--operating-point-deg` takes the arm-neutral default (the middle of
//! each joint's limits), on the paper's arm too: pass `--operating-point-deg 60,-4,45,-31,0`
//! for the paper's θe (the README does). The reproduction's FMEA → detection chain is the
//! `pipeline` scenario, whose file gives the paper's target, hence θe.

use crate::error::{Context, Result};
use ftarm_fdi::CampaignSpec;

/// The paper's arm (its robot file, relative to the repository root).
pub const ROBOT: &str = "fixtures/sirts.json";

/// The reference campaign's file (relative to the repository root).
pub const REFERENCE_CAMPAIGN: &str = "fixtures/campaigns/reference.json";

/// The reference campaign, built into the binary from [`REFERENCE_CAMPAIGN`] so that the file
/// the cluster recipes run and the CLI's default are one: the five joints of the paper's arm at
/// θe = (60°, −4°, 45°, −31°, 0°) (§4.1) with the arm's documented poles (observer 4× faster);
/// amplifier stuck at ±(2…10) V, gain loss of 30–100 %, encoder offset of ±(0.2°…5°), onsets
/// in 0.2–0.8 s of 1.2 s runs at 1 ms starting within ±1° of θe, a 50 ms deadline, 3
/// fault-free runs per 15 faulty ones, quantised encoders, thresholds calibrated on 24
/// fault-free runs; 1000 runs, seed 1.
pub fn reference_campaign() -> Result<CampaignSpec> {
    const TEXT: &str = include_str!("../../../fixtures/campaigns/reference.json");
    CampaignSpec::from_json_str(TEXT).with_context(|| format!("campaign spec {REFERENCE_CAMPAIGN}"))
}

/// Whether `robot` is the paper's arm: the same robot as [`ROBOT`] (built into the binary),
/// whatever file it was read from. The CLI falls back on the paper's θe only for that arm.
pub fn is_paper_arm(robot: &ftarm_kinematics::Robot) -> bool {
    const TEXT: &str = include_str!("../../../fixtures/sirts.json");
    ftarm_kinematics::Robot::from_json_str(TEXT).is_ok_and(|paper| paper == *robot)
}

/// The paper's operating point θe = (60°, −4°, 45°, −31°, 0°) as printed (§4.1) [rad]: the
/// [`ftarm_paper::q_e`].
pub fn q_e() -> Vec<f64> {
    ftarm_paper::q_e().to_vec()
}

#[cfg(test)]
mod tests {
    use super::*;
    use ftarm_fdi::{ArmLimits, FaultKind};

    /// The built-in reference campaign is the paper's: valid on its arm, 1000 runs of seed 1,
    /// at θe with the arm's poles, over the three families on the five joints.
    #[test]
    fn the_reference_campaign_is_the_papers() {
        let spec = reference_campaign().unwrap();
        spec.validate(&ArmLimits {
            dof: 5,
            v_max: 10.0,
        })
        .unwrap();
        assert_eq!((spec.runs, spec.seed), (1000, 1));
        assert_eq!(
            spec.operating_point_deg.as_deref(),
            Some(&[60.0, -4.0, 45.0, -31.0, 0.0][..])
        );
        let c = spec.controller.as_ref().unwrap();
        assert_eq!(
            c.poles,
            vec![
                [-7.0, -9.0],
                [-14.0, -16.0],
                [-13.0, -15.0],
                [-30.0, -40.0],
                [-30.0, -40.0]
            ]
        );
        assert_eq!(c.observer_speedup, Some(4.0));
        let kinds: Vec<FaultKind> = spec.families.iter().map(|f| f.kind).collect();
        assert_eq!(
            kinds,
            [
                FaultKind::ActuatorStuck,
                FaultKind::ActuatorGainLoss,
                FaultKind::EncoderOffset
            ]
        );
        for f in &spec.families {
            assert_eq!(f.joints, vec![0, 1, 2, 3, 4]);
            assert_eq!(f.onset_s, [0.2, 0.8]);
        }
        // Too many joints for any other arm: the campaign is the paper arm's only.
        assert!(
            spec.validate(&ArmLimits {
                dof: 4,
                v_max: 10.0
            })
            .is_err()
        );
        let deg = q_e().iter().map(|v| v.to_degrees()).collect::<Vec<_>>();
        for (a, b) in deg.iter().zip(spec.operating_point_deg.as_ref().unwrap()) {
            assert!((a - b).abs() < 1e-12);
        }
    }
}
