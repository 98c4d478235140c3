//! The controller and observer design on the reference arm at the paper's operating point.

use ftarm_control::{
    Arm, ControlError, DesignOptions, DiscreteObserver, Method, ObserverState, PlaceOptions,
    design, discretise::map_poles, eigenvalues, operating_point, place,
};
use nalgebra::{Complex, DMatrix, DVector};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn arm() -> Arm {
    Arm::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/sirts.json"
    ))
    .unwrap()
}

fn sorted(mut v: Vec<Complex<f64>>) -> Vec<Complex<f64>> {
    v.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
    v
}

/// Each achieved pole equals the requested one (sorted lists) within `rel` of its modulus.
fn assert_same_poles(got: Vec<Complex<f64>>, want: &[Complex<f64>], rel: f64) {
    let (g, w) = (sorted(got), sorted(want.to_vec()));
    assert_eq!(g.len(), w.len());
    for (a, b) in g.iter().zip(&w) {
        assert!(
            (a - b).norm() <= rel * b.norm(),
            "achieved {a} vs requested {b}\n{g:?}\n{w:?}"
        );
    }
}

fn setup(method: Method) -> ftarm_control::Design {
    let arm = arm();
    let op = operating_point::from_joints(&arm, &ftarm_paper::q_e()).unwrap();
    let opts = DesignOptions {
        method,
        observer_method: method,
        ..DesignOptions::default()
    };
    design(&arm, &op, &opts).unwrap()
}

#[test]
fn arm_is_controllable_and_observable() {
    let d = setup(Method::Canonical);
    assert_eq!(d.controllability.rank, 10);
    assert_eq!(d.observability.rank, 10);
    assert!(d.controllability.pbh_margin > 1e-6 && d.observability.pbh_margin > 1e-6);
}

#[test]
fn both_methods_place_the_default_poles_with_different_gains() {
    // eig(A − B·K) = the requested poles for the canonical (decoupled) and robust (coupled) K.
    let c = setup(Method::Canonical);
    let r = setup(Method::Robust);
    let want = ftarm_paper::controller_poles();
    for d in [&c, &r] {
        let acl = &d.lin.A - &d.lin.B * d.k();
        assert_same_poles(eigenvalues(&acl).unwrap(), &want, 1e-6);
        assert!(d.controller.achieved.max_rel_error < 1e-6);
        // Observer: eig(A − L·C) = 4 × the controller poles.
        let four: Vec<Complex<f64>> = want.iter().map(|p| p * 4.0).collect();
        let aobs = &d.lin.A - &d.observer.k * &d.lin.C;
        assert_same_poles(eigenvalues(&aobs).unwrap(), &four, 1e-6);
        // Discrete observer: eig(Φ − L_d·C) = e^{p·T}.
        let z = map_poles(&four, d.digital.model.dt);
        let phi_obs = &d.digital.model.phi - &d.digital.observer_placement.k * &d.lin.C;
        assert_same_poles(eigenvalues(&phi_obs).unwrap(), &z, 1e-6);
    }
    assert_eq!(c.controller.variant, "second_order_block");
    assert_eq!(r.controller.variant, "knv0_yt");
    let (kc, kr) = (c.k(), r.k());
    assert!(
        (&kc - &kr).norm() > 1e-3 * kc.norm(),
        "the two methods gave the same K"
    );
}

#[test]
fn canonical_gain_decouples_the_joints() {
    // A − B·K = [[0, I], [−diag(p1·p2), diag(p1 + p2)]]: joint i obeys (s − p1)(s − p2).
    let d = setup(Method::Canonical);
    let p = ftarm_paper::controller_poles();
    let acl = &d.lin.A - &d.lin.B * d.k();
    for i in 0..5 {
        for j in 0..5 {
            let (s, pr) = ((p[2 * i] + p[2 * i + 1]).re, (p[2 * i] * p[2 * i + 1]).re);
            let (wp, wv) = if i == j { (-pr, s) } else { (0.0, 0.0) };
            assert!((acl[(5 + i, j)] - wp).abs() < 1e-9 * pr.abs());
            assert!((acl[(5 + i, 5 + j)] - wv).abs() < 1e-9 * pr.abs());
        }
    }
}

#[test]
fn pole_repeated_beyond_rank_b_on_the_arm_is_a_typed_error() {
    // rank(B) = 5: −10 may appear 5 times, not 6, with the robust method.
    let d = setup(Method::Canonical);
    let mut poles = vec![Complex::new(-10.0, 0.0); 6];
    poles.extend([-20.0, -21.0, -22.0, -23.0].map(|r| Complex::new(r, 0.0)));
    match place(
        &d.lin.A,
        &d.lin.B,
        &poles,
        Method::Robust,
        &PlaceOptions::default(),
    ) {
        Err(ControlError::PoleMultiplicity {
            multiplicity: 6,
            max: 5,
            ..
        }) => {}
        other => panic!("expected PoleMultiplicity, got {:?}", other.map(|p| p.k)),
    }
    // Five times is fine.
    poles[5] = Complex::new(-24.0, 0.0);
    let pl = place(
        &d.lin.A,
        &d.lin.B,
        &poles,
        Method::Robust,
        &PlaceOptions::default(),
    )
    .unwrap();
    assert_same_poles(
        eigenvalues(&(&d.lin.A - &d.lin.B * &pl.k)).unwrap(),
        &poles,
        1e-6,
    );
}

