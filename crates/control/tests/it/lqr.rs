//! LQR and Kalman designs: against scipy on the paper arm (reference numbers minted once by
//! `fixtures/reference/lqr/mint.py` and committed), the Riccati identities on random stabilisable
//! systems (seeded proptest), and the typed errors of bad weights and ill-posed problems.

use ftarm_control::riccati::{self, RiccatiOptions, Time};
use ftarm_control::{
    Arm, ControlError, DesignOptions, KalmanWeights, LqrWeights, Method, care, dare, design,
    dkalman, dlqr, eigenvalues, kalman, linearise_at, lqr, operating_point, zoh,
};
use nalgebra::DMatrix;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use serde_json::Value;

fn root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn reference() -> Value {
    let p = root().join("fixtures/reference/lqr/reference.json");
    serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap()
}

fn matrix(v: &Value) -> DMatrix<f64> {
    let rows: Vec<Vec<f64>> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            r.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        })
        .collect();
    DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

fn list(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// max |got − want| relative to max |want| (entries of one gain share one scale: a gain entry
/// that is 1e-9 of the largest has no meaning of its own).
fn rel(got: &DMatrix<f64>, want: &DMatrix<f64>) -> f64 {
    assert_eq!(got.shape(), want.shape());
    (got - want).amax() / want.amax()
}

struct Ref {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    lqr: LqrWeights,
    kalman: KalmanWeights,
    dt: f64,
    j: Value,
}

fn load() -> Ref {
    let j = reference();
    Ref {
        a: matrix(&j["A"]),
        b: matrix(&j["B"]),
        c: matrix(&j["C"]),
        lqr: LqrWeights::diagonal(&list(&j["q_diag"]), &list(&j["r_diag"])).unwrap(),
        kalman: KalmanWeights::diagonal(&list(&j["w_diag"]), &list(&j["v_diag"])).unwrap(),
        dt: j["dt"].as_f64().unwrap(),
        j,
    }
}

#[test]
fn reference_model_is_the_crates_linearisation() {
    // The scipy input is the linearisation this code computes now (so the reference stays the
    // arm's): A, B, C at the paper's θe within 1e-9 relative.
    let r = load();
    let arm = Arm::from_file(root().join("fixtures/sirts.json")).unwrap();
    let op = operating_point::from_joints(&arm, &ftarm_paper::q_e()).unwrap();
    let lin = linearise_at(&arm, &op).unwrap();
    assert!(rel(&lin.A, &r.a) < 1e-9);
    assert!(rel(&lin.B, &r.b) < 1e-9);
    assert_eq!(lin.C, r.c);
}

#[test]
fn continuous_lqr_matches_scipy() {
    // K = R⁻¹BᵀX, X = scipy's solve_continuous_are(A, B, Q, R).
    let r = load();
    let d = lqr(&r.a, &r.b, &r.lqr, &RiccatiOptions::default()).unwrap();
    let e = rel(&d.riccati.x, &matrix(&r.j["X"]));
    assert!(e < 1e-6, "X relative error {e:e}");
    let e = rel(&d.placement.k, &matrix(&r.j["K"]));
    eprintln!("K against scipy: relative {e:e}");
    assert!(e < 1e-6, "K relative error {e:e}");
    // The achieved closed loop has the Hamiltonian's stable eigenvalues.
    assert!(
        d.placement.achieved.max_rel_error < 1e-8,
        "{:?}",
        d.placement.achieved
    );
    assert!(d.riccati.relative_residual < 1e-12);
    assert_eq!(d.placement.method, Method::Lqr);
}

#[test]
fn sampled_lqr_matches_scipy() {
    // K_d = (R·T + ΓᵀXΓ)⁻¹ΓᵀXΦ, X = scipy's solve_discrete_are(Φ, Γ, Q·T, R·T) on its own ZOH.
    let r = load();
    let m = zoh(&r.a, &r.b, r.dt).unwrap();
    let d = dlqr(&m.phi, &m.gamma, &r.lqr, r.dt, &RiccatiOptions::default()).unwrap();
    let e = rel(&d.placement.k, &matrix(&r.j["K_d"]));
    eprintln!("K_d against scipy: relative {e:e}");
    assert!(e < 1e-6, "K_d relative error {e:e}");
    assert!(
        d.placement.achieved.max_rel_error < 1e-8,
        "{:?}",
        d.placement.achieved
    );
    // As T → 0 the sampled regulator tends to the continuous one (with per-sample weights
    // (Q·T, R·T)): K_d − K = O(T·|p|), p the fastest closed-loop pole (−1140 rad/s here, so
    // 1 ms is far from the limit, and 1 µs within about 1e-3).
    let kc = lqr(&r.a, &r.b, &r.lqr, &RiccatiOptions::default())
        .unwrap()
        .placement
        .k;
    let mut last = f64::INFINITY;
    for t in [1e-3, 1e-4, 1e-5, 1e-6] {
        let m = zoh(&r.a, &r.b, t).unwrap();
        let k = dlqr(&m.phi, &m.gamma, &r.lqr, t, &RiccatiOptions::default())
            .unwrap()
            .placement
            .k;
        let e = rel(&k, &kc);
        assert!(e < last, "T = {t}: {e} not below {last}");
        last = e;
    }
    assert!(last < 2e-3, "{last}");
}

#[test]
fn kalman_gains_match_scipy() {
    // L = P Cᵀ V⁻¹, P = solve_continuous_are(Aᵀ, Cᵀ, W, V); L_d = Φ P_d Cᵀ (C P_d Cᵀ + V_d)⁻¹.
    let r = load();
    let o = RiccatiOptions::default();
    let l = kalman(&r.a, &r.c, &r.kalman, &o).unwrap();
    let e = rel(&l.placement.k, &matrix(&r.j["L"]));
    eprintln!("L against scipy: relative {e:e}");
    assert!(e < 1e-6, "L relative error {e:e}");
    assert!(rel(&l.riccati.x, &matrix(&r.j["P"])) < 1e-6);
    assert!(
        l.placement.achieved.max_rel_error < 1e-8,
        "{:?}",
        l.placement.achieved
    );
    let ld = dkalman(&r.a, &r.b, &r.c, &r.kalman, r.dt, &o).unwrap();
    let e = rel(&ld.placement.k, &matrix(&r.j["L_d"]));
    eprintln!("L_d against scipy: relative {e:e}");
    assert!(e < 1e-6, "L_d relative error {e:e}");
    assert!(
        ld.placement.achieved.max_rel_error < 1e-8,
        "{:?}",
        ld.placement.achieved
    );
}

#[test]
fn design_with_lqr_and_kalman_runs_the_sampled_gains() {
    // The arm's design: the digital loop runs K_d (DARE), the digital observer L_d (Kalman
    // predictor); both closed loops are stable and their poles checked.
    let r = load();
    let arm = Arm::from_file(root().join("fixtures/sirts.json")).unwrap();
    let op = operating_point::from_joints(&arm, &ftarm_paper::q_e()).unwrap();
    let opts = DesignOptions {
        method: Method::Lqr,
        observer_method: Method::Kalman,
        lqr: Some(r.lqr.clone()),
        kalman: Some(r.kalman.clone()),
        ..DesignOptions::default()
    };
    let d = design(&arm, &op, &opts).unwrap();
    assert!(rel(&d.k(), &matrix(&r.j["K"])) < 1e-6);
    assert!(rel(&d.k_digital(), &matrix(&r.j["K_d"])) < 1e-6);
    assert!(rel(&d.digital.observer_placement.k, &matrix(&r.j["L_d"])) < 1e-6);
    assert!(d.digital.controller_poles_z.iter().all(|z| z.norm() < 1.0));
    // The exact discrete observer's error dynamics Φ − L_d·C, from its corrector form.
    let obs = &d.digital.observer;
    let err = &obs.phi - &obs.phi * &obs.lc * &obs.C;
    for z in eigenvalues(&err).unwrap() {
        assert!(z.norm() < 1.0, "observer pole {z}");
    }
    // LQR without weights, Kalman without covariances, LQR with integral action: typed errors.
    for bad in [
        DesignOptions {
            method: Method::Lqr,
            ..DesignOptions::default()
        },
        DesignOptions {
            observer_method: Method::Kalman,
            ..DesignOptions::default()
        },
        DesignOptions {
            method: Method::Lqr,
            lqr: Some(r.lqr.clone()),
            integral: ftarm_control::IntegralChoice::On(Default::default()),
            ..DesignOptions::default()
        },
    ] {
        assert!(matches!(
            design(&arm, &op, &bad),
            Err(ControlError::InvalidOption { .. })
        ));
    }
}

fn m(rows: usize, cols: usize, v: &[f64]) -> DMatrix<f64> {
    DMatrix::from_row_slice(rows, cols, v)
}

#[test]
fn bad_weights_are_typed_errors() {
    let a = m(2, 2, &[0.0, 1.0, 0.0, 0.0]);
    let b = m(2, 1, &[0.0, 1.0]);
    let o = RiccatiOptions::default();
    let id2 = DMatrix::identity(2, 2);
    let r1 = DMatrix::identity(1, 1);
    // Q not PSD.
    let q_bad = m(2, 2, &[1.0, 0.0, 0.0, -1e-3]);
    assert!(matches!(
        care(&a, &b, &q_bad, &r1, &o),
        Err(ControlError::NotPositiveSemiDefinite { ref what, .. }) if what == "Q"
    ));
    // R not PD: zero and negative.
    for rv in [0.0, -1.0] {
        assert!(matches!(
            care(&a, &b, &id2, &DMatrix::from_element(1, 1, rv), &o),
            Err(ControlError::NotPositiveDefinite { ref what, .. }) if what == "R"
        ));
    }
    // Q not symmetric.
    assert!(matches!(
        care(&a, &b, &m(2, 2, &[1.0, 0.5, 0.0, 1.0]), &r1, &o),
        Err(ControlError::NotSymmetric { .. })
    ));
    // NaN and wrong sizes.
    assert!(matches!(
        care(&a, &b, &m(2, 2, &[f64::NAN, 0.0, 0.0, 1.0]), &r1, &o),
        Err(ControlError::NonFinite { .. })
    ));
    assert!(matches!(
        care(&a, &b, &DMatrix::identity(3, 3), &r1, &o),
        Err(ControlError::Dimension { .. })
    ));
    assert!(matches!(
        LqrWeights::diagonal(&[1.0, f64::INFINITY], &[1.0]),
        Err(ControlError::NonFinite { .. })
    ));
    // V not PD for the Kalman filter names V.
    let c = m(1, 2, &[1.0, 0.0]);
    let kw = KalmanWeights::diagonal(&[0.0, 1.0], &[0.0]).unwrap();
    assert!(matches!(
        kalman(&a, &c, &kw, &o),
        Err(ControlError::NotPositiveDefinite { ref what, .. }) if what == "V"
    ));
}

#[test]
fn ill_posed_problems_are_typed_errors() {
    let o = RiccatiOptions::default();
    let r1 = DMatrix::identity(1, 1);
    // Not stabilisable: the unstable mode +1 does not see the input.
    let a = m(2, 2, &[1.0, 0.0, 0.0, -1.0]);
    let b = m(2, 1, &[0.0, 1.0]);
    assert!(matches!(
        care(&a, &b, &DMatrix::identity(2, 2), &r1, &o),
        Err(ControlError::NotStabilisable { .. })
    ));
    assert!(matches!(
        dare(
            &m(2, 2, &[1.5, 0.0, 0.0, 0.5]),
            &b,
            &DMatrix::identity(2, 2),
            &r1,
            &o
        ),
        Err(ControlError::NotStabilisable { .. })
    ));
    // Not detectable: Q does not weight the unstable mode +1 (input reaches it).
    let b2 = m(2, 1, &[1.0, 1.0]);
    let q = m(2, 2, &[0.0, 0.0, 0.0, 1.0]);
    assert!(matches!(
        care(&a, &b2, &q, &r1, &o),
        Err(ControlError::NotDetectable { ref pair, .. }) if pair == "(A, Q)"
    ));
    // The Kalman filter words the dual checks in its own pair: (A, C) not detectable.
    let c = m(1, 2, &[0.0, 1.0]);
    let kw = KalmanWeights::diagonal(&[1.0, 1.0], &[1.0]).unwrap();
    assert!(matches!(
        kalman(&a, &c, &kw, &o),
        Err(ControlError::NotDetectable { ref pair, .. }) if pair == "(A, C)"
    ));
    // Hamiltonian eigenvalues at ±1e-9 (a mode both unreachable and unweighted, barely stable):
    // stabilisable and detectable to the margin, but no well-defined stabilising solution.
    let a = m(2, 2, &[-1e-9, 0.0, 0.0, -1.0]);
    let b = m(2, 1, &[0.0, 100.0]);
    let q = m(2, 2, &[0.0, 0.0, 0.0, 1.0]);
    assert!(matches!(
        care(&a, &b, &q, &r1, &o),
        Err(ControlError::HamiltonianOnBoundary { .. })
    ));
}

/// A random system with a few inputs, made stabilisable by construction: (A, B) random, which
/// is controllable with probability one, checked by the solver itself.
fn system() -> impl Strategy<Value = (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>)> {
    (2usize..=6, 1usize..=3).prop_flat_map(|(n, m)| {
        (
            prop::collection::vec(-2.0..2.0_f64, n * n),
            prop::collection::vec(-2.0..2.0_f64, n * m),
            prop::collection::vec(-1.0..1.0_f64, n * n),
            prop::collection::vec(0.1..3.0_f64, m),
        )
            .prop_map(move |(a, b, q, r)| {
                let a = DMatrix::from_row_slice(n, n, &a);
                let b = DMatrix::from_row_slice(n, m, &b);
                // Q = FᵀF + 0.1·I ≻ 0 (detectable), R diagonal ≻ 0.
                let f = DMatrix::from_row_slice(n, n, &q);
                let q = f.transpose() * &f + DMatrix::identity(n, n) * 0.1;
                let r = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(r));
                (a, b, q, r)
            })
    })
}

