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
