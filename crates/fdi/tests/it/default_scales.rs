//! Issue 23, "Done when": with default settings and no calibration, the detection scenario
//! raises no false alarm on the 5R, the UR5, the Panda and the xArm7 with their motor figures
//! varied over a decade of friction and of gear ratio (seeded), and still detects the fault
//! wherever it is larger than the default threshold.
//!
//! The default torque scale is a sum of bounds ([`ftarm_fdi::Scales::from_model`]); the test
//! also checks that the fault-free peak of |τ̂_f| stays below each joint's bound, and that the
//! ℓ1 gains it is built from are what the module docs derive.

use crate::common;

use common::*;
use ftarm_control::{Arm, Target};
use ftarm_fdi::bounds::{ErrorGains, mass_matrix_bound};
use ftarm_fdi::{
    DetectionOptions, DetectionRun, MonitorOptions, NoiseOptions, ObserverOptions, ScaleOptions,
    TorqueBound, detection_scenario,
};
use ftarm_kinematics::Robot;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Fault onset and scenario duration [s].
const ONSET: f64 = 3.0;
const DURATION: f64 = 3.1;
/// A detected fault is seen within this delay [s].
const DEADLINE: f64 = 0.02;

struct Case {
    name: &'static str,
    file: &'static str,
    q0_deg: Vec<f64>,
    target: Target,
}

fn cases() -> Vec<Case> {
    let (p, pitch, yaw) = ftarm_paper::target();
    let joints = |q: &[f64]| Target::Joints(q.iter().map(|d: &f64| d.to_radians()).collect());
    vec![
        Case {
            name: "5R",
            file: "sirts.json",
            q0_deg: vec![0.0; 5],
            target: Target::Cartesian { p, pitch, yaw },
        },
        Case {
            name: "UR5",
            file: "robots/ur5_assumed_motors.json",
            q0_deg: vec![0.0; 6],
            target: joints(&[20.0, -30.0, 45.0, -20.0, 30.0, 0.0]),
        },
        Case {
            name: "Panda",
            file: "robots/panda_assumed_motors.json",
            q0_deg: vec![0.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0],
            target: joints(&[20.0, -30.0, 15.0, -120.0, 10.0, 100.0, 40.0]),
        },
        Case {
            name: "xArm7",
            file: "robots/xarm7_assumed_motors.json",
            q0_deg: vec![0.0; 7],
            target: joints(&[20.0, 15.0, -20.0, 60.0, 10.0, 40.0, 0.0]),
        },
    ]
}

/// The robot of `file` with each joint's friction (Coulomb and viscous) and gear ratio
/// multiplied by the factors given (the amplifier gain divided by the gear's factor).
fn varied(file: &str, friction: &[f64], gear: &[f64]) -> Arm {
    let path = format!("{}/../../fixtures/{file}", env!("CARGO_MANIFEST_DIR"));
    let mut d = Robot::from_file(&path).unwrap().description().clone();
    for (j, jf) in d.joints.iter_mut().enumerate() {
        let a = jf.actuator.as_mut().unwrap();
        a.coulomb *= friction[j];
        a.viscous *= friction[j];
        a.gear_ratio *= gear[j];
        // The drive keeps its joint-side torque per volt N·Kc·K (a lower ratio with a stronger
        // amplifier), so that every variation can hold the operating point within ±V.
        a.amplifier_gain /= gear[j];
    }
    Arm::new(Robot::new(d).unwrap()).unwrap()
}

