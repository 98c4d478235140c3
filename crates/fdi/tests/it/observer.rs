//! The fault-torque observer and the isolator against independent computations.

use ftarm_dynamics::{
    CoulombFriction, DynamicsOptions, Fault, FaultKind, FaultSet, Model, SimOptions, SimulatedArm,
};
use ftarm_fdi::fault_observer::{gains, transition};
use ftarm_fdi::isolation::signatures;
use ftarm_fdi::{FaultLocation, FaultObserver, IsolationOptions, Isolator, ObserverOptions};
use ftarm_kinematics::Robot;
use nalgebra::{DMatrix, DVector, Matrix3, RowVector3};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

fn model() -> Model {
    let robot = Robot::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/sirts.json"
    ))
    .unwrap();
    Model::new(&robot).unwrap()
}

fn q_e() -> [f64; 5] {
    [60.0f64, -4.0, 45.0, -31.0, 0.0].map(|d| d.to_radians())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn gains_place_a_triple_pole(w in 10.0..800.0f64, dt in 1e-4..2e-3f64) {
        // The a-posteriori error evolves by A = (I − l·H)·Φ; its characteristic polynomial must
        // be (z − p)³ with p = e^{−ω·dt}: trace 3p, sum of principal 2×2 minors 3p², det p³.
        prop_assume!(w * dt < 1.5);
        let l = gains(w, dt).unwrap();
        let h = RowVector3::new(1.0, 0.0, 0.0);
        let a = (Matrix3::identity() - l * h) * transition(dt);
        let p = (-w * dt).exp();
        let minors = a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(1, 0)]
            + a[(0, 0)] * a[(2, 2)] - a[(0, 2)] * a[(2, 0)]
            + a[(1, 1)] * a[(2, 2)] - a[(1, 2)] * a[(2, 1)];
        prop_assert!((a.trace() - 3.0 * p).abs() < 1e-9);
        prop_assert!((minors - 3.0 * p * p).abs() < 1e-9);
        prop_assert!((a.determinant() - p * p * p).abs() < 1e-9);
    }
}

#[test]
fn signatures_start_as_derived_and_die_out() {
    // σ_S(0) = 1 (a measurement step is seen whole at once), σ_A(0) = T²/2 (a unit
    // acceleration integrated twice over one period); both decay with the error dynamics.
    let dt = 1e-3;
    let l = gains(200.0, dt).unwrap();
    let (a, s) = signatures(&l, dt, 200);
    assert!((s[0] - 1.0).abs() < 1e-15);
    assert!((a[0] - 0.5 * dt * dt).abs() < 1e-18);
    assert!(a[1] > a[0], "the actuator signature first grows");
    assert!(a[199].abs() < 1e-6 * a.iter().fold(0.0f64, |m, v| m.max(v.abs())));
    assert!(s[199].abs() < 1e-6);
}

/// Runs the arm held at θe by gravity compensation plus PD on the true state, with `faults`,
/// feeding the observer; returns the final τ̂_f.
fn estimate_torque(faults: FaultSet, t_end: f64) -> DVector<f64> {
    let m = model();
    let opts = SimOptions {
        dynamics: DynamicsOptions {
            coulomb: CoulombFriction::Off,
            ..DynamicsOptions::default()
        },
        ..SimOptions::default()
    };
    let qe = q_e();
    let mut arm = SimulatedArm::new(m.clone(), &qe, &[0.0; 5], faults, opts).unwrap();
    let dt = 1e-3;
    let mut obs = FaultObserver::new(
        &m,
        dt,
        ObserverOptions {
            coulomb_velocity_scale: None,
            ..ObserverOptions::default()
        },
    )
    .unwrap();
    obs.reset(&qe, &[0.0; 5]).unwrap();
    let mut data = ftarm_dynamics::Data::new(&m);
    let mut tau = DVector::zeros(5);
    for _ in 0..(t_end / dt).round() as usize {
        let y = arm.measured_q();
        let ve = ftarm_dynamics::equilibrium_voltage(&m, &mut data, &y).unwrap();
        let v: Vec<f64> = (0..5)
            .map(|j| ve[j] + 20.0 * (qe[j] - y[j]) - 1.0 * arm.qd()[j])
            .collect();
        let o = obs.step(&y, &v).unwrap();
        tau.copy_from(&o.tau_f);
        arm.advance(&v, dt).unwrap();
    }
    tau
}

#[test]
fn a_torque_fault_is_estimated_on_its_joint_only() {
    // With the observer's model equal to the arm's (no Coulomb friction on either side), an
    // additive joint torque f on joint j gives τ̂_f → f·e_j: d̂ → M⁻¹·f·e_j, τ̂ = M·d̂.
    let f = [5.0, -4.0, 3.0, 1.0, -0.5];
    for j in 0..5 {
        let faults = FaultSet::new().with(Fault::new(
            FaultKind::AdditiveTorque {
                joint: j,
                torque: f[j],
            },
            0.05,
        ));
        let tau = estimate_torque(faults, 0.15);
        for i in 0..5 {
            let expected = if i == j { f[j] } else { 0.0 };
            assert!(
                (tau[i] - expected).abs() < 0.02 * f[j].abs(),
                "fault on joint {}: τ̂_{} = {} (expected {expected})",
                j + 1,
                i + 1,
                tau[i]
            );
        }
    }
    // Fault-free: nothing.
    let tau = estimate_torque(FaultSet::new(), 0.1);
    assert!(tau.amax() < 1e-6, "{tau}");
}