fn well_controllable(a: &DMatrix<f64>, b: &DMatrix<f64>) -> bool {
    let r = ftarm_control::controllability(a, b, &Default::default()).unwrap();
    r.is_full() && r.pbh_margin > 1e-2
}

proptest! {
    #![proptest_config(Config { cases: 96, rng_seed: RngSeed::Fixed(0x151a_c0de), ..Config::default() })]

    /// CARE: Aᵀ X + X A − X B R⁻¹ Bᵀ X + Q = 0, X = Xᵀ ⪰ 0, A − B K stable, and the closed-loop
    /// Lyapunov identity (A − BK)ᵀ X + X (A − BK) + Q + Kᵀ R K = 0 (the optimal cost-to-go).
    #[test]
    fn care_identities((a, b, q, r) in system()) {
        prop_assume!(well_controllable(&a, &b));
        let d = lqr(&a, &b, &LqrWeights { q: q.clone(), r: r.clone() }, &RiccatiOptions::default())
            .unwrap();
        let x = &d.riccati.x;
        let k = &d.placement.k;
        prop_assert!(riccati::residual(Time::Continuous, &a, &b, &q, &r, x).unwrap() < 1e-9);
        prop_assert!((x - x.transpose()).amax() <= 1e-12 * x.amax());
        let min = ftarm_control::linalg::min_symmetric_eigenvalue("X", x).unwrap();
        prop_assert!(min > -1e-9 * x.amax(), "X has eigenvalue {}", min);
        let acl = &a - &b * k;
        let lyap = acl.transpose() * x + x * &acl + &q + k.transpose() * &r * k;
        prop_assert!(lyap.amax() < 1e-8 * (x.amax() * acl.amax() + q.amax()), "{}", lyap.amax());
        prop_assert!(d.placement.achieved.max_rel_error < 1e-6);
        prop_assert!(eigenvalues(&acl).unwrap().iter().all(|l| l.re < 0.0));
    }

    /// DARE: Aᵀ X A − X − Aᵀ X B (R + Bᵀ X B)⁻¹ Bᵀ X A + Q = 0, |eig(A − B K)| < 1, and
    /// (A − BK)ᵀ X (A − BK) − X + Q + Kᵀ R K = 0.
    #[test]
    fn dare_identities((a, b, q, r) in system()) {
        prop_assume!(well_controllable(&a, &b));
        // dlqr takes per-sample weights (Q·T, R·T); T = 1 keeps them as drawn.
        let d = dlqr(&a, &b, &LqrWeights { q: q.clone(), r: r.clone() }, 1.0, &RiccatiOptions::default())
            .unwrap();
        let x = &d.riccati.x;
        let k = &d.placement.k;
        prop_assert!(riccati::residual(Time::Discrete, &a, &b, &q, &r, x).unwrap() < 1e-9);
        let acl = &a - &b * k;
        let lyap = acl.transpose() * x * &acl - x + &q + k.transpose() * &r * k;
        prop_assert!(lyap.amax() < 1e-8 * (x.amax() + q.amax()), "{}", lyap.amax());
        prop_assert!(eigenvalues(&acl).unwrap().iter().all(|l| l.norm() < 1.0));
        prop_assert!(d.placement.achieved.max_rel_error < 1e-6);
    }

    /// The Kalman gain is the dual LQR gain: L = K(Aᵀ, Cᵀ, W, V)ᵀ, and A − L C is stable.
    #[test]
    fn kalman_is_the_dual_regulator((a, b, q, r) in system()) {
        // Read B as Cᵀ (outputs = inputs of the dual), Q as W, R as V.
        let c = b.transpose();
        prop_assume!(well_controllable(&a.transpose(), &b));
        let o = RiccatiOptions::default();
        let l = kalman(&a, &c, &KalmanWeights { w: q.clone(), v: r.clone() }, &o).unwrap();
        let k = lqr(&a.transpose(), &b, &LqrWeights { q, r }, &o).unwrap();
        prop_assert!((&l.placement.k - k.placement.k.transpose()).amax() <= 1e-9 * l.placement.k.amax());
        prop_assert!(eigenvalues(&(&a - &l.placement.k * &c)).unwrap().iter().all(|x| x.re < 0.0));
    }
}