/// The variations of an n-joint arm: nominal, the four corners of friction ∈ [0.1, 1] ×
/// gear ratio ∈ [10^−½, 10^½], and two per-joint draws (log-uniform) from `seed`.
fn variations(n: usize, seed: u64) -> Vec<(String, Vec<f64>, Vec<f64>)> {
    let mut v = vec![("nominal".to_string(), vec![1.0; n], vec![1.0; n])];
    for (fl, f) in [("friction/10", 0.1), ("friction", 1.0)] {
        for (gl, g) in [
            ("gear/√10", 10f64.powf(-0.5)),
            ("gear·√10", 10f64.powf(0.5)),
        ] {
            v.push((format!("{fl}, {gl}"), vec![f; n], vec![g; n]));
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for k in 0..2 {
        let f: Vec<f64> = (0..n)
            .map(|_| 10f64.powf(rng.random_range(-1.0..0.0)))
            .collect();
        let g: Vec<f64> = (0..n)
            .map(|_| 10f64.powf(rng.random_range(-0.5..0.5)))
            .collect();
        v.push((format!("draw {k}"), f, g));
    }
    v
}

fn run(arm: &Arm, c: &Case) -> DetectionRun {
    let o = DetectionOptions::new(
        c.q0_deg.iter().map(|d| d.to_radians()).collect(),
        c.target.clone(),
        joint3_stuck_at_3s(),
        DURATION,
    );
    assert!(o.design.is_none() && o.monitor.is_none() && o.noise.quantise);
    detection_scenario(arm, &o).unwrap()
}

/// Largest |τ̂_f,j| before the fault, per joint [N·m].
fn fault_free_peak(r: &DetectionRun) -> Vec<f64> {
    let n = r.series.tau_f[0].len();
    let mut peak = vec![0.0f64; n];
    for (t, tau) in r.series.t.iter().zip(&r.series.tau_f) {
        if *t < ONSET {
            for j in 0..n {
                peak[j] = peak[j].max(tau[j].abs());
            }
        }
    }
    peak
}

/// Whether the true fault torque of joint 3 exceeds twice its threshold over the first half of
/// the deadline (an effective fault, by the monitor's own scale).
fn effective(r: &DetectionRun) -> bool {
    let s = &r.series;
    s.t.iter()
        .zip(&s.tau_f_true)
        .zip(&s.tau_threshold)
        .filter(|((t, _), _)| **t >= ONSET && **t < ONSET + 0.5 * DEADLINE)
        .all(|((_, tf), h)| tf[2].abs() > 2.0 * h[2])
}

#[test]
fn no_false_alarm_with_the_defaults_for_any_motor_figures_and_faults_are_detected() {
    let mut worst = (0.0f64, String::new());
    let mut failures = Vec::new();
    let (mut effective_runs, mut detected) = (0, 0);
    for (ci, c) in cases().iter().enumerate() {
        let n = c.q0_deg.len();
        for (label, f, g) in variations(n, 23 + ci as u64) {
            let arm = varied(c.file, &f, &g);
            let what = format!("{} ({label})", c.name);
            let r = run(&arm, c);
            let noise = NoiseOptions::default();
            let bound = TorqueBound::new(
                arm.model(),
                &noise,
                1e-3,
                &ObserverOptions::default(),
                &ScaleOptions::default(),
            )
            .unwrap();
            let peak = fault_free_peak(&r);
            for j in 0..n {
                let ratio = peak[j] / bound.total[j];
                if ratio > worst.0 {
                    worst = (ratio, format!("{what} joint {}", j + 1));
                }
            }
            eprintln!(
                "{what}: false alarms {}, peak/bound {:?}, friction {:?}, quantisation {:?}",
                r.report.false_alarms,
                peak.iter()
                    .zip(&bound.total)
                    .map(|(p, b)| (p / b * 100.0).round() / 100.0)
                    .collect::<Vec<_>>(),
                bound
                    .friction
                    .iter()
                    .map(|v| (v * 1e3).round() / 1e3)
                    .collect::<Vec<_>>(),
                bound
                    .quantisation
                    .iter()
                    .map(|v| (v * 1e3).round() / 1e3)
                    .collect::<Vec<_>>(),
            );
            if r.report.false_alarms != 0 {
                failures.push(format!("{what}: {} false alarms", r.report.false_alarms));
            }
            if effective(&r) {
                effective_runs += 1;
                match r.report.detection_delay {
                    Some(d) if d <= DEADLINE => detected += 1,
                    d => failures.push(format!("{what}: effective fault, delay {d:?}")),
                }
            } else {
                eprintln!("{what}: the fault is below twice the threshold");
            }
        }
    }
    eprintln!(
        "worst fault-free peak / bound: {:.3} ({}); {detected} of {effective_runs} effective faults detected",
        worst.0, worst.1
    );
    assert!(failures.is_empty(), "{failures:#?}");
    assert!(worst.0 < 1.0, "the bound is exceeded: {worst:?}");
    assert!(
        effective_runs >= 20,
        "{effective_runs} effective faults of 28"
    );
}

#[test]
fn the_error_gains_are_the_derived_ones() {
    // ω = 200 rad/s, T = 1 ms: d → d̂ has a non-negative impulse response (ℓ1 gain = DC gain
    // = 1), and S = 2.5·10⁴ s⁻² from the measurement.
    let g = ErrorGains::new(200.0, 1e-3).unwrap();
    assert!((g.unknown_input_l1 - 1.0).abs() < 1e-9, "{g:?}");
    assert!((g.noise_l1 - 2.5018e4).abs() < 2.0, "{g:?}");
    // ℓ2 ≤ ℓ1 and both grow with ω (a faster observer passes more noise).
    let fast = ErrorGains::new(400.0, 1e-3).unwrap();
    assert!(g.noise_l2 < g.noise_l1 && fast.noise_l1 > g.noise_l1);
    for wt in [0.05, 0.5, 1.0, 1.5] {
        let g = ErrorGains::new(wt * 1e3, 1e-3).unwrap();
        assert!((g.unknown_input_l1 - 1.0).abs() < 1e-8, "ω·T = {wt}: {g:?}");
    }
}

#[test]
fn the_mass_matrix_bound_holds_at_random_configurations() {
    // M̄ bounds every entry of M(θ), sampled at 500 seeded configurations per arm.
    let mut rng = ChaCha8Rng::seed_from_u64(2023);
    for c in cases() {
        let n = c.q0_deg.len();
        let arm = varied(c.file, &vec![1.0; n], &vec![1.0; n]);
        let model = arm.model();
        let bound = mass_matrix_bound(model).unwrap();
        let mut data = ftarm_dynamics::Data::new(model);
        for _ in 0..500 {
            let q: Vec<f64> = (0..n).map(|_| rng.random_range(-3.2..3.2)).collect();
            ftarm_dynamics::actuated_terms(model, &mut data, &q, &vec![0.0; n]);
            for j in 0..n {
                for k in 0..n {
                    let m = data.M[(j, k)].abs();
                    assert!(
                        m <= bound[(j, k)] * (1.0 + 1e-12),
                        "{}: M[{j},{k}] = {m}",
                        c.name
                    );
                }
            }
        }
    }
}

#[test]
fn without_quantisation_or_noise_the_scale_is_the_stick_band_and_margin() {
    let arm = varied("sirts.json", &[1.0; 5], &[1.0; 5]);
    let noise = NoiseOptions {
        quantise: false,
        gaussian_std_rad: 0.0,
    };
    let o = MonitorOptions::for_model(arm.model(), &noise).unwrap();
    for j in 0..5 {
        let want = 1.25 * 2.0 * arm.model().coulomb_joint()[j];
        assert!((o.scales.torque[j] - want).abs() < 1e-12 * want);
    }
}
