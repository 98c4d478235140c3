//! The paper's detection case (§4.3.1, Fig. 7): move θ0 → θe, amplifier 3 stuck at +5 V from
//! t = 3 s. Prints when the fault is detected and where the monitor locates it, and what the
//! paper's residual r = θ − θ̂ does.
//!
//! `cargo run --release -p ftarm-fdi --example detect_joint3`

use ftarm_control::{Arm, Implementation, Target};
use ftarm_dynamics::{Fault, FaultKind};
use ftarm_fdi::{DetectionOptions, detection_scenario};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let arm = Arm::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/sirts.json"
    ))?;
    // The paper's case, given explicitly (as fixtures/scenarios/detection.json): from θ0 = 0 to
    // the closed-form IK of its target, amplifier 3 (index 2) stuck at +5 V from 3 s, 3.5 s.
    let (p, pitch, yaw) = ftarm_paper::target();
    let stuck = Fault::new(
        FaultKind::AmplifierStuck {
            joint: 2,
            voltage: 5.0,
        },
        3.0,
    );
    let paper = DetectionOptions::new(
        vec![0.0; 5],
        Target::Cartesian { p, pitch, yaw },
        stuck,
        3.5,
    );
    for (name, implementation) in [
        ("1 ms digital", Implementation::Discrete),
        (
            "continuous (0.1 ms)",
            Implementation::Continuous { step: 1e-4 },
        ),
    ] {
        let run = detection_scenario(
            &arm,
            &DetectionOptions {
                implementation,
                ..paper.clone()
            },
        )?;
        let r = &run.report;
        let ms = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{:.1} ms", v * 1e3));
        println!("{name}: {}", r.fault);
        println!(
            "  detected {} after the onset by the {} channel; {} false alarms before it",
            ms(r.detection_delay),
            r.detecting_channel.as_deref().unwrap_or("-"),
            r.false_alarms
        );
        if let Some(d) = &r.diagnosis {
            println!(
                "  isolated to {} {} after the onset (estimated fault torque {:.1} N·m, onset {:.3} s)",
                d.location,
                ms(r.isolation_delay),
                d.magnitude,
                d.onset_estimate
            );
        }
        let p = &r.paper_residual;
        let deg = |v: &[f64]| -> Vec<String> {
            v.iter().map(|x| format!("{:.3}", x.to_degrees())).collect()
        };
        println!(
            "  paper's residual r: peak during the motion {:?}°, transient over at {:.2} s, \
             settled at {:?}°, up to {:?}° after the fault",
            deg(&p.peak_before_fault_rad),
            p.transient_end_s,
            deg(&p.settled_rad),
            deg(&p.max_after_fault_rad)
        );
        println!(
            "  a fixed 4-count threshold on r: {} false alarm(s) during the motion; \
             the distance-scheduled one: {}",
            p.fixed_false_alarms, p.adaptive_false_alarms
        );
        if let Some(t) = r.joint_limit_exceeded_s {
            println!("  joint 3 passes its +105° limit at {t:.3} s (no mechanical stops)");
        }
    }
    Ok(())
}
