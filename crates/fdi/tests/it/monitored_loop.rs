//! The monitored loop against the control crate's closed loop, and its noise option.

use ftarm_control::{Arm, ClosedLoop, DesignOptions, Implementation, design};
use ftarm_dynamics::{Fault, FaultKind, FaultSet};
use ftarm_fdi::{LoopOptions, MonitorOptions, MonitoredLoop, NoiseOptions};

fn arm() -> Arm {
    Arm::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/sirts.json"
    ))
    .unwrap()
}

fn compare(implementation: Implementation) {
    // Without Gaussian noise the monitored loop is the control crate's loop plus an observer
    // that only listens: every measurement and every command must be the same, bit for bit.
    let arm = arm();
    let q_e = ftarm_paper::q_e();
    let op = ftarm_control::operating_point::from_joints(&arm, &q_e).unwrap();
    let d = design(&arm, &op, &DesignOptions::default()).unwrap();
    let q0 = [0.0; 5];
    let faults = FaultSet::new().with(Fault::new(
        FaultKind::AmplifierStuck {
            joint: 2,
            voltage: 5.0,
        },
        0.1,
    ));
    let cl_opts = ftarm_control::LoopOptions {
        implementation,
        faults: faults.clone(),
        ..ftarm_control::LoopOptions::default()
    };
    let mut cl = ClosedLoop::new(d.clone(), arm.model().clone(), &q0, &cl_opts).unwrap();
    let noise = NoiseOptions::default();
    let ml_opts = LoopOptions {
        implementation,
        faults,
        noise,
        ..LoopOptions::default()
    };
    let mon = MonitorOptions::for_model(arm.model(), &noise).unwrap();
    let mut ml = MonitoredLoop::new(d, arm.model().clone(), &q0, &ml_opts, &mon).unwrap();
    assert_eq!(cl.dt(), ml.dt());
    for _ in 0..150 {
        let a = cl.tick().unwrap().clone();
        let b = ml.tick().unwrap();
        assert_eq!(a.t, b.t);
        assert_eq!(a.y.as_slice(), b.y.as_slice(), "t = {}", a.t);
        assert_eq!(
            a.v_command.as_slice(),
            b.v_command.as_slice(),
            "t = {}",
            a.t
        );
        assert_eq!(a.residual.as_slice(), b.residual.as_slice(), "t = {}", a.t);
        assert_eq!(
            a.theta_hat.as_slice(),
            b.theta_hat.as_slice(),
            "t = {}",
            a.t
        );
        assert_eq!(
            a.v_applied.as_slice(),
            b.v_applied.as_slice(),
            "t = {}",
            a.t
        );
    }
}

#[test]
fn same_ticks_as_the_control_loop_digital() {
    compare(Implementation::Discrete);
}

#[test]
fn same_ticks_as_the_control_loop_continuous() {
    compare(Implementation::Continuous { step: 1e-4 });
}

#[test]
fn gaussian_noise_is_seeded_and_has_its_std() {
    // y − quantise(θ) is the added noise: same seed, same noise; its sample std is σ within
    // 10 % over 5 joints × 400 samples; another seed gives other samples.
    let arm = arm();
    let q_e = ftarm_paper::q_e();
    let op = ftarm_control::operating_point::from_joints(&arm, &q_e).unwrap();
    let d = design(&arm, &op, &DesignOptions::default()).unwrap();
    let sigma = 1e-4;
    let noise = NoiseOptions {
        quantise: false,
        gaussian_std_rad: sigma,
    };
    let run = |seed| {
        let o = LoopOptions {
            noise,
            noise_seed: seed,
            ..LoopOptions::default()
        };
        let mon = MonitorOptions::for_model(arm.model(), &noise).unwrap();
        let mut ml = MonitoredLoop::new(d.clone(), arm.model().clone(), &q_e, &o, &mon).unwrap();
        let mut n = Vec::new();
        for _ in 0..400 {
            let t = ml.tick().unwrap();
            n.extend((0..5).map(|j| t.y[j] - t.q[j]));
        }
        n
    };
    let a = run(7);
    assert_eq!(a, run(7));
    assert_ne!(a, run(8));
    let mean = a.iter().sum::<f64>() / a.len() as f64;
    let sd = (a.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (a.len() - 1) as f64).sqrt();
    assert!((sd / sigma - 1.0).abs() < 0.1, "std {sd}");
}