/// Feeds an isolator with innovations synthesised from a hypothesis' signature plus white
/// noise, and returns its verdict.
fn isolate(loc: FaultLocation, magnitude: f64, m_inv: &DMatrix<f64>, seed: u64) -> FaultLocation {
    let dt = 1e-3;
    let l = gains(200.0, dt).unwrap();
    let noise = [7.5e-6; 5];
    let opts = IsolationOptions::default();
    let mut iso = Isolator::new(&l, dt, &noise, opts).unwrap();
    let (sig_a, sig_s) = signatures(&l, dt, 200);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = Normal::new(0.0, noise[0]).unwrap();
    let onset = 50usize;
    for k in 0..100usize {
        let mut e = DVector::<f64>::from_fn(5, |_, _| n.sample(&mut rng));
        if k >= onset {
            let age = k - onset;
            match loc.component {
                ftarm_fdi::Component::Actuator => {
                    e += m_inv.column(loc.joint) * (magnitude * sig_a[age]);
                }
                ftarm_fdi::Component::Sensor => e[loc.joint] += magnitude * sig_s[age],
            }
        }
        if let Some(d) = iso.push(k as f64 * dt, e.as_slice()) {
            assert!(
                (d.onset_estimate - onset as f64 * dt).abs() <= 2.0 * dt,
                "{d:?}"
            );
            return d.location;
        }
        // The detector alarms 3 samples after the onset.
        if k == onset + 3 {
            iso.trigger(m_inv);
        }
    }
    panic!("no verdict");
}

#[test]
fn isolator_names_the_hypothesis_that_made_the_innovations() {
    // M⁻¹ of the arm at θe: the actuator hypotheses' spatial patterns.
    let m = model();
    let mut data = ftarm_dynamics::Data::new(&m);
    let mm = ftarm_dynamics::mass_matrix_actuated(&m, &mut data, &q_e()).clone();
    let m_inv = mm.try_inverse().unwrap();
    let mut seed = 0;
    for j in 0..5 {
        for (loc, mag) in [
            // Torques large enough to stand out of the noise within the window (a real alarm
            // only comes once they do).
            (FaultLocation::actuator(j), 10.0),
            (FaultLocation::actuator(j), -30.0),
            (FaultLocation::sensor(j), 1e-3),
            (FaultLocation::sensor(j), -0.05),
        ] {
            seed += 1;
            assert_eq!(isolate(loc, mag, &m_inv, seed), loc, "{loc} × {mag}");
        }
    }
}

/// The observer's one-step prediction, which holds M over the sample (module docs of
/// `fault_observer`), against the model itself integrated finely (RK4 at 0.05 ms, M at every
/// stage) on a fault-free arm swinging at up to 1.7 rad/s, with exact position measurements:
/// the innovations, which are the prediction's error once the start transient has died out,
/// stay below 6e-8 rad, 250 times below an encoder count of the 5R (1.5e-5 rad), and the fault
/// torque the observer reads from them below a fifth of the smallest stick band 2·N·Fs
/// (0.12 N·m).
/// (Holding C·θ̇ + g over the sample as well, tried for issue 26, tripled both: 8.8e-8 rad and
/// 0.029 N·m; it was not kept.)
#[test]
fn held_mass_prediction_errs_far_below_an_encoder_count() {
    let m = model();
    let sigma = 0.02;
    let opts = SimOptions {
        dynamics: DynamicsOptions {
            coulomb: CoulombFriction::Smooth {
                velocity_scale: sigma,
            },
            ..DynamicsOptions::default()
        },
        integrator: ftarm_dynamics::Integrator::Rk4 { max_step: 5e-5 },
        ..SimOptions::default()
    };
    let qe = q_e();
    let mut arm = SimulatedArm::new(m.clone(), &qe, &[0.0; 5], FaultSet::default(), opts).unwrap();
    let dt = 1e-3;
    let mut obs = FaultObserver::new(&m, dt, ObserverOptions::default()).unwrap();
    obs.reset(&qe, &[0.0; 5]).unwrap();
    let mut data = ftarm_dynamics::Data::new(&m);
    let (mut worst_e, mut worst_tau, mut fastest) = (0.0f64, 0.0f64, 0.0f64);
    for k in 0..1500 {
        let t = k as f64 * dt;
        let y = arm.q().to_vec();
        // A PD on a target swinging 0.3 rad at 0.8 Hz on every joint, on top of gravity.
        let ve = ftarm_dynamics::equilibrium_voltage(&m, &mut data, &y).unwrap();
        let v: Vec<f64> = (0..5)
            .map(|j| {
                let target = qe[j] + 0.3 * (2.0 * std::f64::consts::PI * 0.8 * t).sin();
                ve[j] + 40.0 * (target - y[j]) - 2.0 * arm.qd()[j]
            })
            .collect();
        let o = obs.step(&y, &v).unwrap();
        if t >= 0.1 {
            worst_e = worst_e.max(o.innovation.amax());
            worst_tau = worst_tau.max(o.tau_f.amax());
            fastest = fastest.max(arm.qd().iter().fold(0.0f64, |a, w| a.max(w.abs())));
        }
        arm.advance(&v, dt).unwrap();
    }
    let band = m.coulomb_joint().min() * 2.0;
    println!(
        "fastest {fastest:.3} rad/s, worst innovation {worst_e:.3e} rad, worst |tau_f| {worst_tau:.3e} N·m, stick band {band:.3} N·m"
    );
    assert!(fastest > 0.5, "the arm must move: {fastest} rad/s");
    assert!(worst_e < 6e-8, "innovation {worst_e:e} rad");
    assert!(
        worst_tau < 0.2 * band,
        "tau_f {worst_tau:e} N·m against {band} N·m"
    );
}