#[test]
fn integral_design_places_the_augmented_poles() {
    // With z = ∫(θ − θe): eig([[A − B·K, −B·K_i], [C, 0]]) = joint triples (p1, p2, p_i).
    let arm = arm();
    let op = operating_point::from_joints(&arm, &ftarm_paper::q_e()).unwrap();
    for method in [Method::Canonical, Method::Robust] {
        let opts = DesignOptions {
            method,
            integral: ftarm_control::IntegralChoice::On(Default::default()),
            ..DesignOptions::default()
        };
        let d = design(&arm, &op, &opts).unwrap();
        let (k, ki) = (d.k(), d.k_i().unwrap());
        let mut acl = DMatrix::zeros(15, 15);
        acl.view_mut((0, 0), (10, 10))
            .copy_from(&(&d.lin.A - &d.lin.B * &k));
        acl.view_mut((0, 10), (10, 5)).copy_from(&(-&d.lin.B * &ki));
        acl.view_mut((10, 0), (5, 10)).copy_from(&d.lin.C);
        assert_same_poles(eigenvalues(&acl).unwrap(), &d.controller.requested, 1e-6);
    }
}

#[test]
fn discrete_observer_error_obeys_its_law() {
    // On the sampled linear model x[k+1] = Φ x + Γ u, y = C x, the predicted estimate's error
    // e[k] = x[k] − x̂[k|k−1] obeys e[k+1] = (Φ − L_d·C)·e[k], whatever the input.
    let d = setup(Method::Canonical);
    let obs = &d.digital.observer;
    let (phi, gamma, c) = (&d.digital.model.phi, &d.digital.model.gamma, &d.lin.C);
    let acl = phi - &d.digital.observer_placement.k * c;
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut x = DVector::from_fn(10, |_, _| rng.random_range(-0.1..0.1));
    let mut st = ObserverState::new(DVector::zeros(10), 5);
    let mut e = x.clone() - &st.prior;
    for _ in 0..50 {
        let u = DVector::from_fn(5, |_, _| rng.random_range(-2.0..2.0));
        obs.correct(&mut st, &(c * &x));
        obs.predict(&mut st, &u);
        x = phi * &x + gamma * &u;
        e = &acl * e;
        assert!((&x - &st.prior - &e).amax() < 1e-9 * (1.0 + e.amax()));
    }
}

#[test]
fn sampled_continuous_observer_follows_the_derivative() {
    // x̂' = A x̂ + B ṽ + L (ỹ − C x̂): one step of h = 1 µs moves x̂ by h·x̂' to first order.
    let d = setup(Method::Canonical);
    let cont = d.continuous_observer();
    let h = 1e-6;
    let obs = DiscreteObserver::from_continuous(&cont, h).unwrap();
    let x0 = DVector::from_fn(10, |i, _| 0.01 * (i as f64 - 4.0));
    let v = DVector::from_fn(5, |i, _| 0.3 * i as f64 - 0.5);
    let y = DVector::from_fn(5, |i, _| 0.02 * i as f64);
    let mut st = ObserverState::new(x0.clone(), 5);
    obs.correct(&mut st, &y);
    obs.predict(&mut st, &v);
    let rate = (&st.prior - &x0) / h;
    let want = cont.derivative(&x0, &v, &y);
    assert!((&rate - &want).amax() < 1e-3 * want.amax());
}

#[test]
fn coulomb_dead_band_is_the_friction_bound() {
    // The predicted offset bound scales linearly with the friction level and is positive.
    let arm = arm();
    let d = setup(Method::Canonical);
    let fs = arm.model().coulomb_joint().as_slice().to_vec();
    let band = d.coulomb_dead_band(&fs).unwrap();
    let twice: Vec<f64> = fs.iter().map(|f| 2.0 * f).collect();
    let band2 = d.coulomb_dead_band(&twice).unwrap();
    for (a, b) in band.iter().zip(&band2) {
        assert!(*a > 0.0 && (b - 2.0 * a).abs() < 1e-12);
    }
}

#[test]
fn bad_design_options_are_typed_errors() {
    let arm = arm();
    let op = operating_point::from_joints(&arm, &ftarm_paper::q_e()).unwrap();
    let short = DesignOptions {
        controller_poles: vec![Complex::new(-1.0, 0.0); 4],
        ..DesignOptions::default()
    };
    assert!(matches!(
        design(&arm, &op, &short),
        Err(ControlError::PoleCount {
            expected: 10,
            got: 4
        })
    ));
    let bad_factor = DesignOptions {
        observer_factor: -4.0,
        ..DesignOptions::default()
    };
    assert!(matches!(
        design(&arm, &op, &bad_factor),
        Err(ControlError::InvalidOption { .. })
    ));
    let bad_dt = DesignOptions {
        dt: 0.0,
        ..DesignOptions::default()
    };
    assert!(matches!(
        design(&arm, &op, &bad_dt),
        Err(ControlError::InvalidOption { .. })
    ));
    // Canonical pairing: joint 1 gets (−7 + 1i, −9): neither real nor conjugate.
    let mut p = ftarm_paper::controller_poles();
    p[0] = Complex::new(-7.0, 1.0);
    p[2] = Complex::new(-7.0, -1.0);
    let unpaired = DesignOptions {
        controller_poles: p,
        ..DesignOptions::default()
    };
    assert!(matches!(
        design(&arm, &op, &unpaired),
        Err(ControlError::Structure { .. })
    ));
}
