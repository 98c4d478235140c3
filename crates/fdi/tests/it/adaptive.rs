//! The adaptive threshold ([`ftarm_fdi::adaptive`]) against a known model error: the true
//! arm's links and rotors are 5 % heavier than the model's (mass and inertia about the centre of
//! mass, same centres: M' = 1.05·M, (C·θ̇)' = 1.05·C·θ̇, g' = 1.05·g exactly), so the model error
//! torque is −0.05·(M·θ̈ + C·θ̇ + g), which the bound from a stated 6 % covers by construction.
//! The fixed thresholds calibrated on the nominal model raise false alarms on that arm; the same
//! thresholds plus the adaptive bound raise none and still detect the faults.

use crate::common;

use common::*;
use ftarm_control::Arm;
use ftarm_fdi::{CampaignSetup, DriveDraw, LinkDraw, ModelDraw, ModelUncertainty, MonitorOptions};

fn heavier(n: usize, f: f64) -> ModelDraw {
    ModelDraw {
        links: vec![
            LinkDraw {
                mass: f,
                com_shift: [0.0; 3],
                second_moments: [f; 3],
            };
            n
        ],
        drives: vec![
            DriveDraw {
                viscous: 1.0,
                coulomb: 1.0,
                torque_constant: 1.0,
                amplifier_gain: 1.0,
                gear_ratio: 1.0,
                rotor_inertia: f,
            };
            n
        ],
        payload: None,
        smooth_friction: false,
        encoder_noise_std_rad: None,
        current_noise_std_a: 0.0,
    }
}

fn paper_arm() -> Arm {
    Arm::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/sirts.json"
    ))
    .unwrap()
}

#[test]
fn the_bound_explains_a_known_model_error_and_faults_are_still_detected() {
    let arm = paper_arm();
    let n = arm.dof();
    // Thresholds calibrated on the nominal model's fault-free runs, as a user would before
    // the arm is built; the true arm is then 5 % heavier.
    let spec = reference_campaign(30, 7);
    let nominal = CampaignSetup::new(&arm, &spec, None).unwrap();
    let (_, calibrated) = nominal.calibrate(&spec.calibration).unwrap();
    let setup = nominal.with_monitor(calibrated);
    let stated = ModelUncertainty {
        mass_matrix: 0.06,
        coriolis: 0.06,
        gravity: 0.06,
        ..ModelUncertainty::default()
    };
    let adaptive = setup.with_monitor(MonitorOptions {
        adaptive: Some(stated),
        ..setup.monitor().clone()
    });
    let draw = heavier(n, 1.05);
    let (mut fixed_false, mut adaptive_false, mut detected, mut faulty) = (0, 0, 0, 0);
    for i in 0..spec.runs {
        let mut run = spec.run_for(i, n);
        run.model = Some(draw.clone());
        let f = setup.simulate(&run).unwrap();
        let a = adaptive.simulate(&run).unwrap();
        fixed_false += f.false_alarms;
        adaptive_false += a.false_alarms;
        if a.fault.is_some() && a.effective == Some(true) {
            faulty += 1;
            detected += usize::from(a.detection_s.is_some());
        }
    }
    assert!(
        fixed_false > 0,
        "the test needs a model error the fixed threshold sees"
    );
    assert_eq!(adaptive_false, 0, "fixed: {fixed_false}");
    assert!(
        faulty >= 15 && detected as f64 >= 0.9 * faulty as f64,
        "{detected} of {faulty}"
    );
}

#[test]
fn with_no_stated_uncertainty_the_monitor_is_the_fixed_one() {
    // β ≡ 0: every record identical to the monitor without the adaptive block.
    let arm = paper_arm();
    let mut spec = reference_campaign(6, 3);
    spec.calibration.runs = 0;
    let setup = CampaignSetup::new(&arm, &spec, None).unwrap();
    let zero = setup.with_monitor(MonitorOptions {
        adaptive: Some(ModelUncertainty::default()),
        ..setup.monitor().clone()
    });
    for i in 0..spec.runs {
        let run = spec.run_for(i, arm.dof());
        assert_eq!(setup.simulate(&run).unwrap(), zero.simulate(&run).unwrap());
    }
}

#[test]
fn a_bad_stated_uncertainty_is_refused_by_name() {
    let arm = paper_arm();
    let noise = ftarm_fdi::NoiseOptions::default();
    for (u, field) in [
        (
            ModelUncertainty {
                gravity: -0.1,
                ..ModelUncertainty::default()
            },
            "adaptive.gravity",
        ),
        (
            ModelUncertainty {
                mass_matrix: 1.0,
                ..ModelUncertainty::default()
            },
            "adaptive.mass_matrix",
        ),
    ] {
        let opts = MonitorOptions {
            adaptive: Some(u),
            ..MonitorOptions::for_model(arm.model(), &noise).unwrap()
        };
        let e = ftarm_fdi::Monitor::new(arm.model(), 1e-3, &noise, &opts).unwrap_err();
        assert!(e.to_string().contains(field), "{e}");
    }
}
